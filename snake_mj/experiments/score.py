"""The benchmark's score: the one definition of a run's success flag and its score in [0, 1].

A run **succeeds** when it completed (not diverged, not failed), is not stalled (``distance_m`` ≥
the task's ``min_distance_m``, scaled to the run's duration: see below), holds the heading after
settling (``rms_head_angle_error_rad`` ≤ ``max_rms_head_angle_error_rad``) and, for a channel task
with ``inside_channel``, kept every link between the walls (``all_links_inside``). Its **score**
is 0 when it does not succeed, else::

    score = 0.4 exp(−RMS θ̃_n / head_scale) + 0.4 max(0, 1 − |mean v_t − v_ref| / v_ref)
            + 0.2 exp(−mean ‖τ‖ / torque_scale)

(tracking, progress, effort; over the settling window; scales per task, in the task file).
Per controller and task the board reports the mean score over seeds with its 95 % confidence
interval (Student t, ``None`` for one seed), the success rate and the controller's own compute time
per control step.

**A run of any duration is judged on the footing of the released rule.** A task file states its
rule for runs of :data:`REFERENCE_DURATION_S` = 60 s: the board runs every task at its
``--duration`` (default 60 s), never at the base scenario's own ``duration_s`` (300 s), and every
released board (``BOARD_VERSION`` 1, the README's) was computed at 60 s. The distance rule is a
mean speed of progress: a run of D seconds must travel ``min_distance_m · D / 60 s`` (0.1 m in
60 s, 0.0167 m in the quick board's 10 s, 0.5 m in 300 s); at 60 s it is the released
threshold itself, so the released verdicts are unchanged. The heading rule and the three score
terms are RMS and mean values over the settling window, which need no scaling; the window is
the run's own (:func:`snake_mj.outputs.metrics.settling_window`, the one definition, also behind
``metrics.json``): t ≥ ``t_settle_s`` (20 s) when the run is at least twice that long, else its
second half (t ≥ 5 s in 10 s). Settling is a time of the closed loop, which does not shrink with the
run: scaling it (t ≥ 3.3 s in 10 s) would judge more of a short run's transient as steady state,
and the second half is the latest window that keeps half the run's samples. The board records
each run's rule as applied (:func:`rule_at`, with ``settle_from_s``) in ``leaderboard.json``.
"""

from __future__ import annotations

import math
from typing import Any

WEIGHTS = {"tracking": 0.4, "progress": 0.4, "effort": 0.2}

REFERENCE_DURATION_S = 60.0
"""The run duration at which a released task's ``[success]`` rule is stated (see the module docstring)."""


def rule_at(rule: dict[str, Any], duration_s: float,
            reference_duration_s: float = REFERENCE_DURATION_S) -> dict[str, Any]:
    """A task's ``[success]`` rule as it applies to a run of ``duration_s``: ``min_distance_m``
    scaled by duration_s / reference_duration_s (the same mean speed of progress; the released
    value itself at the reference duration), the other keys as released, plus
    ``released_min_distance_m``, ``duration_s`` and ``reference_duration_s``.

    Raises:
        ValueError: a duration that is not a positive finite number of seconds.
    """
    for name, v in (("duration_s", duration_s), ("reference_duration_s", reference_duration_s)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r}: must be a positive finite number of seconds")
    scaled = rule["min_distance_m"] if duration_s == reference_duration_s else \
        rule["min_distance_m"] * (duration_s / reference_duration_s)
    return {**rule, "min_distance_m": scaled, "released_min_distance_m": rule["min_distance_m"],
            "duration_s": float(duration_s), "reference_duration_s": float(reference_duration_s)}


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
    d, h = m.get("distance_m"), m.get("rms_head_angle_error_rad")
    if d is None:
        return False, "stalled"
    if d < rule["min_distance_m"]:
        scaled = "reference_duration_s" in rule and rule["duration_s"] != rule["reference_duration_s"]
        per = f" ({rule['released_min_distance_m']:g} m per {rule['reference_duration_s']:g} s)" if scaled else ""
        return False, f"stalled: distance {d:.3g} m < {rule['min_distance_m']:.3g} m{per}"
    if h is None or h > rule["max_rms_head_angle_error_rad"]:
        return False, (f"heading not held: RMS θ̃_n {h:.3g} rad > {rule['max_rms_head_angle_error_rad']} rad"
                       if h is not None else "heading error undefined")
    if rule.get("inside_channel") and m.get("all_links_inside") is not True:
        return False, "a link left the channel"
    return True, ""


def score(
    m: dict[str, Any], rule: dict[str, Any], scales: dict[str, float], v_ref: float
) -> tuple[float, dict[str, float]]:
    """(score, its three terms) of one run; 0 when it does not succeed."""
    ok, _ = success(m, rule)
    if not ok:
        return 0.0, {}
    return combine(m["rms_head_angle_error_rad"], (m.get("mean_vt_mps") or 0.0) - v_ref, v_ref,
                   m.get("mean_torque_norm_nm") or 0.0, scales)


def combine(head_err: float, vt_err: float, v_ref: float, torque: float,
            scales: dict[str, float]) -> tuple[float, dict[str, float]]:
    """The weighted sum of the three terms and the terms: tracking exp(−|head_err|/head_scale),
    progress max(0, 1 − |vt_err|/v_ref), effort exp(−torque/torque_scale). A run's score uses its
    RMS heading error, mean speed error and mean torque norm; the environment's per-step reward
    (:mod:`snake_mj.envs`) the instantaneous ones."""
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


__all__ = ["GAIT_FORMED_RAD", "REFERENCE_DURATION_S", "STALL_PROGRESS_M", "WEIGHTS", "combine", "mean_ci95", "rule_at",
           "score", "stalled", "success"]
