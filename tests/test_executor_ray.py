"""The executors: local pool and Ray (one module-scoped local Ray), as the sweep and the leaderboard use them.

Checks that the two executors give the same sweep, that on Ray the driver writes the run folders,
that a worker killed in a job is a failed row, retried once, and never stops the sweep, that an
interrupted sweep keeps its completed runs and resumes (skipping them), and that a user's own
controller module reaches the Ray workers through the runtime environment.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from snake_mj.errors import ScenarioError
from snake_mj.experiments import sweep
from snake_mj.parallel import executor
from snake_mj.parallel import ray_executor as _executor_ray

try:
    import ray
except ImportError:  # CI installs the extra; a bare install skips the Ray half, saying why
    ray = None

needs_ray = pytest.mark.skipif(ray is None, reason="ray is not importable: install the extra, pip install -e '.[ray]'")

TIMING = {"wall_time_s", "real_time_factor", "controller_us_per_step"}  # the only metrics allowed to differ

LOGGED = '''
import os
from controllers.baseline import BaselineController

with open({log!r}, "a") as f:  # where this module was imported from, and by which process
    f.write(f"{{os.getpid()}} {{__file__}}\\n")

class Logged(BaselineController):
    kind = "logged"
'''

CRASH = '''
import os
from controllers.baseline import BaselineController

class Crash(BaselineController):
    kind = "crash"
    def step(self, meas):
        os._exit(3)  # the worker process dies in the middle of the run
'''


@pytest.fixture(scope="module")
def local_ray() -> str:
    """One local Ray for the module (a head node of 2 CPUs, no dashboard), its address: each sweep
    joins it as a new Ray job with its own runtime environment (``--address``), as on a cluster."""
    from ray.cluster_utils import Cluster

    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 2, "include_dashboard": False})
    yield cluster.address
    cluster.shutdown()


@pytest.fixture
def driver_writes(monkeypatch) -> list[Path]:
    """Every run folder the driver writes from a worker's returned files."""
    seen: list[Path] = []
    real = _executor_ray.write_folder

    def spy(dest: Path, files: dict[str, bytes]) -> None:
        seen.append(Path(dest))
        real(dest, files)

    monkeypatch.setattr(_executor_ray, "write_folder", spy)
    return seen


def _metrics(table: dict) -> dict[str, dict]:
    return {r["id"]: {k: v for k, v in r["metrics"].items() if k not in TIMING} for r in table["rows"]}


def _die_on_two(x: int) -> dict:
    if x == 2:
        os._exit(3)
    return {"x": x}


# ------------------------------------------------------------------ without Ray
def test_local_pool_survives_a_killed_worker() -> None:
    out = executor.LocalExecutor(2).map(_die_on_two, [1, 2, 3, 4, 5])
    assert [r.get("x") for r in out] == [1, None, 3, 4, 5]  # only the job that killed its process failed
    assert out[1]["status"] == "failed" and "worker process died" in out[1]["reason"]


def test_executor_settings_are_checked(monkeypatch) -> None:
    with pytest.raises(ScenarioError, match="--executor"):
        executor.make_executor("dask")
    with pytest.raises(ScenarioError, match="--workers"):
        executor.make_executor("local", 0)
    with pytest.raises(ScenarioError, match="--address"):
        executor.make_executor("local", 1, "auto")
    with pytest.raises(ScenarioError, match="--address"):
        executor.RayExecutor(1, "not an address")
    monkeypatch.setitem(sys.modules, "ray", None)  # as if the extra were not installed
    with pytest.raises(ScenarioError, match=r"pip install -e '\.\[ray\]'"):
        executor.make_executor("ray", 1)


def test_write_folder_is_atomic_and_stays_inside(tmp_path) -> None:
    dest = tmp_path / "runs" / "abc"
    executor.write_folder(dest, {"metrics.json": b"{}", "figures/a.png": b"png"})
    assert sorted(p.relative_to(dest).as_posix() for p in dest.rglob("*") if p.is_file()) == \
        ["figures/a.png", "metrics.json"]
    executor.write_folder(dest, {"metrics.json": b"[]"})  # a new attempt replaces the old folder
    assert [p.name for p in dest.iterdir()] == ["metrics.json"] and (dest / "metrics.json").read_bytes() == b"[]"
    with pytest.raises(ValueError, match="inside the run folder"):
        executor.write_folder(tmp_path / "x", {"../escape": b""})
    assert [p.name for p in (tmp_path / "runs").iterdir()] == ["abc"]  # no temporaries left


# ------------------------------------------------------------------ on a local Ray
SHORT = dict(engines=("analytic",), duration_s=0.1, workers=2, executor="ray")


