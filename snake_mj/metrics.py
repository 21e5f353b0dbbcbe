"""Run metrics (spec 40, "Metrics every run reports").

Settling window: t ≥ ``t_settle_s`` (the ``_all`` variants use the whole run); a run shorter than
``t_settle_s`` uses its second half. Units are in the key names. Health keys for engines without
a floor contact to measure: the analytic planar model carries exactly m g per link (ratio 1, no
contact loss); the channel has no floor contact at all (ratios 0).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

import snake_mj
from snake_mj.runner import RunResult

CONTROLLER_GAINS = ("eta", "eta_h", "eta_sigma", "eta0")


def _rms(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x**2))) if x.size else 0.0


def _mean(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.mean(x)) if x.size else 0.0


def _maxabs(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.max(np.abs(x))) if x.size else 0.0


def compute(res: RunResult) -> dict[str, Any]:
    """All metrics of a run as a JSON-ready dict of finite numbers and strings."""
    sc, ts, tot = res.scenario, res.timeseries, res.totals
    t = ts["t"]
    t_settle = sc["t_settle_s"]
    win = t >= t_settle if t[-1] > t_settle else t >= t[-1] / 2
    p = ts["p"]
    tau = ts.get("tau", np.zeros((len(t), tot["n"] - 1)))
    tau_norm = np.linalg.norm(np.nan_to_num(tau), axis=1)
    valid_tau = np.all(np.isfinite(tau), axis=1)
    h = ts.get("h")
    h_norm = np.linalg.norm(h, axis=1) if h is not None and h.ndim == 2 else np.full(len(t), np.nan)
    lam_dot = ts.get("lam_dot", np.full(len(t), np.nan))
    steps = max(res.steps, 1)
    m: dict[str, Any] = {
        "scenario": sc.name,
        "engine": res.engine,
        "controller": sc.controller_kind,
        "status": res.status,
        "reason": res.reason,
        "duration_s": float(t[-1]),
        "control_dt_s": sc["control_dt_s"],
        "physics_dt_s": res.physics_dt_s,
        "seed": sc["seed"],
        "offset": sc["robot"]["offset"],
        "kappa": sc["friction"]["kappa"],
        "version": snake_mj.__version__,
        "final_cm": [float(p[-1, 0]), float(p[-1, 1])],
        "distance_m": float(np.linalg.norm(p[-1] - p[0])),
        "path_length_m": float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))),
        "mean_vt_mps": _mean(ts["vt"][win]),
        "rms_head_angle_error_rad": _rms(ts["head_angle_error"][win]),
        "max_abs_head_angle_error_rad": _maxabs(ts["head_angle_error"][win]),
        "rms_head_angle_error_rad_all": _rms(ts["head_angle_error"]),
        "max_abs_head_angle_error_rad_all": _maxabs(ts["head_angle_error"]),
        "rms_vt_error_mps": _rms(ts["vt_error"][win]),
        "mean_vt_error_mps": _mean(ts["vt_error"][win]),
        "rms_vt_error_mps_all": _rms(ts["vt_error"]),
        "mean_vt_error_mps_all": _mean(ts["vt_error"]),
        "rms_vhc_norm_rad": _rms(h_norm[win]),
        "rms_vhc_norm_rad_all": _rms(h_norm),
        "final_vhc_norm_rad": float(h_norm[np.isfinite(h_norm)][-1]) if np.isfinite(h_norm).any() else 0.0,
        "mean_torque_norm_nm": _mean(tau_norm[win & valid_tau]),
        "mean_torque_norm_nm_all": _mean(tau_norm[valid_tau]),
        "max_torque_norm_nm": float(tot["max_tau_norm"]),
        "torque_saturation_fraction": tot["sat_steps"] / steps,
        "torque_saturation_fraction_joints": tot["sat_joint_samples"] / (steps * (tot["n"] - 1)),
        "mechanical_energy_j": float(tot["energy"]),
        "max_gait_frequency_radps": _maxabs(lam_dot),
        "mean_gait_frequency_radps": _mean(lam_dot[win]),
        "wall_time_s": res.wall_time_s,
        "real_time_factor": float(t[-1]) / res.wall_time_s if res.wall_time_s > 0 else 0.0,
        "control_steps": res.steps,
        "mujoco_warnings": int(tot["warnings"]),
        "nan_detected": bool(res.status == "diverged" and "NaN" in res.reason),
    }
    if sc.robot_kind == "channel":
        ratio_min = ratio_max = 0.0
        loss = 0.0
    elif math.isinf(tot["ratio_min"]):  # analytic: exactly m g per link
        ratio_min = ratio_max = 1.0
        loss = 0.0
    else:
        ratio_min, ratio_max = tot["ratio_min"], tot["ratio_max"]
        loss = tot["contact_loss_steps"] / steps
    m.update(min_total_normal_force_ratio=float(ratio_min), max_total_normal_force_ratio=float(ratio_max),
             contact_loss_fraction=float(loss),
             max_link_lift_m=float(tot["max_lift"]) if math.isfinite(tot["max_lift"]) else 0.0)
    if "psi3" in ts:
        m["min_abs_psi3"] = float(np.nanmin(np.abs(ts["psi3"])))
    for g in CONTROLLER_GAINS:
        if g in ts:
            m[f"final_{g}"] = float(ts[g][np.isfinite(ts[g])][-1])
            m[f"max_{g}"] = float(np.nanmax(ts[g]))
    for k, v in m.items():  # never write NaN/Inf into metrics.json
        if isinstance(v, float) and not math.isfinite(v):
            m[k] = 0.0
    return m


MAIN_KEYS = ("distance_m", "final_cm", "mean_vt_mps", "rms_head_angle_error_rad", "mean_vt_error_mps",
             "rms_vhc_norm_rad", "mean_torque_norm_nm", "torque_saturation_fraction",
             "mean_gait_frequency_radps", "real_time_factor")
"""Metrics printed at the end of ``snake-mj run`` and tabled by ``compare``."""
