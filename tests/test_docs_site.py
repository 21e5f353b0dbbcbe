"""The documentation site (issue 25): ``mkdocs build --strict``, then the home page, the leaderboard
and a chapter's pages opened in headless Chromium: every image each page references was served
and decoded, its tables have rows, its video exists; a screenshot of each is kept.

Chromium is Debian's ``chromium`` (``.ci/run`` and ``scripts/setup.sh`` install it); where it is
missing the browser test says so and skips. The screenshots go to ``$SNAKE_MJ_SCREENSHOTS`` when
set, else into the test's temporary folder (its path is printed).
"""

from __future__ import annotations

import contextlib
import functools
import html
import http.server
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
PAGES = ("index.html", "results/leaderboard.html", "chapters/ch2.html", "results/ch2.html")
"""The home page, the leaderboard, a chapter's hand-written page and its generated results."""

# runs in the page after its load event: what the browser made of every image, table and video
CHECK_JS = """
window.addEventListener("load", async () => {
  const imgs = Array.from(document.images).map(i => ({src: i.currentSrc || i.src, complete: i.complete,
                                                      width: i.naturalWidth}));
  const tables = Array.from(document.querySelectorAll("article table")).map(t => t.rows.length);
  const videos = [];
  for (const v of document.querySelectorAll("video")) {
    const r = await fetch(v.currentSrc || v.src, {method: "HEAD"});
    videos.push({src: v.currentSrc || v.src, status: r.status, type: r.headers.get("content-type")});
  }
  const pre = document.createElement("pre");
  pre.id = "sm-check";
  pre.textContent = JSON.stringify({imgs, tables, videos, title: document.title});
  document.body.appendChild(pre);
});
"""


def _mkdocs_missing() -> str | None:
    for mod in ("mkdocs", "material", "mkdocstrings_handlers.python"):
        try:
            if importlib.util.find_spec(mod) is None:
                return mod
        except ModuleNotFoundError:
            return mod
    return None


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    missing = _mkdocs_missing()
    if missing:
        pytest.skip(
            f"{missing} is not installed: the docs extra (pip install -e '.[docs]'; scripts/setup.sh installs it)"
        )
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)], cwd=ROOT,
                       capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return out


def test_site_builds_strict_with_every_page(site: Path) -> None:
    """Every page of docs/ (hand-written and generated) is built, and the generated ones are in the
    navigation (a page left out of it is a warning, which --strict turns into a failure)."""
    for md in (ROOT / "docs").rglob("*.md"):
        rel = md.relative_to(ROOT / "docs")
        if rel.parts[0] == "screenshots":
            continue
        assert (site / rel.with_suffix(".html")).exists(), rel
    manifest = json.loads((ROOT / "docs" / "results" / "pages.json").read_text())
    home = (site / "index.html").read_text()
    for p in manifest:
        assert f'href="results/{p["file"][:-3]}.html"' in home, p["file"]  # in the navigation
    ref = (site / "reference.html").read_text()
    assert 'id="snake_mj.api.run"' in ref and "duration_s" in ref  # mkdocstrings rendered the docstrings


class _Handler(http.server.SimpleHTTPRequestHandler):
    """Serves the built site; HTML pages get the check script (the built files stay as they are).
    The paths requested are kept in ``requested`` (what the browser asked for)."""

    requested: list[str] = []

    def log_message(self, *args) -> None:
        pass

    def send_head(self):  # noqa: ANN201 (http.server's own signature)
        self.requested.append(self.path.split("?")[0])
        path = self.translate_path(self.path)
        if not path.endswith(".html") or not os.path.isfile(path):
            return super().send_head()
        body = Path(path).read_text().replace("</body>", f"<script>{CHECK_JS}</script></body>").encode()
        self.send_response(200)
        self.send_header("Content-Type", "text/html; charset=utf-8")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        import io

        return io.BytesIO(body)


@pytest.fixture(scope="module")
def server(site: Path):
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(_Handler, directory=str(site)))
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()


@contextlib.contextmanager
def _chromium_env() -> Iterator[dict[str, str]]:
    """The environment for a Chromium start, with a temporary folder of its own that is removed
    after: its singleton socket (``org.chromium.Chromium.*``) would otherwise stay in the system's
    temporary folder, one per start (a short path: a socket's is at most 107 bytes)."""
    with tempfile.TemporaryDirectory(prefix="snake-mj-chromium-") as tmp:
        yield {**os.environ, "TMPDIR": tmp}


_HEADLESS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--no-first-run")
"""Chromium's flags for every start here: headless, no sandbox (root in CI), nothing from the network."""


