"""The compiled kernels' cache, from empty (numba's compile events; no timing assertions): after
``snake-mj compile``'s warm-up (:func:`snake_mj.parallel.precompile.warm`) a run in a fresh process
compiles nothing, and ``snake-mj bench`` never times a compile.

Both checks share one cache, emptied once per session and filled by the warm-up (the fixture): an
empty cache costs a compile of the planar kernels (about 25 s on 2 cores), which the two checks paid
each when each had its own."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest


@pytest.fixture(scope="module")
def warmed(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, str], list[dict]]:
    """(an environment whose numba cache was empty, the rows of the warm-up that filled it with
    ch2-baseline's kernels on both engines, in two processes)."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path_factory.mktemp("numba") / "cache")}
    code = ("import json; from snake_mj.parallel.precompile import warm; "
            "print(json.dumps(warm(['ch2-baseline'], ['analytic', 'mujoco'], workers=2)))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stderr
    return env, json.loads(r.stdout.strip().splitlines()[-1])


def test_a_run_after_warm_compiles_nothing(warmed) -> None:
    """Warm ch2-baseline on both engines into an empty cache (two processes), then run it in a
    fresh process: numba reports no compilation, so every kernel had the argument types of a real
    run. The plant's kernels and the controller's were compiled by different jobs, the loop's
    compiled blocks by a third after both."""
    env, rows = warmed
    assert [row["status"] for row in rows] == ["ok"] * 5
    by_part = {(row["engine"], row["part"]): set(row["compiled"]) for row in rows}
    # the blocks (snake_mj.blocks) after the rest, and only there
    assert "analytic_chain" in by_part["analytic", "block"] and "mujoco_chain" in by_part["mujoco", "block"]
    assert not {"analytic_chain", "mujoco_chain"} & (by_part["analytic", "loop"] | by_part["mujoco", "plant"])
    assert "c1_kernel" in by_part["analytic", "loop"] and "advance_checked" not in by_part["analytic", "loop"]
    assert "advance_checked" in by_part["analytic", "plant"] and "c1_kernel" not in by_part["analytic", "plant"]
    assert "chain_read_checked" in by_part["mujoco", "plant"]
    run_code = (
        "import json; from numba.core import event\n"
        "from snake_mj.api import simulate; from snake_mj.scenarios import load\n"
        "with event.install_recorder('numba:compile') as rec:\n"
        "    st = [simulate(load('ch2-baseline', ['duration_s=0.05']), e).status for e in ('analytic', 'mujoco')]\n"
        "print(json.dumps([st, sorted({ev.data['dispatcher'].py_func.__qualname__ for _, ev in rec.buffer})]))\n")
    r = subprocess.run([sys.executable, "-c", run_code], capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stderr
    status, compiled = json.loads(r.stdout.strip().splitlines()[-1])
    assert status == ["completed", "completed"] and compiled == []


def test_a_bench_case_compiles_only_in_its_warm_up(warmed) -> None:
    """A MuJoCo bench case in a fresh process on that cache: the planar plant's kernels come from
    the cache (the warm-up compiled them), the rest compiles in the case's warm-up, the floor recorder's
    (``record_step``, called by the bench alone) compiles in its rehearsal, the timed loops
    compile nothing; the same case again compiles nothing at all."""
    env, _ = warmed
    code = ("import json; from snake_mj.experiments.bench import Case, run_case\n"
            "r = run_case(Case('t-mujoco', 'gait', 'mujoco', 10, 0.1))\n"
            "print(json.dumps({k: r.get(k) for k in ('status', 'error', 'compile_s', 'compiled_kernels', "
            "'rehearsal_compiled', 'compiled_while_timed', 'ratio_to_floor')}))\n")
    rows = []
    for _ in range(2):
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
        assert r.returncode == 0, r.stderr
        rows.append(json.loads(r.stdout.strip().splitlines()[-1]))
    first, again = rows
    assert first["status"] == "completed", first["error"]
    # the planar MuJoCo plant's read from the warm-up's cache; what gait needs of its own (its argument
    # types of step_totals, weighted_bound) compiles in the case's warm-up, never while timed
    assert "chain_read_checked" not in first["compiled_kernels"] and first["compile_s"] >= 0
    assert "record_step" in first["rehearsal_compiled"]  # the bench's own kernel: the rehearsal's
    assert first["compiled_while_timed"] == [] and first["ratio_to_floor"] > 0
    assert again["status"] == "completed" and again["compiled_while_timed"] == []
    assert again["compiled_kernels"] == [] and again["rehearsal_compiled"] == []


_DEP_RUN = """
import json, sys
from pathlib import Path
import snake_mj._numba_cache as nc
nc.ROOT, nc.PACKAGES = Path(sys.argv[1]), ("depcheck",)  # the locators' reach: this test's package
sys.path.insert(0, sys.argv[1])
from numba.core import event
with event.install_recorder("numba:compile") as rec:
    from depcheck.caller import scaled
    value = scaled(1.0)
print(json.dumps([value, len(rec.buffer) // 2]))
"""


def test_an_edit_to_an_imported_module_compiles_its_callers_again(tmp_path) -> None:
    """numba keys a cached kernel on its own file ("cache invalidation fails to recognize changes
    in symbols defined in a different file", numba's notes on caching): a kernel calling another
    module's kernel kept that module's old code. snake_mj's locators (snake_mj._numba_cache) stamp
    a kernel with every package module it imports: after the callee's module changes, its caller
    compiles again and gives the new value; unchanged, both load from the cache. The control run,
    with numba's own locator, gives the old value from its cache."""
    pkg = tmp_path / "depcheck"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    callee = pkg / "callee.py"
    callee.write_text("import numba\nSCALE = 2.0\n\n\n@numba.njit(cache=True)\ndef scale(x):\n    return SCALE * x\n")
    (pkg / "caller.py").write_text("import numba\nfrom depcheck.callee import scale\n\n\n@numba.njit(cache=True)\n"
                                   "def scaled(x):\n    return scale(x)\n")

    def run(cache: str, locators: str | None = None) -> list:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / cache)}
        env.pop("NUMBA_CACHE_LOCATOR_CLASSES", None)
        if locators:
            env["NUMBA_CACHE_LOCATOR_CLASSES"] = locators
        r = subprocess.run([sys.executable, "-c", _DEP_RUN, str(tmp_path)], capture_output=True, text=True, env=env,
                           timeout=300)
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout.strip().splitlines()[-1])

    first, again = run("ours"), run("ours")
    control = run("numba's", "UserProvidedCacheLocator")
    assert first[0] == 2.0 and first[1] == 2 and again == [2.0, 0]
    callee.write_text(callee.read_text().replace("SCALE = 2.0", "SCALE = 3.0"))
    assert run("ours") == [3.0, 2]
    assert run("numba's", "UserProvidedCacheLocator")[0] == 2.0 and control[0] == 2.0


def test_the_locators_follow_a_kernels_imports_and_importing_snake_mj_leaves_numba_unloaded() -> None:
    from snake_mj import _numba_cache as nc

    deps = {p.relative_to(nc.ROOT).as_posix() for p in nc.dependencies(nc.ROOT / "snake_mj/blocks/_laws.py")}
    assert {"controllers/_tdc_kernel.py", "controllers/_linalg.py", "snake_mj/analytic/_layout.py",
            "snake_mj/blocks/_laws.py"} <= deps and "snake_mj/runner.py" not in deps
    r = subprocess.run([sys.executable, "-c", "import sys, snake_mj; print('numba' in sys.modules)"],
                       capture_output=True, text=True, timeout=60)
    assert r.stdout.split() == ["False"], r.stderr
