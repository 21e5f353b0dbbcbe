"""A regular install works (issue 22, part 1): the wheel built from this checkout, installed with
the pinned versions into a fresh virtual environment, lists every task and runs every robot kind
on both engines from a folder outside the source tree.

Budget (the CI machine has 2 cores): the wheel is built once and installed without its
dependencies; the fresh environment reaches the dependencies of this checkout's environment (which
``scripts/setup.sh`` installs at the pinned versions of ``scripts/constraints.txt``) through a
``.pth`` file, and ``pip check`` there confirms that they satisfy the wheel's requirements.
Installing the pinned set again from the index took most of this module's minute, and is what
the set-up itself does on CI. Most runs use the reference numpy kernels (``--set
kernels="numpy"``), because numba compiles from scratch in a fresh environment; the planar robot
on the analytic engine runs with the default numba kernels, so that the compiled path (its plant,
the loop's kernels, the on-disk cache) is exercised from the wheel too. The only skip is a Python
that cannot create a virtual environment (no ``ensurepip``).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from snake_mj.experiments.tasks import task_names
from snake_mj.scenarios import ENGINES, ROBOT_KINDS, load

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
REPRESENTATIVE = {"planar": "gait", "channel": "ch6-channel", "double-pendulum": "ex-double-pendulum",
                  "wmr": "ex-wmr-circle"}
"""One catalog scenario per robot kind."""
COMPILED = {("planar", "analytic")}
"""(robot kind, engine) run with the default (numba) kernels; the others with ``kernels = "numpy"``."""
NOT_BUILT = shutil.ignore_patterns(".git", ".venv*", "venv", "build", "dist", "*.egg-info", "__pycache__",
                                   ".pytest_cache", "runs", "out")
"""What a checkout may hold besides its sources (never part of a build)."""


def _run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None, timeout: float = 600
         ) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def _outside_env(tmp: Path) -> dict[str, str]:
    """The environment of a user's shell: nothing points at this checkout, a cache of its own."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP")}
    env["NUMBA_CACHE_DIR"] = str(tmp / "numba-cache")
    return env


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path]:
    """(the virtual environment's python, a folder outside the source tree, the wheel)."""
    tmp = tmp_path_factory.mktemp("wheel")
    venv = tmp / "venv"
    r = _run([sys.executable, "-m", "venv", str(venv)], tmp, timeout=300)
    if r.returncode != 0:
        pytest.skip(f"cannot create a virtual environment with {sys.executable} -m venv: {r.stderr.strip()[-300:]}")
    src = tmp / "src"  # a copy: setuptools' build/ folder in a checkout can carry files deleted since
    shutil.copytree(ROOT, src, ignore=NOT_BUILT)
    r = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp / "dist"), str(src)], tmp)
    assert r.returncode == 0, f"pip wheel failed:\n{r.stdout}\n{r.stderr}"
    (wheel,) = (tmp / "dist").glob("snake_mj-*.whl")
    py = venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    site = _run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp).stdout.strip()
    deps = [p for p in sys.path if p.endswith("site-packages") and Path(p).is_dir()]
    (Path(site) / "_snake_mj_test_deps.pth").write_text("\n".join(deps) + "\n")  # plain paths: no editable finder
    r = _run([str(py), "-m", "pip", "install", "-q", "--no-compile", "--no-deps", str(wheel)], tmp,
             env=_outside_env(tmp), timeout=900)
    assert r.returncode == 0, f"pip install of the wheel failed:\n{r.stdout}\n{r.stderr}"
    r = _run([str(py), "-m", "pip", "check"], tmp, env=_outside_env(tmp), timeout=300)
    # the wheel's own requirements (a fresh venv's own older setuptools may shadow the pinned one that
    # a dependency such as torch asks for: not the wheel's business)
    ours = [ln for ln in r.stdout.splitlines() if ln.lower().startswith(("snake-mj", "snake_mj"))]
    assert ours == [], f"the wheel's requirements are not met by the pinned set:\n{r.stdout}\n{r.stderr}"
    outside = tmp / "outside"
    outside.mkdir()
    if shutil.which("git"):  # the install inside someone's repository must not take that repository's commit
        for cmd in (["init", "-q"], ["-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "--allow-empty",
                                     "-m", "a user's project"]):
            assert _run(["git", *cmd], tmp).returncode == 0
    return py, outside, wheel


