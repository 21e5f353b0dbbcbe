"""The version-2 score (snake_mj/experiments/score.py): progress along θ_ref that counts, the heading
as a discount, effort at the task's stated price; the trade it states, term by term."""

from __future__ import annotations

import math

import pytest

from snake_mj.errors import ScenarioError
from snake_mj.experiments import tasks
from snake_mj.experiments.score import GAIT_FORMED_RAD, progress_score, score, step_reward, success

RULE = {"min_progress_m": 0.1, "max_rms_head_angle_error_rad": 0.1}
SCALES = {"version": 2, "head_scale_rad": 0.01, "torque_price_per_nm": 0.01}
V_REF = 0.05
MOVING = {"status": "completed", "progress_m": 1.0, "progress_speed_mps": 0.025, "distance_m": 1.0,
          "rms_head_angle_error_rad": 0.005, "mean_torque_norm_nm": 2.0, "min_vhc_norm_rad": 0.01}


def test_terms_at_their_anchors() -> None:
    """P = 1 at v_ref, ½ at half or 1.5 v_ref, 0 at rest and at 2 v_ref; H = e^(−RMS/scale);
    the cost c·τ subtracted."""
    assert progress_score(V_REF, V_REF, 0.0, 0.0, SCALES) == (1.0, {"progress": 1.0, "heading": 1.0, "effort": 0.0})
    for s, p in ((0.5, 0.5), (1.5, 0.5), (0.0, 0.0), (2.0, 0.0), (3.0, 0.0), (-0.5, 0.0)):
        assert progress_score(s * V_REF, V_REF, 0.0, 0.0, SCALES)[1]["progress"] == pytest.approx(p)
    total, t = progress_score(0.025, V_REF, 0.01, 3.0, SCALES)
    assert t["heading"] == pytest.approx(math.exp(-1.0)) and t["effort"] == pytest.approx(0.03)
    assert total == pytest.approx(0.5 * math.exp(-1.0) - 0.03)
    assert progress_score(0.001, V_REF, 0.0, 50.0, SCALES)[0] == 0.0  # clipped at 0, never negative


def test_a_snake_that_does_not_move_scores_zero_and_cannot_outrank_one_that_does() -> None:
    """Standing still: P = 0 whatever the heading and the (zero) torque, so its score is 0; a run
    that makes any settled progress with a held heading and modest torque scores above it."""
    still = {**MOVING, "progress_m": 0.0, "progress_speed_mps": 0.0, "rms_head_angle_error_rad": 0.0,
             "mean_torque_norm_nm": 0.0}
    assert score(still, RULE, SCALES, V_REF)[0] == 0.0
    assert success(still, RULE)[1].startswith("stalled: progress 0 m < 0.1 m")
    # even past the gate (a rule that asks no progress), P = 0 keeps it at 0
    assert score(still, {**RULE, "min_progress_m": 0.0}, SCALES, V_REF)[0] == 0.0
    assert score(MOVING, RULE, SCALES, V_REF)[0] > 0.0


def test_the_gate_reads_progress_along_the_reference_not_displacement() -> None:
    """A run displaced 1 m sideways (distance 1 m, progress 0.05 m) fails; one whose gait never
    formed fails however far it went; a link outside the channel fails in the channel."""
    sideways = {**MOVING, "progress_m": 0.05, "distance_m": 1.0}
    ok, why = success(sideways, RULE)
    assert not ok and "progress 0.05 m < 0.1 m" in why
    ok, why = success({**MOVING, "min_vhc_norm_rad": GAIT_FORMED_RAD}, RULE)
    assert not ok and why.startswith("gait never formed")
    assert success({**MOVING, "min_vhc_norm_rad": None}, RULE) == (True, "")  # a law without a gait
    ok, why = success({**MOVING, "all_links_inside": False}, {**RULE, "inside_channel": True})
    assert not ok and "channel" in why


