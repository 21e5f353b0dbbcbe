"""The benchmark's score: the one definition of a run's success flag and its score in [0, 1].

A run **succeeds** when it completed (not diverged, not failed), is not stalled (``distance_m`` ≥
the task's ``min_distance_m``), holds the heading after settling (``rms_head_angle_error_rad`` ≤
``max_rms_head_angle_error_rad``) and, for a channel task with ``inside_channel``, kept every link
between the walls (``all_links_inside``). Its **score** is 0 when it does not succeed, else::

    score = 0.4 exp(−RMS θ̃_n / head_scale) + 0.4 max(0, 1 − |mean v_t − v_ref| / v_ref)
            + 0.2 exp(−mean ‖τ‖ / torque_scale)

(tracking, progress, effort; the settling window t ≥ 20 s; scales per task, in the task file).
Per controller and task the board reports the mean score over seeds with its 95 % confidence
interval (Student t, ``None`` for one seed), the success rate and the controller's own compute time
per control step.
"""

from __future__ import annotations

import math
from typing import Any

WEIGHTS = {"tracking": 0.4, "progress": 0.4, "effort": 0.2}


def success(m: dict[str, Any], rule: dict[str, Any]) -> tuple[bool, str]:
    """(success, why not) of one run's metrics under a task's ``[success]`` rule."""
    if m.get("status") != "completed":
        return False, f"run {m.get('status')}: {(m.get('reason') or '').split(':')[0]}".strip()
    d, h = m.get("distance_m"), m.get("rms_head_angle_error_rad")
    if d is None or d < rule["min_distance_m"]:
        return False, f"stalled: distance {d:.3g} m < {rule['min_distance_m']} m" if d is not None else "stalled"
    if h is None or h > rule["max_rms_head_angle_error_rad"]:
        return False, (f"heading not held: RMS θ̃_n {h:.3g} rad > {rule['max_rms_head_angle_error_rad']} rad"
                       if h is not None else "heading error undefined")
    if rule.get("inside_channel") and m.get("all_links_inside") is not True:
        return False, "a link left the channel"
    return True, ""


def score(m: dict[str, Any], rule: dict[str, Any], scales: dict[str, float], v_ref: float) -> tuple[float, dict[str, float]]:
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


__all__ = ["WEIGHTS", "combine", "mean_ci95", "score", "success"]
