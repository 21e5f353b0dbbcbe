"""The Markdown pieces of the results pages (:mod:`snake_mj.report`): numbers, tables, verdict
badges, provenance, figures and videos copied beside the page.

The pages are MkDocs (Material) Markdown: tables, admonitions (``!!! info``) and raw HTML for the
badges and the ``<video>``; the badges' colours are the site's CSS (``docs/stylesheets/extra.css``),
so that a page renders offline.
"""

from __future__ import annotations

import html
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from snake_mj.outputs.text import cell, fmt, table

BADGE_CLASSES = {"confirmed": "confirmed", "refuted": "refuted", "not applicable": "na",
                 "depends on reading": "depends", "no measurable difference": "nmd", "stalled": "stalled",
                 "gait never formed": "stalled",
                 "ok": "confirmed",
                 "miss": "refuted", "reported": "na", "completed": "confirmed", "diverged": "refuted",
                 "failed": "refuted", "unavailable": "na", "COMPLETE": "confirmed", "PRUNED": "na", "FAIL": "refuted",
                 "RUNNING": "na", "WAITING": "na"}
"""CSS class (``sm-<class>``) of each verdict or status word."""


def badge(word: str, value: str = "", prefix: str = "") -> str:
    """An inline verdict badge: ``prefix`` (an engine), the verdict word coloured, its measured value."""
    cls = BADGE_CLASSES.get(word, "na")
    inner = (f"<b>{html.escape(prefix)}</b> " if prefix else "") + html.escape(word)
    if value:
        inner += f" · {html.escape(value)}"
    return f'<span class="sm-badge sm-{cls}">{inner}</span>'


def short_commit(prov: dict[str, Any] | None) -> str:
    """The commit (12 hex digits, ``+local changes`` when dirty) or the source hash, or "not recorded"."""
    if not prov:
        return "not recorded"
    c = prov.get("git_commit")
    if c:
        return f"{c[:12]}" + (" + local changes" if prov.get("git_dirty") else "")
    s = prov.get("source_sha256")
    return f"source sha256 {s[:12]}" if s else "not recorded"


def provenance_lines(prov: dict[str, Any] | None, date: str | None = None, command: str | None = None,
                     note: str = "") -> list[str]:
    """An admonition with the commit, date, CPU and command of a result (``not recorded`` when a
    writer predates the field); ``date``/``command`` fill in what ``prov`` lacks."""
    prov = prov or {}
    date = prov.get("date") or date
    command = prov.get("command") or command
    pk = prov.get("packages") or {}
    versions = ", ".join(f"{k} {v}" for k, v in (("snake_mj", prov.get("snake_mj")), ("Python", prov.get("python")),
                                                   *pk.items()) if v)
    lines = ['!!! info "Provenance"', "",
             f"    - **commit**: `{short_commit(prov)}`",
             f"    - **date**: {date or 'not recorded'}",
             f"    - **CPU**: {prov.get('cpu') or 'not recorded'}",
             f"    - **command**: `{command}`" if command else "    - **command**: not recorded"]
    if versions:
        lines.append(f"    - **versions**: {versions}")
    if note:
        lines.append(f"    - {note}")
    return lines + [""]


def caption(path: Path) -> str:
    """A figure's caption from its file name (``cm_path.png`` → "cm path")."""
    return path.stem.replace("_", " ")


@dataclass
class Page:
    """One results page being written: its Markdown lines and its assets folder ``<slug>/``."""

    root: Path
    slug: str
    title: str
    kind: str
    source: str
    lines: list[str] = field(default_factory=list)
    commit: str = "not recorded"
    date: str = ""
    source_dir: Path | None = None
    """The result folder the page is made from: an asset keeps its path under it in the page's
    folder, so that the page's folder is a result folder too (:func:`snake_mj.report.rebuild`)."""

    def add(self, *lines: str) -> None:
        self.lines.extend(lines)

    def copy(self, src: Path, sub: str = "") -> str:
        """Copy ``src`` into the page's assets (at its path under :attr:`source_dir`, else under
        ``sub``); return its path relative to the pages' folder."""
        rel = None
        if self.source_dir is not None:
            try:
                rel = Path(src).resolve().relative_to(Path(self.source_dir).resolve())
            except ValueError:
                rel = None
        dest = self.root / self.slug / (rel if rel is not None else Path(sub) / src.name)
        dest.parent.mkdir(parents=True, exist_ok=True)
        if Path(src).resolve() != dest.resolve():
            shutil.copyfile(src, dest)
        return dest.relative_to(self.root).as_posix()

    def figures(self, paths: list[Path], sub: str = "", heading: str = "") -> None:
        """The figures (copied), two a row on a wide screen, each captioned by its file name."""
        if not paths:
            return
        if heading:
            self.add(heading, "")
        self.add('<div class="sm-figures" markdown>', "")
        for p in sorted(paths):
            text = caption(p) + (f" ({sub})" if sub and sub != "figures" else "")
            self.add('<figure markdown="span">', f"![{text}]({self.copy(p, sub)})", f"<figcaption>{text}</figcaption>",
                     "</figure>", "")
        self.add("</div>", "")

    def video(self, src: Path, poster: str | None = None) -> None:
        """The video (copied) in an HTML5 ``<video>`` element, its poster frame if given."""
        rel = self.copy(src)
        extra = f' poster="{poster}"' if poster else ""
        self.add(f'<video class="sm-video" controls preload="metadata" src="{rel}"{extra}></video>', "",
                 f"[{src.name}]({rel}) (H.264)", "")

    def write(self) -> Path:
        path = self.root / f"{self.slug}.md"
        path.write_text("\n".join([f"# {self.title}", "", *self.lines]).rstrip() + "\n")
        return path

    def entry(self) -> dict[str, str]:
        """The page's line in the manifest (``pages.json``)."""
        return {"file": f"{self.slug}.md", "title": self.title, "kind": self.kind, "source": _portable(self.source),
                "commit": self.commit, "date": self.date}


def _portable(path: str) -> str:
    """A folder as the manifest names it: relative to the current folder (the repository, where
    ``scripts/make_results.sh`` runs) when it is under it, else its name alone: no machine's
    absolute folders in the committed pages."""
    p = Path(path)
    if not p.is_absolute():
        return p.as_posix()
    try:
        return p.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return p.name


__all__ = ["BADGE_CLASSES", "Page", "badge", "caption", "cell", "fmt", "provenance_lines", "short_commit", "table"]