def _chromium(profile: Path, *args: str) -> subprocess.CompletedProcess:
    base = [CHROMIUM, *_HEADLESS, "--hide-scrollbars", f"--user-data-dir={profile}"]
    with _chromium_env() as env:
        return subprocess.run(base + list(args), capture_output=True, text=True, timeout=120, env=env)


@pytest.fixture(scope="module")
def shots(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = Path(os.environ.get("SNAKE_MJ_SCREENSHOTS") or tmp_path_factory.mktemp("screenshots"))
    d.mkdir(parents=True, exist_ok=True)
    print(f"screenshots: {d}")
    return d


@pytest.mark.parametrize("page", PAGES)
def test_page_in_chromium(site: Path, server: str, shots: Path, tmp_path: Path, page: str) -> None:
    if CHROMIUM is None:
        pytest.skip("chromium is not installed (Debian: apt-get install chromium; .ci/run and scripts/setup.sh "
                    "install it where apt-get is available)")
    url = f"{server}/{page}"
    r = _chromium(tmp_path / "profile", "--virtual-time-budget=15000", "--dump-dom", url)
    found = re.search(r'<pre id="sm-check">(.*?)</pre>', r.stdout, re.S)
    assert found, f"{page}: no check result in the DOM (chromium rc {r.returncode}): {r.stderr[-2000:]}"
    check = json.loads(html.unescape(found.group(1)))
    source = (site / page).read_text()
    referenced = re.findall(r'<img[^>]+src="([^"]+)"', source)
    assert referenced and len(check["imgs"]) >= len(referenced), f"{page}: images {referenced}, {check['imgs']}"
    for src in referenced:  # every image the page references exists in the built site ...
        assert (site / Path(page).parent / src).resolve().is_file(), f"{page}: {src} missing from the site"
    for img in check["imgs"]:  # ... and the browser loaded and decoded it
        assert img["complete"] and img["width"] > 0, f"{page}: image not loaded: {img['src']}"
    assert len(check["tables"]) == source.count("<table"), f"{page}: {check['tables']} rendered"
    assert all(rows >= 2 for rows in check["tables"]), f"{page}: a table without rows: {check['tables']}"
    if page.startswith("results/"):
        assert check["tables"], f"{page}: a results page without its tables"
    for v in check["videos"]:
        assert v["status"] == 200 and v["type"] == "video/mp4", f"{page}: {v}"
    png = shots / (page.replace("/", "_").replace(".html", ".png"))
    r = _chromium(tmp_path / "profile2", "--window-size=1280,1600", f"--screenshot={png}", url)
    assert png.exists() and png.stat().st_size > 10_000, f"{page}: no screenshot ({r.stderr[-1000:]})"


def test_rerun_viewer_embedded(site: Path, server: str, tmp_path: Path) -> None:
    """rerun-sdk's own web viewer is saved into the site (docs/hooks.py), and on the recordings
    page Chromium starts it and it fetches the main job's recording from the site, offline."""
    viewer = site / "rerun-viewer"
    if not (viewer / "index.html").exists():
        pytest.skip("the site was built without rerun's web viewer (the rerun binary did not serve it)")
    assert (viewer / "re_viewer_bg.wasm").stat().st_size > 1_000_000
    assert (viewer / "re_viewer.js").exists()
    assert "fonts.googleapis.com" not in (viewer / "index.html").read_text()
    page = (site / "recordings.html").read_text()
    assert 'id="sm-rerun-viewer"' in page and "rerun-viewer/index.html" in page and "results/main/run.rrd" in page
    if CHROMIUM is None:
        pytest.skip("chromium is not installed: the viewer's start is not checked")
    if not (site / "results" / "main" / "run.rrd").exists():
        pytest.skip("the main job's run.rrd was not copied into the site (larger than the report's --max-rrd-mb)")
    import time

    _Handler.requested.clear()
    base = [CHROMIUM, *_HEADLESS, f"--user-data-dir={tmp_path}", "--remote-debugging-port=0",
            f"{server}/recordings.html"]
    with _chromium_env() as env:
        proc = subprocess.Popen(base, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        try:
            deadline = time.monotonic() + 90.0
            while "/results/main/run.rrd" not in _Handler.requested and time.monotonic() < deadline:
                time.sleep(0.2)
        finally:
            proc.terminate()
            proc.wait(timeout=30)
    asked = set(_Handler.requested)
    assert {"/rerun-viewer/index.html", "/rerun-viewer/re_viewer_bg.wasm", "/results/main/run.rrd"} <= asked, asked
