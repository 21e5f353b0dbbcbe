"""``snake-mj report DIR... --out docs/results``: the results pages of the documentation site,
generated from the result files, never typed.

In the given folders (searched recursively; a folder that is a result is not searched further,
so a study's own run folders stay inside its page) it finds:

- ``claims.json`` (``snake-mj study``): a page per chapter, ``<chapter>.md``, with the claims'
  verdict badges per engine and their measured values, the runs and the overlaid figures;
- ``leaderboard.json`` (``snake-mj leaderboard``): ``leaderboard.md``;
- ``crosscheck.json`` (``snake-mj crosscheck``): ``crosscheck.md``;
- ``bench.json`` (``snake-mj bench``: ``bench.md``; ``scripts/bench_executors.py``: ``executors.md``);
- ``tune.json`` (``snake-mj tune``): ``tune-<task>-<controller>-<engine>.md``;
- ``train.json`` (``snake-mj train``): ``train-<task>-<algo>-<engine>.md``, the learning curve;
- ``sweep.json`` (``snake-mj sweep``): ``sweep-<scenario>.md``;
- ``metrics.json`` (a run folder, ``snake-mj run``): ``run-<folder>.md`` with its figures, its
  video and a frame of it, and its ``run.rrd`` when small enough; the main job's
  (``--main``, default: the first run folder with a video) is ``main.md``, its files under
  ``main/``, which the site's home page shows.

Each page names its provenance: commit, date, CPU and command (the ``provenance`` the writers
record, :func:`snake_mj.outputs.provenance.record`; a run folder's date is that of its ``metrics.json``
and its command is rebuilt from its resolved scenario). The output folder is the report's own:
it is emptied and rewritten, with ``index.md``, ``pages.json`` (the manifest the site's
navigation is built from, ``docs/hooks.py``) and ``report.json`` (the index's sentences).

**The data behind every page is beside it.** A page's folder ``<slug>/`` holds its result file
(``claims.json``, ``leaderboard.json``, ...; a run's ``metrics.json``, a bench's ``provenance.json``
and ``startup.json``) with absolute folders made relative, and every figure, video and recording
at its path in the result folder: the page's folder is a result folder itself, so
:func:`rebuild` (``snake-mj report --rebuild docs/results``) writes every page again from it,
byte for byte, without the runs (``tests/test_report.py`` checks the committed pages).
"""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path
from typing import Any

from snake_mj.errors import ScenarioError
from snake_mj.report import pages as pages
from snake_mj.report.markdown import Page, badge, fmt, provenance_lines, short_commit, table

RESULT_FILES = ("claims.json", "leaderboard.json", "crosscheck.json", "bench.json", "tune.json", "train.json",
                "sweep.json", "metrics.json")
"""The files that make a folder a result (searched in this order; the first found decides)."""
MANIFEST = "pages.json"
SETTINGS = "report.json"
"""The index's sentences (``note``, ``summary``) and ``max_rrd_mb``, for :func:`rebuild`."""
EXTRA_DATA = ("provenance.json", "startup.json", "verdicts.json")
"""Files a result's page reads beside its result file (a bench's; the main job's verdicts), kept with
the page's data."""
VERDICTS = "verdicts.json"
"""The main job's verdicts: the chapter study's claims on the main job's scenario and engine."""
MAX_RRD_MB = 50.0
"""A run's ``run.rrd`` is copied beside its page up to this size (larger: named, not copied)."""
SECTIONS = {"main": "The main job", "study": "Chapter studies", "leaderboard": "Benchmark", "tune": "Tuning",
            "train": "Learned baselines", "crosscheck": "Model fidelity", "bench": "Performance",
            "executors": "Performance", "sweep": "Sweeps", "run": "Runs"}