@needs_ray
def test_ray_and_local_give_the_same_sweep_and_the_driver_writes_it(tmp_path, local_ray, driver_writes) -> None:
    grid = {"controller.omega_radps": [1.0, 2.0]}
    a = sweep.run("gait", grid, out=tmp_path / "local", **{**SHORT, "executor": "local"})
    assert driver_writes == []  # local processes write their own folders
    b = sweep.run("gait", grid, out=tmp_path / "ray", address=local_ray, **SHORT)
    assert (a["ran"], b["ran"]) == (2, 2) and all(r["status"] == "completed" for r in a["rows"] + b["rows"])
    assert _metrics(a) == _metrics(b)  # same ids (same code, scenarios, seeds), same metrics
    runs = tmp_path / "ray" / "runs"
    assert sorted(driver_writes) == sorted(runs / r["id"] for r in b["rows"])  # every folder written by the driver
    assert sorted(p.name for p in runs.iterdir()) == sorted(r["id"] for r in b["rows"])  # no temporaries
    for r in b["rows"]:
        here, there = runs / r["id"], tmp_path / "local" / "runs" / r["id"]
        assert sorted(p.relative_to(here) for p in here.rglob("*")) == \
            sorted(p.relative_to(there) for p in there.rglob("*"))
        ts_a, ts_b = np.load(here / "timeseries.npz"), np.load(there / "timeseries.npz")
        assert all(np.array_equal(ts_a[k], ts_b[k], equal_nan=True) for k in ts_a.files)


HOLD = """
import fcntl, os, sys, time
fd = os.open(sys.argv[1], os.O_RDWR)
fcntl.flock(fd, fcntl.LOCK_EX)
print("locked", flush=True)
time.sleep(60)
"""


def test_the_run_folders_of_killed_jobs_are_removed_and_live_ones_kept(tmp_path, monkeypatch) -> None:
    """A worker killed mid-job leaves its run folder and the lock file beside it, no longer locked;
    a job removes those, and keeps a folder whose lock another process holds (its job runs), a
    folder whose lock is gone, and any folder not named so. A job's own folder, made and locked
    by _run_folder, goes when the job ends, lock and all."""
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    prefix = _executor_ray.RUN_FOLDER_PREFIX
    gone, live, unlocked = (tmp_path / f"{prefix}{k}" for k in ("gone", "live", "nolock"))
    other = tmp_path / "elsewhere"
    for p in (gone, live, unlocked, other):
        (p / "figures").mkdir(parents=True)
        (p / "figures" / "cm_path.png").write_bytes(b"png")
    for p in (gone, live):
        p.with_name(p.name + ".lock").touch()
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(live) + ".lock"], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        assert _executor_ray._remove_orphans(tmp_path) == [gone]
        assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
            [live.name, live.name + ".lock", unlocked.name, other.name])
        with _executor_ray._run_folder() as d:
            (d / "metrics.json").write_text("{}")
            assert _executor_ray._remove_orphans(tmp_path) == []  # its own lock is held
            assert d.is_dir() and Path(str(d) + ".lock").is_file()
        assert not d.exists() and not Path(str(d) + ".lock").exists()
    finally:
        holder.kill()
        holder.wait()
    assert _executor_ray._remove_orphans(tmp_path) == [live]  # its holder died: the kernel dropped the lock


@needs_ray
def test_a_killed_worker_is_a_failed_row_retried_once(tmp_path, local_ray) -> None:
    crash = tmp_path / "crash.py"
    crash.write_text(CRASH)
    kinds = {"controller.kind": [f"{crash}:Crash", "baseline"]}
    for ex, died in (("ray", "worker died: WorkerCrashedError"), ("local", "worker process died")):
        t = sweep.run("ch2-baseline", kinds, out=tmp_path / ex, address=local_ray if ex == "ray" else None,
                      **{**SHORT, "executor": ex})
        rows = {r["params"]["controller.kind"]: r for r in t["rows"]}
        assert rows["baseline"]["status"] == "completed"  # the sweep went on
        bad = rows[f"{crash}:Crash"]
        assert bad["status"] == "failed" and bad["retried"] and t["retried"] == 1 and died in bad["reason"]
        assert [p.name for p in (tmp_path / ex / "runs").iterdir()] == [rows["baseline"]["id"]]
        on_disk = json.loads((tmp_path / ex / "sweep.json").read_text())["rows"]
        assert sorted(r["status"] for r in on_disk) == ["completed", "failed"]
    # the killed workers' run folders went with the executor (or with a later job on this machine)
    assert _executor_ray._remove_orphans(Path(tempfile.gettempdir())) == []


