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