def find_results(dirs: list[Path]) -> list[tuple[str, Path]]:
    """(file name, folder) of every result under ``dirs``, depth first, not inside another result."""
    found: list[tuple[str, Path]] = []

    def walk(d: Path) -> None:
        for name in RESULT_FILES:
            if (d / name).is_file():
                found.append((name, d))
                return
        for sub in sorted(p for p in d.iterdir() if p.is_dir() and not p.name.startswith(".")):
            walk(sub)

    for d in dirs:
        if not Path(d).is_dir():
            raise ScenarioError(str(d), "no such folder (report DIR... takes result folders)")
        walk(Path(d))
    return found


def _slug(text: str) -> str:
    from snake_mj.experiments.study import slug

    return slug(text).lower()


def _unique(slug: str, taken: set[str]) -> str:
    s, i = slug, 2
    while s in taken:
        s, i = f"{slug}-{i}", i + 1
    taken.add(s)
    return s


def _clear(out: Path) -> None:
    """Empty ``out`` if it is the report's own (has ``pages.json``) or empty; refuse anything else."""
    if not out.exists():
        return
    if any(out.iterdir()) and not (out / MANIFEST).exists():
        raise ScenarioError("--out", f"{out} is not empty and holds no {MANIFEST}: not a results folder of "
                            "snake-mj report (it would be emptied)")
    for p in out.iterdir():
        shutil.rmtree(p) if p.is_dir() else p.unlink()


def build(dirs: list[Path], out: Path, main: Path | None = None, note: str = "",
          max_rrd_mb: float = MAX_RRD_MB, summary: str = "") -> list[dict[str, str]]:
    """Write the results pages of every result found under ``dirs`` into ``out``.

    Args:
        dirs: result folders (a study's, a board's, a run folder, or folders holding them).
        out: the pages' folder (``docs/results`` for the site); emptied first.
        main: the main job's run folder (default: the first run folder found with a ``video.mp4``).
        note: a sentence shown at the top of every page (for example that the runs were shortened).
        max_rrd_mb: copy a run's ``run.rrd`` up to this size.
        summary: a sentence for the index page only (``scripts/make_results.sh``: its wall time).

    Returns:
        The manifest, one ``{"file", "title", "kind", "section", "nav", "source", "commit",
            "date"}`` per page (``section`` and ``nav``: its group and its name in the site's
            navigation).

    Raises:
        ScenarioError: a folder that does not exist, an ``out`` that is not the report's, a
            result file that is not valid JSON.
    """
    out = Path(out)
    found = find_results([Path(d) for d in dirs])
    if main is None:
        main = next((d for f, d in found if f == "metrics.json" and (d / "video.mp4").exists()), None)
    elif not (Path(main) / "metrics.json").exists():
        raise ScenarioError("--main", f"{main}: not a run folder (metrics.json expected)")
    elif all(d.resolve() != Path(main).resolve() for _, d in found):
        found.append(("metrics.json", Path(main)))
    _clear(out)
    out.mkdir(parents=True, exist_ok=True)
    if main is not None:
        verdicts = main_verdicts(found, _load(Path(main) / "metrics.json"))
        if verdicts:
            (out / "main").mkdir(parents=True, exist_ok=True)
            (out / "main" / VERDICTS).write_text(json.dumps(verdicts, indent=1, ensure_ascii=False) + "\n")
    taken: set[str] = {"index", "main"}
    made: list[tuple[Page, str]] = []
    for fname, d in found:
        data = _load(d / fname)
        if fname == "metrics.json" and main is not None and d.resolve() == Path(main).resolve():
            page = Page(out, "main", f"The main job: {data.get('scenario', d.name)} on {data.get('engine', '?')}",
                        "main", str(d))
        else:
            page = _page_for(fname, d, data, out, taken)
        page.source_dir = d
        _write_page(fname, d, data, page, note, max_rrd_mb)
        _write_data(fname, d, data, page)
        made.append((page, fname))
    manifest = [{**p.entry(), "section": SECTIONS.get(p.kind, p.kind), "nav": _nav_title(p), "data": f"{p.slug}/{f}"}
                for p, f in sorted(made, key=lambda pf: _order(pf[0]))]
    (out / MANIFEST).write_text(json.dumps(manifest, indent=2, ensure_ascii=False))
    (out / SETTINGS).write_text(json.dumps({"note": note, "summary": summary, "max_rrd_mb": max_rrd_mb}, indent=2,
                                           ensure_ascii=False))
    _index(out, manifest, note, summary)
    return manifest


