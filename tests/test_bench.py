"""``snake-mj bench`` never times a compile: with an empty numba cache a case compiles its kernels
in the warm-up (``compile_s``, ``compiled_kernels``) and none inside a timed loop. No timing
assertions (rates are machine dependent)."""

from __future__ import annotations

import pytest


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


def _timed_row(case) -> dict:
    """A stand-in for run_case in a spawned process: its pid and when it ran; "dies" exits hard."""
    import os
    import time

    if case.name == "dies":
        os._exit(3)
    t0 = time.time()
    time.sleep(2.0)
    return {"name": case.name, "pid": os.getpid(), "start": t0, "end": time.time()}


def test_the_memory_cases_run_two_at_a_time_longest_first_each_in_a_process_of_its_own() -> None:
    """The longest two start together, in two fresh processes, and the short one after one of them
    ends (in the cases' order it would have started first); a process that dies is its case's failed
    row and the others are kept; the rows keep the cases' order."""
    import os

    from snake_mj.experiments.bench import MEMORY_WORKERS, Case, _in_fresh_processes

    cases = [Case("short", "gait", "mujoco", duration_s=1.0), Case("long", "gait", "mujoco", duration_s=3000.0),
             Case("dies", "gait", "mujoco", duration_s=300.0), Case("longer", "gait", "analytic", duration_s=3000.5)]
    rows = _in_fresh_processes(_timed_row, cases, MEMORY_WORKERS)
    assert [r["name"] for r in rows] == ["short", "long", "dies", "longer"] and MEMORY_WORKERS == 2
    short, a, dead, b = rows
    assert dead["status"] == "failed" and "BrokenProcessPool" in dead["error"] and dead["engine"] == "mujoco"
    assert len({short["pid"], a["pid"], b["pid"], os.getpid()}) == 4
    assert a["start"] < b["end"] and b["start"] < a["end"]  # the two longest overlapped
    assert short["start"] >= min(a["end"], b["end"])  # and the shortest waited for one of them
    assert {r["concurrent_cases"] for r in rows} == {2}