def test_effort_outranks_speed_only_at_the_stated_price() -> None:
    """A law Δs·v_ref slower ranks above a faster one exactly when it saves more than Δs·H/c N m
    (H = 1 here: Δs = 0.1 at c = 0.01 per N m is 10 N m): just above that saving it leads, just
    below it trails."""
    c = SCALES["torque_price_per_nm"]
    fast = {**MOVING, "progress_speed_mps": 0.030, "rms_head_angle_error_rad": 0.0, "mean_torque_norm_nm": 12.0}
    ds = 0.1
    break_even = ds * 1.0 / c
    assert break_even == pytest.approx(10.0)
    for saving, slow_leads in ((break_even + 0.1, True), (break_even - 0.1, False)):
        slow = {**fast, "progress_speed_mps": 0.030 - ds * V_REF, "mean_torque_norm_nm": 12.0 - saving}
        a, b = score(slow, RULE, SCALES, V_REF)[0], score(fast, RULE, SCALES, V_REF)[0]
        assert (a > b) is slow_leads, (saving, a, b)


def test_step_reward_is_the_score_on_the_step() -> None:
    """The environments' per-step reward is the same formula on the step's progress speed, heading
    error and torque (version 2), and a version-1 task keeps its weighted form."""
    r, t = step_reward(SCALES, V_REF, 0.005, 0.025, 2.0)
    assert (r, t) == progress_score(0.025, V_REF, 0.005, 2.0, SCALES)
    assert step_reward(SCALES, V_REF, 0.0, 0.0, 0.0)[0] == 0.0  # standing still earns nothing
    v1 = {"head_scale_rad": 0.05, "torque_scale_nm": 1.0}
    assert step_reward(v1, V_REF, 0.0, 0.0, 0.0)[0] == pytest.approx(0.6)  # what version 1 paid for standing


def test_the_new_task_versions_and_their_retired_predecessors() -> None:
    """planar-track-v2, planar-uncertain-v2 and channel-v3 run the same runs as the tasks they
    supersede (same base and overrides), with score version 2; the predecessors are retired with
    the reason, still loadable, off the default board."""
    for new, old in (("planar-track-v2", "planar-track-v1"), ("planar-uncertain-v2", "planar-uncertain-v1"),
                     ("channel-v3", "channel-v2")):
        n, o = tasks.load_task(new), tasks.load_task(old)
        assert (n.base, n.overrides, n.robot_kind) == (o.base, o.overrides, o.robot_kind)
        assert n.scales["version"] == 2 and "min_progress_m" in n.success
        assert old in tasks.RETIRED and new in tasks.task_names() and old not in tasks.task_names()
        assert "issue 33" in tasks.RETIRED[old][0]


def test_a_task_file_with_a_missing_or_bad_number_names_the_key(tmp_path, monkeypatch) -> None:
    text = (tasks.tasks_dir() / "planar-track-v2.toml").read_text()
    monkeypatch.setattr(tasks, "tasks_dir", lambda: tmp_path)
    (tmp_path / "planar-track-v2.toml").write_text(text.replace("torque_price_per_nm", "torque_prize"))
    with pytest.raises(ScenarioError, match="score.torque_prize"):
        tasks.load_task("planar-track-v2")
    (tmp_path / "planar-track-v2.toml").write_text(
        "\n".join(ln for ln in text.splitlines() if not ln.startswith("torque_price_per_nm")))
    with pytest.raises(ScenarioError, match="score.torque_price_per_nm.*missing"):
        tasks.load_task("planar-track-v2")
    bad = "\n".join("head_scale_rad = -1.0" if ln.startswith("head_scale_rad") else ln for ln in text.splitlines())
    (tmp_path / "planar-track-v2.toml").write_text(bad)
    with pytest.raises(ScenarioError, match="score.head_scale_rad.*-1.0"):
        tasks.load_task("planar-track-v2")
    (tmp_path / "planar-track-v2.toml").write_text(text.replace("version = 2", "version = 7"))
    with pytest.raises(ScenarioError, match="score.version"):
        tasks.load_task("planar-track-v2")