def _write_page(fname: str, d: Path, data: Any, page: Page, note: str, max_rrd_mb: float, date: str = "") -> None:
    if note:
        page.add('!!! warning "About these numbers"', "", f"    {note}", "")
    _render(fname, d, data, page, max_rrd_mb, date)
    page.write()


def _portable_paths(v: Any, src: Path) -> Any:
    """``v`` with every string that names an existing absolute folder or file made relative: to the
    result folder ``src`` when under it, else as the manifest names folders (relative to the
    current folder, or the name alone)."""
    from snake_mj.report.markdown import _portable

    if isinstance(v, dict):
        return {k: _portable_paths(x, src) for k, x in v.items()}
    if isinstance(v, list):
        return [_portable_paths(x, src) for x in v]
    if isinstance(v, str) and v.startswith("/") and "\n" not in v and Path(v).exists():
        try:
            return Path(v).resolve().relative_to(src.resolve()).as_posix()
        except ValueError:
            return _portable(v)
    return v


def _write_data(fname: str, d: Path, data: Any, page: Page) -> None:
    """The page's result file (and the files its renderer reads beside it) into its folder, with
    portable paths (:func:`_portable_paths`)."""
    dest = page.root / page.slug
    dest.mkdir(parents=True, exist_ok=True)
    for name in (fname, *EXTRA_DATA):
        if (d / name).is_file() and (d / name).resolve() != (dest / name).resolve():
            obj = data if name == fname else _load(d / name)
            (dest / name).write_text(json.dumps(_portable_paths(obj, d), indent=1, ensure_ascii=False) + "\n")


def main_verdicts(found: list[tuple[str, Path]], m: dict[str, Any]) -> dict[str, Any]:
    """The claims of the chapter study that decide the main job's scenario on its engine: every claim
    whose runs are all of that scenario (its own run at the study's length), with the outcome, the
    measured value and the reason; {} when no study ran that scenario."""
    scenario, engine = m.get("scenario"), m.get("engine")
    for fname, d in found:
        if fname != "claims.json":
            continue
        s = _load(d / fname)
        labels = {r["label"] for r in s.get("runs", []) if r.get("scenario") == scenario and r.get("engine") == engine
                  and not r.get("set")}
        if not labels:
            continue
        rows = [{"id": c["id"], "text": c.get("text", ""), "origin": c.get("origin", "book"),
                 "outcome": (c.get("outcome") or {}).get(engine, "not applicable"),
                 "measured": pages.measured_text(c, engine)}
                for c in s.get("claims", [])
                if {c["rule"].get("a"), c["rule"].get("b") or c["rule"].get("a")} <= labels]
        return {"study": s.get("chapter"), "title": s.get("title"), "engine": engine, "scenario": scenario,
                "duration_s": next((r["metrics"].get("duration_s") for r in s["runs"] if r["label"] in labels
                                    and r.get("engine") == engine), None), "claims": rows}
    return {}


def rebuild(out: Path) -> list[dict[str, str]]:
    """Write every page of a results folder again from the data beside it (its ``pages.json``:
    each page's ``<slug>/`` is its result folder), and the index: the committed pages are what
    their committed data gives, with no run needed. Returns the manifest.

    Raises:
        ScenarioError: ``out`` has no ``pages.json``, or a page's data file is missing.
    """
    out = Path(out)
    if not (out / MANIFEST).is_file():
        raise ScenarioError(str(out), f"no {MANIFEST}: not a results folder of snake-mj report")
    manifest = _load(out / MANIFEST)
    settings = _load(out / SETTINGS) if (out / SETTINGS).is_file() else {}
    note, max_rrd_mb = settings.get("note", ""), settings.get("max_rrd_mb", MAX_RRD_MB)
    for e in manifest:
        data_file = out / e.get("data", "")
        if not e.get("data") or not data_file.is_file():
            raise ScenarioError(str(data_file), "the page's data file is missing (regenerate with snake-mj report)")
        slug, fname = Path(e["data"]).parent.name, data_file.name
        page = Page(out, slug, e["title"], e["kind"], e["source"], source_dir=out / slug)
        _write_page(fname, out / slug, _load(data_file), page, note, max_rrd_mb, e.get("date") or "")
    _index(out, manifest, note, settings.get("summary", ""))
    return manifest


