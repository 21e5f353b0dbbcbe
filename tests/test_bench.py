"""``snake-mj bench`` never times a compile: with an empty numba cache a case compiles its kernels
in the warm-up (``compile_s``, ``compiled_kernels``) and none inside a timed loop. No timing
assertions (rates are machine dependent)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest


def test_a_case_with_an_empty_cache_compiles_only_in_its_warm_up(tmp_path) -> None:
    """A MuJoCo case in a fresh process with an empty cache: the warm-up compiles the plant's and
    the loop's kernels (precompile's jobs) and the floor recorder's (``record_step``, called by the
    bench alone: its rehearsal), the timed loops nothing; the same case again, from the filled
    cache, compiles nothing at all."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    code = ("import json; from snake_mj.experiments.bench import Case, run_case\n"
            "r = run_case(Case('t-mujoco', 'gait', 'mujoco', 10, 0.1))\n"
            "print(json.dumps({k: r.get(k) for k in ('status', 'error', 'compile_s', 'compiled_kernels', "
            "'rehearsal_compiled', 'compiled_while_timed', 'ratio_to_floor')}))\n")
    rows = []
    for _ in range(2):
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
        assert r.returncode == 0, r.stderr
        rows.append(json.loads(r.stdout.strip().splitlines()[-1]))
    cold, cached = rows
    assert cold["status"] == "completed", cold["error"]
    assert {"chain_read_checked", "step_totals"} <= set(cold["compiled_kernels"])  # precompile's jobs
    assert "record_step" in cold["rehearsal_compiled"]  # the bench's own kernel: the rehearsal's
    assert cold["compiled_while_timed"] == [] and cold["compile_s"] > 0 and cold["ratio_to_floor"] > 0
    assert cached["status"] == "completed" and cached["compiled_while_timed"] == []
    assert cached["compiled_kernels"] == [] and cached["rehearsal_compiled"] == []


def test_a_bad_case_fails_in_its_warm_up_with_the_key() -> None:
    from snake_mj.experiments.bench import Case, run_case

    bad = run_case(Case("t-bad", "gait", "analytic", 10, 0.1, ("robot.n=1",)))
    assert bad["status"] == "failed" and "robot.n" in bad["error"] and "warm-up" in bad["error"]


def test_a_case_keeps_its_fastest_repeat_of_the_loop_and_of_the_floor() -> None:
    """The timings of a case are the fastest of its repeats (the same deterministic run each time),
    each repeat recorded; the ratio to the floor is of the two minima."""
    from snake_mj.experiments.bench import Case, run_case

    row = run_case(Case("t-rep", "gait", "mujoco", 5, 0.05, repeats=2))
    assert row["status"] == "completed" and row["repeats"] == 2
    assert len(row["per_step_us_all"]) == 2 and row["per_step_us"] == min(row["per_step_us_all"])
    assert len(row["floor_per_step_us_all"]) == 2 and row["floor_per_step_us"] == min(row["floor_per_step_us_all"])
    assert row["ratio_to_floor"] == pytest.approx(row["per_step_us"] / row["floor_per_step_us"], rel=1e-12)


def test_repeats_per_case_set() -> None:
    from snake_mj.experiments.bench import REPEATS, _cases

    full = _cases(False, True)
    assert {c.repeats for c in full if c.group != "memory"} == {REPEATS} and REPEATS >= 3
    assert {c.repeats for c in full if c.group == "memory"} == {1}  # minutes-long: peak memory, once
    assert {c.repeats for c in _cases(True, False)} == {1}
    assert {c.repeats for c in _cases(False, False, repeats=2)} == {2}


def test_repeats_below_one_is_an_error_naming_it(capsys) -> None:
    from snake_mj.cli import main

    assert main(["bench", "--repeats", "0", "--out", "unused"]) == 2
    assert "repeats = 0: must be >= 1" in capsys.readouterr().err
