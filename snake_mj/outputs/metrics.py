"""Run metrics: the loop's own (status, torque, energy, health, timing), the task's (tracking,
distance; :meth:`snake_mj.task.Task.metrics`) and the declared signals' summaries.

Honest numbers: a value that is not finite, or does not apply (an empty settling window, a
signal the controller does not have, a health quantity the engine cannot measure), is ``None``
(``null`` in metrics.json), never 0. Settling window (:func:`settling_window`): t ≥
``t_settle_s``, or the second half of a run shorter than twice that; the ``_all`` variants use
the whole run, the ``_initial`` ones the part before the window. Units are in the key names.
Health: the analytic planar model carries exactly m g per link (ratio 1, no contact loss, no
lift), the channel has no floor contact (null). Health is sampled at the logging stride
(the contact-loss fraction is over those samples); MuJoCo warnings are all counted.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from snake_mj.outputs.provenance import METRICS_SCHEMA_VERSION, provenance
from snake_mj.runner import RunResult, controller_us_per_step
from snake_mj.series import row_norm, rows_finite

# one definition of the finite-sample statistics
from snake_mj.stats import finite_maxabs, finite_mean, finite_rms, growth_ratio


def _finite_or_none(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, list):
        return [_finite_or_none(x) for x in v]
    return v


def _equilibrium(lam_dot: float | None, gain: float | None) -> float | None:
    """ṽ_t = −λ̇/K: where the velocity loop λ̇ + K ṽ_t → 0 of the book's laws (C1 and C8's u_λ,
    eqs. 1.45 and 6.33; SMC to ARTDC's σ₂; C6, C7 and C9's F_{n+1}) puts the speed error at a moving
    equilibrium for the mean gait frequency λ̇ measured; None without a gait or a velocity loop."""
    return None if lam_dot is None or not gain else -lam_dot / gain


def settling_window(t: np.ndarray, t_settle: float) -> np.ndarray:
    """t ≥ min(t_settle, T/2) for a run of T s: t ≥ t_settle once the run is at least twice that
    long (60 s and 300 s runs: t ≥ 20 s), else its second half, so the window never shrinks below
    half the run (a 21 s run is judged on t ≥ 10.5 s, not on its last second)."""
    if t.size == 0:
        return np.zeros(0, bool)
    return t >= min(t_settle, t[-1] / 2)


def _health(res: RunResult) -> dict[str, Any]:
    tot = res.totals
    if not tot["ground_health"]:  # no floor under each link (the channel, the side examples)
        return dict(min_total_normal_force_ratio=None, max_total_normal_force_ratio=None, contact_loss_fraction=None,
                    max_link_lift_m=None)
    if math.isinf(tot["ratio_min"]):
        if res.engine == "analytic":  # exactly m g per link, by the model
            return dict(min_total_normal_force_ratio=1.0, max_total_normal_force_ratio=1.0, contact_loss_fraction=0.0,
                        max_link_lift_m=0.0)
        return dict(min_total_normal_force_ratio=None, max_total_normal_force_ratio=None, contact_loss_fraction=None,
                    max_link_lift_m=_finite_or_none(float(tot["max_lift"])))
    return dict(
        min_total_normal_force_ratio=float(tot["ratio_min"]),
        max_total_normal_force_ratio=float(tot["ratio_max"]),
        contact_loss_fraction=tot["contact_loss_samples"] / max(tot["contact_samples"], 1),
        max_link_lift_m=_finite_or_none(float(tot["max_lift"])),
    )


SUMMARY_KINDS = ("final", "max", "min", "min_abs", "rms", "first", "mean", "max_initial", "growth")
"""What a :class:`~snake_mj.protocol.Signal` may ask to be summarized by (:func:`signal_summaries`)."""


def signal_summaries(res: RunResult) -> dict[str, Any]:
    """Metrics of the declared signals that ask for them, in the signal's unit (a vector signal is
    summarized by its norm), over the finite samples of the whole run unless named otherwise:
    ``final_``, ``max_``, ``min_``, ``min_abs_``, ``rms_`` (with ``rms_<name>_settled`` over the
    settling window), ``first_`` (the first finite sample: an adaptive gain's initial value),
    ``mean_`` (with ``mean_<name>_settled``), ``max_<name>_initial`` (the part of the run before the
    settling window) and ``growth_`` (:func:`snake_mj.stats.growth_ratio`, dimensionless)."""
    out: dict[str, Any] = {}
    ts = res.timeseries
    t = ts.get("t", np.zeros(0))
    win = settling_window(t, res.config.t_settle_s)
    for name, s in res.signals.items():
        if not s.summary or name not in ts:
            continue
        raw = ts[name]
        if raw.ndim == 2:
            raw = row_norm(raw)  # by row blocks: a spilled series is a memory map, never copied whole
        y = raw[np.isfinite(raw)] if raw.ndim == 1 else raw
        timed = raw.ndim == 1 and raw.shape[0] == t.size  # windows need one sample per logged time
        for kind in s.summary:
            key = f"{kind}_{name}"
            if kind not in SUMMARY_KINDS:
                raise ValueError(f"signal {name!r}: unknown summary {kind!r} ({', '.join(SUMMARY_KINDS)})")
            if kind == "max_initial":
                out[f"max_{name}_initial"] = finite_maxabs(raw[~win]) if timed else None
            elif kind == "growth":
                out[key] = growth_ratio(t, raw) if timed else None
            elif y.size == 0 or y.ndim != 1:
                out[key] = None
                if kind in ("rms", "mean"):
                    out[f"{key}_settled"] = None
            elif kind == "final":
                out[key] = float(y[-1])
            elif kind == "first":
                out[key] = float(y[0])
            elif kind == "max":
                out[key] = float(np.max(y))
            elif kind == "min":
                out[key] = float(np.min(y))
            elif kind == "min_abs":
                out[key] = float(np.min(np.abs(y)))
            elif kind == "rms":
                out[key] = float(np.sqrt(np.mean(y * y)))
                out[f"{key}_settled"] = finite_rms(raw[win]) if timed else None
            else:  # mean
                out[key] = float(np.mean(y))
                out[f"{key}_settled"] = finite_mean(raw[win]) if timed else None
    return out


def compute(res: RunResult) -> dict[str, Any]:
    """All metrics of a run as a JSON-ready dict (numbers, strings, lists and null)."""
    ts, tot, info = res.timeseries, res.totals, res.info
    t = ts.get("t", np.zeros(0))
    n_in = int(tot["n_inputs"])
    win = settling_window(t, res.config.t_settle_s)
    tau = ts.get("tau", np.full((len(t), n_in), np.nan))
    valid_tau = rows_finite(tau)  # by row blocks: a spilled series is a memory map, never copied whole
    tau_norm = row_norm(tau, nan_to_zero=True)
    h = ts.get("h")
    h_norm = row_norm(h) if h is not None and h.ndim == 2 else np.full(len(t), np.nan)
    finite_h = h_norm[np.isfinite(h_norm)]
    lam_dot = ts.get("lam_dot", np.full(len(t), np.nan))
    steps = max(res.steps, 1)
    m: dict[str, Any] = {
        "metrics_schema": METRICS_SCHEMA_VERSION,
        "scenario": info.get("scenario"),
        "engine": res.engine,
        "controller": info.get("controller"),
        "status": res.status,
        "reason": res.reason,
        "duration_s": float(t[-1]) if t.size else 0.0,
        "control_dt_s": res.config.control_dt_s,
        "physics_dt_s": res.physics_dt_s,
        "seed": info.get("seed"),
        "offset": info.get("offset"),
        "kappa": info.get("kappa"),
        "perturb": info.get("perturb") or {},
        "version": provenance()["snake_mj"],
        "provenance": provenance(),
        "rms_vhc_norm_rad": finite_rms(h_norm[win]),
        "rms_vhc_norm_rad_all": finite_rms(h_norm),
        "max_vhc_norm_rad": finite_maxabs(h_norm[win]),
        "max_vhc_norm_rad_all": finite_maxabs(h_norm),
        "vhc_norm_growth": growth_ratio(t, h_norm),
        "final_vhc_norm_rad": float(finite_h[-1]) if finite_h.size else None,
        "mean_torque_norm_nm": finite_mean(tau_norm[win & valid_tau]),
        "mean_torque_norm_nm_all": finite_mean(tau_norm[valid_tau]),
        "max_torque_norm_nm": float(tot["max_tau_norm"]) if res.steps else None,
        # over the logged samples (log_dt_s), as every windowed metric; the line above is over every step
        "max_torque_norm_nm_initial": finite_maxabs(tau_norm[~win & valid_tau]),
        "max_abs_joint_torque_nm": finite_maxabs(tau[valid_tau]) if tau.ndim == 2 else None,
        "torque_saturation_fraction": tot["sat_steps"] / steps,
        "torque_saturation_fraction_joints": tot["sat_joint_samples"] / (steps * n_in),
        "mechanical_energy_j": float(tot["energy"]),
        "control_energy_nm2s": float(tot["tau_sq"]),
        "min_vhc_norm_rad": float(np.min(finite_h)) if finite_h.size else None,
        "max_gait_frequency_radps": finite_maxabs(lam_dot),
        "max_gait_frequency_radps_settled": finite_maxabs(lam_dot[win]),
        "mean_gait_frequency_radps": finite_mean(lam_dot[win]),
        "mean_gait_frequency_radps_all": finite_mean(lam_dot),
        "vt_error_at_equilibrium_mps": _equilibrium(finite_mean(lam_dot[win]), info.get("speed_gain")),
        "wall_time_s": res.wall_time_s,
        "real_time_factor": float(t[-1]) / res.wall_time_s if res.wall_time_s > 0 and t.size else None,
        "control_steps": res.steps,
        "controller_us_per_step": controller_us_per_step(tot, res.steps),
        "mujoco_warnings": int(tot["warnings"]) if res.engine == "mujoco" else None,
        "nan_detected": bool(res.status == "diverged" and "NaN" in res.reason),
        "signals": {name: s.as_dict() for name, s in res.signals.items() if name in ts},
    }
    main = res.task.main_metrics
    m["main_metrics"] = list(MAIN_KEYS if main is None else main + ("mean_torque_norm_nm", "real_time_factor"))
    if t.size:
        m.update(res.task.metrics(ts, win))
    m.update(_health(res))
    m.update(signal_summaries(res))
    return {k: _finite_or_none(v) for k, v in m.items()}


MAIN_KEYS = ("distance_m", "progress_m", "final_cm", "mean_vt_mps", "mean_vt_over_vref", "rms_head_angle_error_rad",
             "mean_vt_error_mps", "vt_error_at_equilibrium_mps", "rms_vhc_norm_rad", "mean_torque_norm_nm",
             "torque_saturation_fraction", "mean_gait_frequency_radps", "real_time_factor")
"""Metrics printed at the end of ``snake-mj run`` and tabled by ``compare``."""