def test_wheel_holds_every_source_and_data_file(installed: tuple[Path, Path, Path]) -> None:
    _, _, wheel = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    wanted = {p.relative_to(ROOT).as_posix() for pkg in ("snake_mj", "controllers")
              for p in (ROOT / pkg).rglob("*") if p.suffix in (".py", ".toml") and "__pycache__" not in p.parts}
    assert wanted - names == set(), "missing from the wheel"
    assert any(n.startswith("snake_mj/robots/") for n in names)


def test_installed_package_is_not_the_checkout(installed: tuple[Path, Path, Path]) -> None:
    py, outside, _ = installed
    r = _run([str(py), "-c", "import controllers, snake_mj; print(snake_mj.__file__); print(controllers.__file__)"],
             outside, env=_outside_env(outside.parent))
    assert r.returncode == 0, r.stderr
    for f in r.stdout.split():
        assert Path(f).resolve().is_relative_to(py.parent.parent.resolve()), f"imported {f}, not the installed copy"


def test_list_tasks_names_every_task(installed: tuple[Path, Path, Path]) -> None:
    py, outside, _ = installed
    r = _run([str(py.parent / "snake-mj"), "list", "--tasks"], outside, env=_outside_env(outside.parent))
    assert r.returncode == 0, r.stderr
    listed = {line.split()[0] for line in r.stdout.splitlines() if line and not line[0].isspace()}
    assert set(task_names()) <= listed and task_names(), r.stdout


def test_every_robot_kind_runs_on_both_engines(installed: tuple[Path, Path, Path]) -> None:
    py, outside, _ = installed
    assert set(REPRESENTATIVE) == set(ROBOT_KINDS), "give every robot kind a scenario in REPRESENTATIVE"
    for kind, name in REPRESENTATIVE.items():
        assert load(name).robot_kind == kind
    cases = [(kind, name, engine) for kind, name in REPRESENTATIVE.items() for engine in ENGINES]

    def run(case: tuple[str, str, str]) -> tuple[tuple[str, str, str], subprocess.CompletedProcess, Path]:
        kind, name, engine = case
        out = outside / f"{name}-{engine}"
        cmd = [str(py.parent / "snake-mj"), "run", name, "--engine", engine, "--duration", "1", "--no-rrd",
               "--quiet", "--out", str(out)]
        if (kind, engine) not in COMPILED:
            cmd += ["--set", 'kernels="numpy"']
        return case, _run(cmd, outside, env=_outside_env(outside.parent)), out

    # the compiled cases first and one at a time (each fills the shared numba cache), then two at a time
    compiled = [c for c in cases if (c[0], c[2]) in COMPILED]
    results = [run(c) for c in compiled]
    with ThreadPoolExecutor(2) as pool:
        results += list(pool.map(run, [c for c in cases if (c[0], c[2]) not in COMPILED]))
    for case, r, out in results:
        assert r.returncode == 0, f"{case}: exit {r.returncode}\n{r.stdout}\n{r.stderr[-3000:]}"
        m = json.loads((out / "metrics.json").read_text())
        assert m["status"] == "completed" and m["duration_s"] == 1.0 and m["engine"] == case[2], case
        assert (out / "timeseries.npz").is_file() and (out / "scenario.toml").is_file(), case
        prov = m["provenance"]
        assert prov["source_sha256"] and prov["git_commit"] is None, f"{case}: provenance {prov}"
