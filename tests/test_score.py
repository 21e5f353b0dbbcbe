"""The success rule at a run's duration (snake_mj.experiments.score.rule_at): the released verdicts at the
reference duration (60 s), the distance rule as a mean speed at any other, and the settling window
a short run is judged over."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from snake_mj.errors import ScenarioError
from snake_mj.experiments import leaderboard, tasks
from snake_mj.experiments.score import REFERENCE_DURATION_S, rule_at, success
from snake_mj.outputs.metrics import settling_window

RULE = {"min_distance_m": 0.1, "max_rms_head_angle_error_rad": 0.1}


def _run(distance: float, head: float, inside: bool | None = True) -> dict:
    return {"status": "completed", "distance_m": distance, "progress_m": distance, "rms_head_angle_error_rad": head,
            "all_links_inside": inside}


def test_every_released_task_gives_its_released_verdicts_at_the_reference_duration() -> None:
    """At 60 s the applied rule is the released one, bit for bit, and every verdict (and reason)
    over a grid of runs on both sides of each threshold is the released rule's."""
    assert REFERENCE_DURATION_S == 60.0
    for name in tasks.task_names():
        released = tasks.load_task(name).success
        at = rule_at(released, 60.0)
        key = "min_progress_m" if "min_progress_m" in released else "min_distance_m"
        assert {k: at[k] for k in released} == released and at[key] == released[key]
        d0, h0 = released[key], released["max_rms_head_angle_error_rad"]
        for d, h, inside in itertools.product((0.0, d0 * 0.999, d0, d0 * 1.001, 3.0), (0.0, h0, h0 * 1.001),
                                              (True, False, None)):
            assert success(_run(d, h, inside), at) == success(_run(d, h, inside), released), (name, d, h, inside)


def test_a_shortened_run_needs_the_same_mean_speed_of_progress() -> None:
    at10 = rule_at(RULE, 10.0)
    assert at10["min_distance_m"] == pytest.approx(0.1 / 6) and at10["released_min_distance_m"] == 0.1
    assert at10["duration_s"] == 10.0 and at10["reference_duration_s"] == 60.0
    assert at10["max_rms_head_angle_error_rad"] == 0.1  # an RMS over the window: not scaled
    # C1's normal progress on the analytic engine (0.078 m in 10 s) is no stall in a 10 s run
    assert success(_run(0.078, 0.02), at10) == (True, "")
    assert not success(_run(0.078, 0.02), RULE)[0]  # what the unscaled rule said
    ok, why = success(_run(0.01, 0.02), at10)
    assert not ok and why == "stalled: distance 0.01 m < 0.0167 m (0.1 m per 60 s)"
    # longer runs: proportionally more (0.5 m in 300 s); a different reference duration scales alike
    assert rule_at(RULE, 300.0)["min_distance_m"] == pytest.approx(0.5)
    assert rule_at(RULE, 5.0, reference_duration_s=10.0)["min_distance_m"] == pytest.approx(0.05)
    assert rule_at(RULE, 1e-3)["min_distance_m"] == pytest.approx(0.1 * 1e-3 / 60)
    assert RULE == {"min_distance_m": 0.1, "max_rms_head_angle_error_rad": 0.1}  # not modified in place


@pytest.mark.parametrize("bad", [0.0, -10.0, math.nan, math.inf, True, "60"])
def test_a_duration_that_is_no_positive_number_is_refused(bad) -> None:
    with pytest.raises(ValueError, match="duration_s"):
        rule_at(RULE, bad)
    with pytest.raises(ValueError, match="reference_duration_s"):
        rule_at(RULE, 10.0, reference_duration_s=bad)


def test_the_settling_window_of_a_full_and_a_short_run() -> None:
    """The heading rule's window: t ≥ 20 s in the reference 60 s and in 300 s, the second half of a
    run shorter than twice t_settle (t ≥ 5 s in 10 s, t ≥ 10.5 s in 21 s: never its last second)."""
    for end, start in ((60.0, 20.0), (300.0, 20.0), (40.0, 20.0), (21.0, 10.5), (10.0, 5.0)):
        t = np.arange(0, end + 0.0005, 0.01)
        assert t[settling_window(t, 20.0)][0] == pytest.approx(start), end


def test_a_quick_board_records_its_rule_and_does_not_stall_c1(tmp_path) -> None:
    """One 10 s run of C1 on the analytic engine: judged by the rule at 10 s, which the board
    records per task and per run (with the settling window's start), and no longer stalled."""
    res = leaderboard.run(["planar-track-v2"], ["baseline"], 1, ("analytic",), 10.0, tmp_path / "b")
    task_rule = res["tasks"][0]["success_at_duration"]
    assert task_rule["min_progress_m"] == pytest.approx(0.1 / 6)
    assert res["tasks"][0]["success"] == {"min_progress_m": 0.1, "max_rms_head_angle_error_rad": 0.1}
    run = res["runs"][0]
    assert run["rule"]["settle_from_s"] == pytest.approx(5.0)
    assert run["rule"]["min_progress_m"] == task_rule["min_progress_m"]
    assert run["metrics"]["progress_m"] > task_rule["min_progress_m"] and "stalled" not in run["why"]
    assert run["success"] and run["score"] > 0
    page = (tmp_path / "b" / "leaderboard.md").read_text()
    assert "progress along θ_ref ≥ 0.0167 m in 10 s (0.1 m per 60 s)" in page
    with pytest.raises(ScenarioError, match="--duration"):
        leaderboard.run(["planar-track-v2"], ["baseline"], 1, ("analytic",), 0.0, tmp_path / "c")