@needs_ray
def test_ctrl_c_keeps_completed_runs_and_the_rerun_skips_them(tmp_path, local_ray, monkeypatch) -> None:
    written: list[Path] = []
    real = _executor_ray.write_folder

    def interrupt_on_second(dest: Path, files: dict[str, bytes]) -> None:
        if written:
            raise KeyboardInterrupt
        real(dest, files)
        written.append(Path(dest))

    monkeypatch.setattr(_executor_ray, "write_folder", interrupt_on_second)
    grid = {"controller.omega_radps": [1.0, 1.5, 2.0]}
    with pytest.raises(KeyboardInterrupt):
        sweep.run("gait", grid, out=tmp_path, address=local_ray, **SHORT)
    runs = sorted((tmp_path / "runs").iterdir())
    assert runs == written  # the completed run, whole; nothing partial
    assert json.loads((runs[0] / "metrics.json").read_text())["status"] == "completed"
    t = sweep.run("gait", grid, out=tmp_path, **{**SHORT, "executor": "local"})  # resumed, here locally
    assert (t["skipped"], t["ran"]) == (1, 2)  # the same run ids on either executor


def _imports(log: Path) -> list[tuple[int, str]]:
    return [(int(pid), f) for pid, f in (line.split(" ", 1) for line in log.read_text().splitlines())]


@needs_ray
def test_a_user_controller_reaches_the_ray_workers(tmp_path, local_ray, monkeypatch) -> None:
    log = tmp_path / "imports.log"
    pkg = tmp_path / "src" / "userctl"  # a package the workers cannot import by themselves
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "ctl.py").write_text(LOGGED.format(log=str(log)))
    monkeypatch.syspath_prepend(str(tmp_path / "src"))  # importable on the driver only
    single = tmp_path / "mine.py"
    single.write_text(LOGGED.format(log=str(log)))
    kinds = ["userctl.ctl:Logged", f"{single}:Logged"]
    t = sweep.run("ch2-baseline", {"controller.kind": kinds}, out=tmp_path / "o", address=local_ray, **SHORT)
    assert [r["status"] for r in t["rows"]] == ["completed", "completed"], [r["reason"] for r in t["rows"]]
    remote = [f for pid, f in _imports(log) if pid != os.getpid()]
    assert any(f.endswith("userctl/ctl.py") and str(tmp_path) not in f for f in remote)  # the shipped package
    assert any(Path(f).name.startswith("snake_mj_user_") for f in remote)  # the shipped copy of mine.py
    for r in t["rows"]:  # the run folder keeps the driver's kind: same scenario, same run id as locally
        assert r["params"]["controller.kind"] in (tmp_path / "o" / "runs" / r["id"] / "scenario.toml").read_text()
    from snake_mj.cli import main

    board = ["leaderboard", "--tasks", "planar-track-v2", "--controllers", f"{single}:Logged", "--seeds", "1",
             "--engine", "analytic", "--duration", "0.3"]
    assert main(board + ["--out", str(tmp_path / "board"), "--executor", "ray", "--address", local_ray,
                         "--jobs", "2"]) == 0  # the leaderboard, on the same executor
    assert main(board + ["--out", str(tmp_path / "local")]) == 0
    ray_run, local_run = (json.loads((tmp_path / d / "leaderboard.json").read_text())["runs"][0]
                          for d in ("board", "local"))
    assert ray_run["status"] == "completed" and ray_run["score"] == local_run["score"]
    assert ray_run["metrics"]["distance_m"] == local_run["metrics"]["distance_m"] > 0
    assert Path(ray_run["dir"], "metrics.json").exists()


@needs_ray
def test_sweep_command_on_ray(tmp_path, local_ray, capsys) -> None:
    from snake_mj.cli import main

    args = ["sweep", "gait", "--grid", "controller.omega_radps=1.5", "--engine", "analytic", "--duration", "0.1",
            "--executor", "ray"]
    out = ["--out", str(tmp_path / "s")]
    assert main(args + out + ["--workers", "1"]) == 0  # no address: a local Ray of its own, 1 CPU, shut down after
    assert "1 run now, 0 skipped" in capsys.readouterr().out and not ray.is_initialized()
    assert main(args + out + ["--address", local_ray]) == 0  # joins the running one: resumed
    assert "0 run now, 1 skipped" in capsys.readouterr().out
    assert main(args + ["--out", str(tmp_path / "t"), "--address", "127.0.0.1:1"]) == 2  # nothing listens there
    assert "--address 127.0.0.1:1: no Ray cluster" in capsys.readouterr().err
