"""The control loop: the only loop that drives a plant with a controller.

scenario (data) → plant + controller → this loop → sinks (time series, metrics, rerun, figures,
video). Per control period k (t = k Te):

1. the true friction c(t) is applied to the plant (MuJoCo: μ = κ c);
2. the controller gets the measurement (t, θ, θ̇, p, ṗ) and returns τ and its signals;
3. the plant saturates τ at the actuator limit and holds it for Te (a whole number of physics
   steps), then reports its health.

Samples are logged every ``log_dt_s``. A diverging run (NaN/Inf, exploding state, non-finite
torque) stops with a reason and keeps every sample computed so far.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from controllers import Controller, Measurement
from snake_mj.errors import SimulationDiverged
from snake_mj.plant_base import Plant
from snake_mj.scenarios import Scenario
from snake_mj.schedules import FrictionSchedule


@dataclass
class RunResult:
    """Everything a run produced (before it is written to disk).

    Attributes:
        timeseries: arrays sampled every ``log_dt_s`` (see :class:`Recorder`).
        totals: control-rate accumulators (energy, saturation, max torque, health extremes).
        status: ``"completed"`` or ``"diverged"``.
        reason: one-line divergence reason ("" when completed).
        wall_time_s: wall-clock time of the loop.
        steps: control steps taken.
    """

    scenario: Scenario
    engine: str
    timeseries: dict[str, np.ndarray]
    totals: dict[str, float]
    status: str
    reason: str
    wall_time_s: float
    steps: int
    physics_dt_s: float


class Recorder:
    """Collects samples as lists and stacks them into arrays at the end."""

    def __init__(self) -> None:
        self._cols: dict[str, list[Any]] = {}
        self._count = 0

    def add(self, row: dict[str, Any]) -> None:
        for k, v in row.items():
            col = self._cols.get(k)
            if col is None:  # a signal first seen now: pad the past with NaN
                col = self._cols[k] = [np.full(np.shape(v), np.nan)] * self._count
            col.append(np.array(v, dtype=float, copy=True))
        for k, col in self._cols.items():
            if len(col) == self._count:  # a signal missing this time
                col.append(np.full(np.shape(col[-1]) if col else (), np.nan))
        self._count += 1

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.stack(v) if v else np.zeros(0) for k, v in self._cols.items()}


def head_frame_velocity(theta_n: float, p_dot: np.ndarray) -> tuple[float, float]:
    """(v_t, v_n): CM velocity along / across the head link (spec 10)."""
    c, s = math.cos(theta_n), math.sin(theta_n)
    return c * p_dot[0] + s * p_dot[1], -s * p_dot[0] + c * p_dot[1]


def run_loop(
    sc: Scenario,
    engine: str,
    plant: Plant,
    controller: Controller,
    friction: FrictionSchedule,
    initial,
    duration_s: float | None = None,
    progress: Callable[[int], None] | None = None,
) -> RunResult:
    """Run one scenario to its end or to divergence (see the module docstring)."""
    dt = sc["control_dt_s"]
    T = sc["duration_s"] if duration_s is None else duration_s
    steps = int(round(T / dt))
    stride = int(round(sc["log_dt_s"] / dt))
    heading, speed = sc["reference"]["heading_rad"], sc["reference"]["speed_mps"]
    limit = plant.torque_limit
    coulomb = engine == "mujoco" or getattr(getattr(plant, "model", None), "law", "") == "coulomb"
    kappa = sc["friction"]["kappa"]
    n = plant.n
    plant.reset(initial)
    controller.reset()
    rec = Recorder()
    tot = dict(energy=0.0, sat_steps=0, sat_joint_samples=0, max_tau_norm=0.0, ratio_min=math.inf,
               ratio_max=-math.inf, contact_loss_steps=0, warnings=0, max_lift=-math.inf)
    status, reason = "completed", ""
    t0 = time.perf_counter()
    k = 0
    meas = None
    try:
        for k in range(steps + 1):
            t = k * dt
            ct, cn = friction(t)
            plant.set_ground_friction(ct, cn)
            s = plant.observe()
            meas = Measurement(t, s.theta, s.theta_dot, s.p, s.p_dot)
            if k == steps:  # final sample only
                out = None
            else:
                out = controller.step(meas)
                tau_cmd = np.asarray(out.tau, dtype=float)
                if not np.all(np.isfinite(tau_cmd)):
                    raise SimulationDiverged(t, "controller torque", tau_cmd[~np.isfinite(tau_cmd)][0])
            if k % stride == 0 or k == steps:
                vt, vn = head_frame_velocity(s.theta[-1], s.p_dot)
                row: dict[str, Any] = dict(t=t, theta=s.theta, theta_dot=s.theta_dot, p=s.p, p_dot=s.p_dot,
                                           head_angle_error=s.theta[-1] - heading, vt=vt, vn=vn,
                                           vt_error=vt - speed)
                if coulomb and plant.kind == "planar":
                    row.update(mu_t=kappa * ct, mu_n=kappa * cn)
                row.update(ct=ct, cn=cn)
                if out is not None:
                    row["tau_cmd"] = tau_cmd
                    row["tau"] = np.clip(tau_cmd, -limit, limit)
                    for name, v in out.signals.items():
                        if name not in row:
                            row[name] = v
                rec.add(row)
            if out is None:
                break
            applied = plant.step(tau_cmd)
            phi_dot = -np.diff(s.theta_dot)
            tot["energy"] += abs(float(applied @ phi_dot)) * dt
            over = np.abs(tau_cmd) > limit
            tot["sat_steps"] += int(over.any())
            tot["sat_joint_samples"] += int(over.sum())
            tot["max_tau_norm"] = max(tot["max_tau_norm"], float(np.linalg.norm(applied)))
            h = plant.health()
            tot["warnings"] += h.warnings
            if not math.isnan(h.normal_force_ratio) and t >= 0.1:
                tot["ratio_min"] = min(tot["ratio_min"], h.normal_force_ratio)
                tot["ratio_max"] = max(tot["ratio_max"], h.normal_force_ratio)
                tot["contact_loss_steps"] += int(h.links_without_contact > 0)
            if not math.isnan(h.max_lift_m):
                tot["max_lift"] = max(tot["max_lift"], h.max_lift_m)
            if h.nan:
                raise SimulationDiverged(plant.time, "plant state", "NaN")
            if progress is not None and k % 1000 == 0:
                progress(k)
    except SimulationDiverged as e:
        status, reason = "diverged", str(e)
    wall = time.perf_counter() - t0
    ts = rec.arrays()
    done = k if status == "diverged" else steps
    return RunResult(sc, engine, ts, {**tot, "n": n}, status, reason, wall, done, plant.physics_dt())

