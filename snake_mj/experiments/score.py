"""The benchmark's score: the one definition of a run's success flag and its score, per version.

A task file's ``[score]`` table names its ``version`` (1 when it names none: the retired tasks).

**Version 2** (planar-track-v2, planar-uncertain-v2, channel-v3, released 2026-12-23). A run
**succeeds** when it completed, made its progress along the reference direction θ_ref
(``progress_m`` ≥ ``min_progress_m``, scaled to the run's duration as below), formed its gait (‖h‖
below :data:`GAIT_FORMED_RAD` at least once, where the controller has one), held the heading after
settling (``rms_head_angle_error_rad`` ≤ ``max_rms_head_angle_error_rad``) and, in the channel, kept
every link between the walls. Its **score** is 0 when it does not succeed, else::

    score = max(0, P · H − c · mean ‖τ‖)
    P = max(0, 1 − |s − 1|),   s = progress_speed / v_ref     (progress: the speed along θ_ref, settled)
    H = exp(−RMS θ̃_n / head_scale)                             (heading held)
    c = torque_price_per_nm                                     (the price of effort, score per N m)

over the settling window. P is the fraction of the reference's progress the run makes (1 at v_ref,
less for slower or faster), H discounts it by how well the heading is held, and effort costs a
stated price: a law that is Δs of v_ref slower ranks above a faster one only by saving more than
Δs · H / c newton metres of mean torque, the trade the task file states. A run that does not move
scores 0 and cannot outrank one that does.

**Version 1** (retired): success on ``distance_m`` ≥ ``min_distance_m`` and the heading; score
0.4 exp(−RMS θ̃_n / head_scale) + 0.4 max(0, 1 − |mean v_t − v_ref| / v_ref) + 0.2 exp(−mean ‖τ‖ /
torque_scale), which gave a snake that does not move 0.6 with its heading held and no torque, and
let effort rank a slower law above a faster one (the reasons it was retired).

**A run of any duration is judged on the footing of the released rule.** A task file states its
rule for runs of :data:`REFERENCE_DURATION_S` = 60 s; the progress (or distance) rule is a mean
speed: a run of D seconds must make ``min_progress_m · D / 60 s`` (:func:`rule_at`). The heading
rule and the score's terms are RMS and mean values over the settling window, which need no
scaling; the window is the run's own (:func:`snake_mj.outputs.metrics.settling_window`): t ≥
``t_settle_s`` (20 s) when the run is at least twice that long, else its second half. The board
records each run's rule as applied (with ``settle_from_s``) in ``leaderboard.json``.

The environments' per-step reward is the same formula on the step's state, without the run's clip
at 0 (:func:`step_reward`).
"""

from __future__ import annotations

import math
from typing import Any

WEIGHTS = {"tracking": 0.4, "progress": 0.4, "effort": 0.2}
"""Version 1's weights (retired tasks)."""

REFERENCE_DURATION_S = 60.0
"""The run duration at which a released task's ``[success]`` rule is stated (see the module docstring)."""


def _min_key(rule: dict[str, Any]) -> str:
    """The rule's progress threshold: ``min_progress_m`` (version 2) or ``min_distance_m`` (1)."""
    return "min_progress_m" if "min_progress_m" in rule else "min_distance_m"


def rule_at(rule: dict[str, Any], duration_s: float,
            reference_duration_s: float = REFERENCE_DURATION_S) -> dict[str, Any]:
    """A task's ``[success]`` rule as it applies to a run of ``duration_s``: its progress threshold
    (``min_progress_m``, or ``min_distance_m`` of a version-1 task) scaled by duration_s /
    reference_duration_s (the same mean speed; the released value itself at the reference
    duration), the other keys as released, plus ``released_<threshold>``, ``duration_s`` and
    ``reference_duration_s``.

    Raises:
        ValueError: a duration that is not a positive finite number of seconds.
    """
    for name, v in (("duration_s", duration_s), ("reference_duration_s", reference_duration_s)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r}: must be a positive finite number of seconds")
    key = _min_key(rule)
    scaled = rule[key] if duration_s == reference_duration_s else rule[key] * (duration_s / reference_duration_s)
    return {**rule, key: scaled, f"released_{key}": rule[key], "duration_s": float(duration_s),
            "reference_duration_s": float(reference_duration_s)}


STALL_PROGRESS_M = 0.1
"""A snake run is stalled when it makes less progress along its reference direction than this per
:data:`REFERENCE_DURATION_S` (the released tasks' ``min_distance_m``: 0.1 m in 60 s, 0.5 m in 300 s)."""
GAIT_FORMED_RAD = 0.25
"""A snake run formed its gait when ‖h‖ went below this at least once (a quarter of the 1.06 rad it
starts from on the straight posture; a formed gait tracks its VHCs within a few hundredths of a
radian, and the laws that stall on MuJoCo stay at about 1 rad or grow)."""


def stalled(m: dict[str, Any]) -> str:
    """Why a completed snake run does not count ("" when it does, or when the run has no progress to
    judge): ``stalled: …`` when it made less progress along θ_ref than :data:`STALL_PROGRESS_M` per
    60 s at its duration, ``gait never formed: …`` when ‖h‖ never went below :data:`GAIT_FORMED_RAD`
    (the body never took the gait's shape, however far it went). The board's words too: such a run
    decides no claim and scores nothing."""
    progress, duration = m.get("progress_m"), m.get("duration_s")
    if m.get("status") != "completed" or progress is None or not duration:
        return ""
    need = STALL_PROGRESS_M * duration / REFERENCE_DURATION_S
    if progress < need:
        return f"stalled: progress {progress:.3g} m < {need:.3g} m in {duration:g} s"
    h = m.get("min_vhc_norm_rad")
    if h is not None and h >= GAIT_FORMED_RAD:
        return f"gait never formed: ‖h‖ ≥ {h:.3g} rad throughout, never below {GAIT_FORMED_RAD:g} rad"
    return ""