def _nav_title(p: Page) -> str:
    """The page's short name in the navigation: a study's title up to its colon ("Chapter 2"), a
    run's scenario and engine, the others' titles."""
    if p.kind in ("study", "run", "sweep", "tune"):
        head, _, tail = p.title.partition(": ")
        return head if p.kind == "study" else (tail or head)
    return p.title


def _order(p: Page) -> tuple[int, str]:
    kinds = list(SECTIONS)
    return kinds.index(p.kind) if p.kind in kinds else len(kinds), p.slug


def _load(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ScenarioError(str(path), f"not a readable JSON file: {e}") from None


def _page_for(fname: str, d: Path, data: Any, out: Path, taken: set[str]) -> Page:
    """The page (slug, title, kind) of one result file."""
    if fname == "claims.json":
        return Page(out, _unique(_slug(data.get("chapter") or d.name), taken), data.get("title") or d.name, "study",
                    str(d))
    if fname == "leaderboard.json":
        if data.get("learned") == "transfer":  # the learned policies on both engines: the sim-to-sim page
            return Page(out, _unique("transfer", taken), "Transfer: the learned policies and the book's laws across "
                        "the engines", "leaderboard", str(d))
        if data.get("gains") in ("both", "all", "tuned"):  # a board of the tuned gains (snake-mj tune) has its own page
            names = [t["name"] for t in data.get("tasks") or [] if isinstance(t, dict) and t.get("name")]
            # one page per board: a board of one task is named by it, as the campaign runs one per task
            slug = f"leaderboard-tuned-{_slug(names[0])}" if len(names) == 1 else "leaderboard-tuned"
            on = f" on {', '.join(names)}" if names else ""
            return Page(out, _unique(slug, taken), f"Leaderboard: book and tuned gains{on}, seeds from "
                        f"{data.get('seed_start', 0)}", "leaderboard", str(d))
        return Page(out, _unique("leaderboard", taken), "Leaderboard", "leaderboard", str(d))
    if fname == "crosscheck.json":
        return Page(out, _unique("crosscheck", taken), "Model fidelity: the cross-check", "crosscheck", str(d))
    if fname == "bench.json":
        if isinstance(data, dict) and "summary" in data:
            return Page(out, _unique("executors", taken), "Executor throughput", "executors", str(d))
        return Page(out, _unique("bench", taken), "Performance: snake-mj bench", "bench", str(d))
    if fname == "tune.json":
        parts = [str(data.get(k)) for k in ("task", "controller", "engine") if isinstance(data, dict) and data.get(k)]
        title = "Tuning: " + (" · ".join(parts) if parts else d.name)
        return Page(out, _unique(_slug("tune-" + "-".join(parts or [d.name])), taken), title, "tune", str(d))
    if fname == "train.json":
        parts = [str(data.get(k)) for k in ("task", "algo", "engine") if isinstance(data, dict) and data.get(k)]
        algo, task, engine = str(data.get("algo", "")).upper(), data.get("task", d.name), data.get("engine", "?")
        title = f"Learning: {algo} on {task} ({engine})"
        return Page(out, _unique(_slug("train-" + "-".join(parts or [d.name])), taken), title, "train", str(d))
    if fname == "sweep.json":
        name = Path(str(data.get("scenario") or d.name)).stem
        return Page(out, _unique(_slug(f"sweep-{name}"), taken), f"Sweep: {name}", "sweep", str(d))
    title = f"Run: {data.get('scenario', d.name)} on {data.get('engine', '?')}"
    return Page(out, _unique(_slug(f"run-{d.name}"), taken), title, "run", str(d))


def _render(fname: str, d: Path, data: Any, page: Page, max_rrd_mb: float, date: str = "") -> None:
    if fname == "claims.json":
        pages.study(d, data, page)
    elif fname == "leaderboard.json":
        pages.leaderboard(d, data, page)
    elif fname == "crosscheck.json":
        pages.crosscheck(d, data, page)
    elif fname == "bench.json":
        prov = data.get("provenance") if isinstance(data, dict) else None
        if prov is None and (d / "provenance.json").exists():  # snake-mj bench: beside its list of rows
            prov = _load(d / "provenance.json")
        (pages.executors if page.kind == "executors" else pages.bench)(d, data, page, prov)
    elif fname == "tune.json":
        pages.tune(d, data, page)
    elif fname == "train.json":
        pages.training(d, data, page)
    elif fname == "sweep.json":
        pages.sweep(d, data, page)
    else:
        run_page(d, data, page, max_rrd_mb, date)


def run_command(m: dict[str, Any]) -> str:
    """The ``snake-mj run`` command of a run folder, rebuilt from its resolved scenario: the catalogue
    scenario plus a ``--set`` for each key that differs (``--duration``, ``--seed`` for those two)."""
    import tomllib

    from snake_mj.scenarios import catalog_names, load

    name, engine = m.get("scenario", ""), m.get("engine", "mujoco")
    video = " --video" if m.get("video") else ""
    if name not in catalog_names() or not m.get("scenario_file"):
        return f"snake-mj run scenario.toml --engine {engine}{video}  # the folder's resolved scenario"
    import tomli_w

    ran, base = _flat(tomllib.loads(m["scenario_file"])), _flat(load(name).data)
    flags, sets = [f"snake-mj run {name} --engine {engine}"], []
    for k in sorted(set(ran) | set(base)):
        if ran.get(k) == base.get(k) or k not in ran:
            continue
        if k == "duration_s":
            flags.append(f"--duration {fmt(ran[k], 6)}")
        elif k == "seed":
            flags.append(f"--seed {ran[k]}")
        else:
            sets.append(f"--set {k}={tomli_w.dumps({'v': ran[k]}).partition('=')[2].strip()}")
    return " ".join(flags + sets) + video


def _flat(tree: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in tree.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def video_frame(video: Path, dest: Path, at: float = 0.5) -> Path | None:
    """Write the frame at fraction ``at`` of ``video`` as a PNG (None if the video cannot be read)."""
    import imageio_ffmpeg
    import numpy as np
    from PIL import Image

    try:
        reader = imageio_ffmpeg.read_frames(str(video))
        meta = next(reader)
        w, h = meta["size"]
        target = int(at * float(meta.get("duration") or 0.0) * float(meta.get("fps") or 0.0))
        frame = None
        for i, raw in enumerate(reader):
            frame = raw
            if i >= target:
                break
        reader.close()
    except (OSError, RuntimeError, StopIteration):
        return None
    if frame is None:
        return None
    dest.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.frombuffer(frame, np.uint8).reshape(h, w, 3)).save(dest)
    return dest


def run_page(d: Path, m: dict[str, Any], page: Page, max_rrd_mb: float = MAX_RRD_MB, date: str = "") -> None:
    """A run folder: status, main metrics, the video and a frame of it, the figures, the recording
    (``date``: the run's, else its ``metrics.json``'s modification time)."""
    prov = m.get("provenance")
    date = date or time.strftime("%Y-%m-%dT%H:%M:%S+00:00", time.gmtime((d / "metrics.json").stat().st_mtime))
    page.commit, page.date = short_commit(prov), date
    page.add(f"{badge(m.get('status', '?'), m.get('reason') or '')} `{m.get('scenario')}` on {m.get('engine')}, "
             f"{fmt(m.get('duration_s'))} s simulated, controller `{m.get('controller', '?')}`.", "")
    page.add(*provenance_lines(prov, date=f"{date} (metrics.json written)",
                               command=run_command(m) + "  # rebuilt from the folder's scenario.toml"))
    keys = m.get("main_metrics") or []
    page.add("## Metrics", "", *table(["metric", "value"], [[f"`{k}`", fmt(m.get(k), 4)] for k in keys]))
    _against_the_book(page, m)
    if (d / "video.mp4").exists():
        frame = video_frame(d / "video.mp4", page.root / page.slug / "frame.png")
        poster = frame.relative_to(page.root).as_posix() if frame else None
        page.add("## Video", "")
        page.video(d / "video.mp4", poster)  # the frame is its poster (and the home page's picture)
    page.figures(sorted((d / "figures").glob("*.png")), "figures", "## Figures")
    rrd = d / "run.rrd"
    if rrd.exists():
        size = rrd.stat().st_size / 1e6
        page.add("## Recording", "")
        if size <= max_rrd_mb:
            rel = page.copy(rrd)
            page.add(f"[run.rrd]({rel}) ({size:.1f} MB): open it with `rerun run.rrd`, or in the browser with "
                     "`rerun --web-viewer run.rrd` (see the recordings page).", "")
        else:
            page.add(f"`run.rrd` ({size:.0f} MB, above the {max_rrd_mb:g} MB the pages carry) stays in `{d}`.", "")


def _against_the_book(page: Page, m: dict[str, Any]) -> None:
    """The main job against the book: its speed as a fraction of v_ref with the loop's equilibrium, and
    the chapter study's verdicts on the same scenario and engine (``verdicts.json`` beside the page)."""
    ratio, eq, vt = m.get("mean_vt_over_vref"), m.get("vt_error_at_equilibrium_mps"), m.get("mean_vt_error_mps")
    f = page.root / page.slug / VERDICTS
    if ratio is None and not f.is_file():
        return
    page.add("## Against the book", "")
    if ratio is not None:
        page.add(f"The snake settles at v_t = {fmt(ratio)} v_ref (mean v_t {fmt(m.get('mean_vt_mps'))} m/s after "
                 f"settling): its velocity loop drives λ̇ + k ṽ_t to zero, so ṽ_t settles at −λ̇/k = {fmt(eq)} m/s "
                 f"for the mean λ̇ of {fmt(m.get('mean_gait_frequency_radps'))} rad/s it runs at (measured ṽ_t "
                 f"{fmt(vt)} m/s): no law of the book tracks v_ref exactly while its gait runs.", "")
    if f.is_file():
        v = json.loads(f.read_text())
        page.add(f"The book's claims on this scenario and engine, from [{v.get('title')}]({v.get('study')}.md) "
                 f"({fmt(v.get('duration_s'))} s runs; this page's run is {fmt(m.get('duration_s'))} s):", "",
                 *table(["claim", "outcome", "measured"],
                        [[f"`{c['id']}`: {c['text']}" + (" *(the project's question)*" if c["origin"] == "project"
                                                          else ""), badge(c["outcome"]), c["measured"]]
                         for c in v.get("claims", [])]))


def _index(out: Path, manifest: list[dict[str, str]], note: str, summary: str) -> None:
    lines = ["# Results", "", "Every page here is generated by `snake-mj report` from the result files "
             "(`scripts/make_results.sh` regenerates them all); none is typed by hand.", ""]
    if summary:
        lines += [summary, ""]
    if note:
        lines += ['!!! warning "About these numbers"', "", f"    {note}", ""]
    rows = [[f"[{p['title']}]({p['file']})", SECTIONS.get(p["kind"], p["kind"]), f"`{p['commit']}`", p["date"] or "–"]
            for p in manifest]
    lines += table(["page", "what", "commit", "date"], rows)
    (out / "index.md").write_text("\n".join(lines).rstrip() + "\n")


__all__ = ["MAX_RRD_MB", "RESULT_FILES", "SECTIONS", "build", "find_results", "rebuild", "run_command", "run_page",
           "video_frame"]
