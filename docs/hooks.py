"""MkDocs hooks of the site (``hooks:`` in mkdocs.yml).

- ``on_config``: the generated results pages (``docs/results/pages.json``, written by
  ``snake-mj report``) go into the navigation under "Results", grouped by what they are, so that
  regenerating them needs no edit of mkdocs.yml.
- ``on_post_build``: rerun's web viewer, as the rerun-sdk package serves it (``rerun --serve-web``:
  the viewer's wasm and JavaScript are built into its binary, nothing is downloaded), is saved
  into the site as ``rerun-viewer/``; the recordings page embeds it. Its links to web fonts are
  removed, so that it makes no request to the network. Without the rerun
  binary the site is built without the viewer and the page says how to open a recording instead.
"""

from __future__ import annotations

import json
import logging
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

log = logging.getLogger("mkdocs.hooks.snake_mj")

VIEWER_FILES = ("index.html", "re_viewer.js", "re_viewer_bg.wasm", "favicon.ico", "sw.js")
VIEWER_DIR = "rerun-viewer"


def on_config(config, **kwargs):
    manifest = Path(config["docs_dir"]) / "results" / "pages.json"
    pages = json.loads(manifest.read_text()) if manifest.exists() else []
    sections: dict[str, list] = {}
    for p in pages:
        entry = {p.get("nav") or p["title"]: f"results/{p['file']}"}
        sections.setdefault(p.get("section") or p["kind"], []).append(entry)
    # pages that scripts write beside the report's (scripts/channel_speed_map.py): a Markdown file in
    # a results subfolder, titled by its first heading
    listed = {f"results/{p['file']}" for p in pages}
    for md in sorted((Path(config["docs_dir"]) / "results").glob("*/*.md")):
        rel = md.relative_to(config["docs_dir"]).as_posix()
        if rel not in listed:
            head = next((ln[2:].strip() for ln in md.read_text().splitlines() if ln.startswith("# ")), md.stem)
            sections.setdefault("Analyses", []).append({head: rel})
    results = [{"Overview": "results/index.md"}] + [{k: v} for k, v in sections.items()]
    nav = config["nav"] or []
    for i, item in enumerate(nav):
        if isinstance(item, dict) and "Results" in item:
            nav[i] = {"Results": results}
    return config


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _rerun_binary() -> str | None:
    here = Path(sys.executable).parent / "rerun"
    return str(here) if here.exists() else shutil.which("rerun")


def _get(url: str, timeout: float = 10.0) -> bytes:
    with urllib.request.urlopen(url, timeout=timeout) as r:  # noqa: S310 (localhost only)
        return r.read()


def offline_index(html: str) -> str:
    """The viewer's index.html without its requests for web fonts (its analytics script loads only
    on app.rerun.io, so nothing else goes to the network)."""
    return re.sub(r"<link\b[^>]*fonts\.(?:googleapis|gstatic)\.com[^>]*>\s*", "", html, flags=re.S)


def save_viewer(dest: Path) -> bool:
    """Save the rerun-sdk's bundled web viewer into ``dest`` (True on success)."""
    exe = _rerun_binary()
    if exe is None:
        return False
    web, grpc = _free_port(), _free_port()
    env = {**os.environ, "RERUN_ANALYTICS": "0"}
    cmd = [exe, "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(web), "--port", str(grpc)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    try:
        deadline = time.monotonic() + 20.0
        while True:
            try:
                index = _get(f"http://127.0.0.1:{web}/").decode()
                break
            except OSError:
                if time.monotonic() > deadline or proc.poll() is not None:
                    log.info("rerun's web viewer did not start: the site is built without it")
                    return False
                time.sleep(0.2)
        dest.mkdir(parents=True, exist_ok=True)
        (dest / "index.html").write_text(offline_index(index))
        for name in VIEWER_FILES[1:]:
            try:
                (dest / name).write_bytes(_get(f"http://127.0.0.1:{web}/{name}", 60.0))
            except OSError:
                if name in ("re_viewer.js", "re_viewer_bg.wasm"):
                    log.info("rerun's web viewer: %s missing; the site is built without it", name)
                    shutil.rmtree(dest, ignore_errors=True)
                    return False
        return True
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()


def on_post_build(config, **kwargs):
    if os.environ.get("SNAKE_MJ_DOCS_NO_VIEWER") == "1":
        return
    exe = _rerun_binary()
    if exe is None:
        log.info("rerun not found: the site is built without the embedded viewer")
        return
    # saved once per rerun-sdk version (mkdocs serve rebuilds on every edit), then copied into the site
    try:
        from importlib.metadata import version

        key = version("rerun-sdk")
    except Exception:  # noqa: BLE001 (a rerun on PATH without the package's metadata)
        key = f"{Path(exe).stat().st_size}-{int(Path(exe).stat().st_mtime)}"
    cache = Path(tempfile.gettempdir()) / f"snake_mj-rerun-viewer-{key}"
    if not cache.exists():
        tmp = cache.with_name(f"{cache.name}.tmp{os.getpid()}")
        if not save_viewer(tmp):
            return
        try:
            tmp.rename(cache)  # whole or not at all: another build may be reading it
        except OSError:  # another build saved it first
            shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(cache, Path(config["site_dir"]) / VIEWER_DIR, dirs_exist_ok=True)