def success(m: dict[str, Any], rule: dict[str, Any]) -> tuple[bool, str]:
    """(success, why not) of one run's metrics under a ``[success]`` rule (a released one as it
    applies to the run's duration: :func:`rule_at`)."""
    if m.get("status") != "completed":
        return False, f"run {m.get('status')}: {(m.get('reason') or '').split(':')[0]}".strip()
    key = _min_key(rule)
    metric = "progress_m" if key == "min_progress_m" else "distance_m"
    d, h = m.get(metric), m.get("rms_head_angle_error_rad")
    if d is None:
        return False, "stalled"
    if d < rule[key]:
        scaled = "reference_duration_s" in rule and rule["duration_s"] != rule["reference_duration_s"]
        per = f" ({rule[f'released_{key}']:g} m per {rule['reference_duration_s']:g} s)" if scaled else ""
        what = "progress" if metric == "progress_m" else "distance"
        return False, f"stalled: {what} {d:.3g} m < {rule[key]:.3g} m{per}"
    if key == "min_progress_m":
        g = m.get("min_vhc_norm_rad")
        if g is not None and g >= GAIT_FORMED_RAD:
            return False, f"gait never formed: ‖h‖ ≥ {g:.3g} rad throughout"
    if h is None or h > rule["max_rms_head_angle_error_rad"]:
        return False, (f"heading not held: RMS θ̃_n {h:.3g} rad > {rule['max_rms_head_angle_error_rad']} rad"
                       if h is not None else "heading error undefined")
    if rule.get("inside_channel") and m.get("all_links_inside") is not True:
        return False, "a link left the channel"
    return True, ""


def score(
    m: dict[str, Any], rule: dict[str, Any], scales: dict[str, float], v_ref: float
) -> tuple[float, dict[str, float]]:
    """(score, its terms) of one run under its task's ``[score]`` (by its ``version``); 0 and no
    terms when it does not succeed."""
    ok, _ = success(m, rule)
    if not ok:
        return 0.0, {}
    if scales.get("version", 1) == 2:
        return progress_score(m.get("progress_speed_mps") or 0.0, v_ref, m["rms_head_angle_error_rad"],
                              m.get("mean_torque_norm_nm") or 0.0, scales)
    return combine(m["rms_head_angle_error_rad"], (m.get("mean_vt_mps") or 0.0) - v_ref, v_ref,
                   m.get("mean_torque_norm_nm") or 0.0, scales)


def progress_score(speed: float, v_ref: float, head_err: float, torque: float,
                   scales: dict[str, float]) -> tuple[float, dict[str, float]]:
    """Version 2 (module docstring): max(0, P · H − c τ) and its terms ``progress`` (P), ``heading``
    (H) and ``effort`` (the cost c τ, subtracted), from the speed along θ_ref, v_ref, the heading
    error (RMS for a run, the instantaneous one for a step) and the torque norm (mean or current)."""
    terms = {"progress": max(0.0, 1.0 - abs(speed / v_ref - 1.0)),
             "heading": math.exp(-abs(head_err) / scales["head_scale_rad"]),
             "effort": scales["torque_price_per_nm"] * torque}
    return max(0.0, terms["progress"] * terms["heading"] - terms["effort"]), terms


def step_reward(scales: dict[str, float], v_ref: float, head_err: float, along_speed: float,
                torque: float) -> tuple[float, dict[str, float]]:
    """The environments' reward for one step: the score's formula on the step's state (the CM's
    velocity along θ_ref, the heading error, the torque norm) without the run's clip at 0, P · H
    − c ‖τ‖: a step whose effort costs more than its progress earns is negative (with the clip,
    an agent that starts by flailing saw 0 on every step and nothing to learn from: measured, a
    random policy's steps on planar-track-v2 cost 0.24 and earn about 0.01); a version-1 task's
    its own per-step form (:func:`combine`, with v_t)."""
    if scales.get("version", 1) == 2:
        _, terms = progress_score(along_speed, v_ref, head_err, torque, scales)
        return terms["progress"] * terms["heading"] - terms["effort"], terms
    return combine(head_err, along_speed - v_ref, v_ref, torque, scales)


def combine(head_err: float, vt_err: float, v_ref: float, torque: float,
            scales: dict[str, float]) -> tuple[float, dict[str, float]]:
    """Version 1 (retired): the weighted sum of the three terms and the terms: tracking
    exp(−|head_err|/head_scale), progress max(0, 1 − |vt_err|/v_ref), effort exp(−torque/torque_scale)."""
    terms = {"tracking": math.exp(-abs(head_err) / scales["head_scale_rad"]),
             "progress": max(0.0, 1.0 - abs(vt_err) / v_ref),
             "effort": math.exp(-torque / scales["torque_scale_nm"])}
    return sum(WEIGHTS[k] * v for k, v in terms.items()), terms


def mean_ci95(values: list[float]) -> tuple[float | None, float | None]:
    """Mean and the half-width of its 95 % confidence interval (Student t; None for < 2 values)."""
    if not values:
        return None, None
    n = len(values)
    mean = sum(values) / n
    if n < 2:
        return mean, None
    from scipy import stats

    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    return mean, float(stats.t.ppf(0.975, n - 1) * sd / math.sqrt(n))


__all__ = ["GAIT_FORMED_RAD", "REFERENCE_DURATION_S", "STALL_PROGRESS_M", "WEIGHTS", "combine", "mean_ci95",
           "progress_score", "rule_at", "score", "stalled", "step_reward", "success"]
