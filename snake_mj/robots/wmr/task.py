"""The wheeled mobile robot's task: track a reference trajectory (book §5.2.6, Figs. 5.2-5.7)."""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from snake_mj.errors import ParameterError
from snake_mj.protocol import Signal
from snake_mj.robots.wmr.model import TRAJECTORIES, PoseReference, initial_pose, pose_reference, posture_error
from snake_mj.state import BookState
from snake_mj.stats import finite_maxabs, finite_rms, settle_time
from snake_mj.task import Task

SETTLE_BOUND_M = 0.02
"""The issue's bound on the position error after settling (m)."""


class WMRTask(Task):
    """Track a reference trajectory with the WMR (book §5.2.6, Figs. 5.2-5.7).

    Errors: the flat outputs F = (e_x, e_y) and e_θ (body frame, eq. 5.6), the global position
    error ‖(x_r − x, y_r − y)‖ (Figs. 5.4, 5.7), and the reference (x_r, y_r, v_r, ω_r). Metrics:
    ``final_position_error_m``, ``max_position_error_after_settle_m`` (t ≥ t_settle),
    ``rms_position_error_m``, ``max_abs_heading_error_after_settle_rad``,
    ``position_settle_time_s`` (from then on the error stays below :data:`SETTLE_BOUND_M`),
    ``final_abs_heading_error_rad`` (0: forwards, π: driving backwards along the reference).

    Args:
        trajectory: a key of :data:`TRAJECTORIES`.
        initial_error: (e_x, e_y) at t = 0 (m), the book's F(0) = (0.1, 0.2).
        initial_heading_error: e_θ at t = 0 (rad).
    """

    robot_kind = "wmr"
    signals = (
        Signal("ex", "m", "F1 = e_x [m]"),
        Signal("ey", "m", "F2 = e_y [m]"),
        Signal("etheta", "rad", "e_θ [rad]", plot=True, figure="heading_error"),
        Signal("position_error", "m", "global position error ‖q_r − q‖ [m]", plot=True, logy=True),
        Signal("x_ref", "m", "x_r [m]"),
        Signal("y_ref", "m", "y_r [m]"),
        Signal("v_ref", "m/s", "v_r [m/s]"),
        Signal("omega_ref", "rad/s", "ω_r [rad/s]"),
    )
    main_metrics: ClassVar[tuple[str, ...]] = ("final_position_error_m", "max_position_error_after_settle_m",
                                               "position_settle_time_s", "rms_position_error_m",
                                               "final_abs_heading_error_rad")

    def __init__(self, trajectory: str, initial_error: tuple[float, float], initial_heading_error: float) -> None:
        if trajectory not in TRAJECTORIES:
            raise ParameterError("reference.trajectory", trajectory, f"must be one of {sorted(TRAJECTORIES)}")
        self.trajectory = trajectory
        self._initial = initial_pose(pose_reference(trajectory, 0.0), *initial_error, initial_heading_error)

    def initial_state(self) -> BookState:
        return self._initial

    def reference(self, t: float) -> PoseReference:
        return pose_reference(self.trajectory, t)

    def errors(self, state: BookState, ref: Any) -> dict[str, float]:
        ex, ey, eth = posture_error(ref, state.p, float(state.theta[0]))
        return dict(ex=ex, ey=ey, etheta=eth, position_error=math.hypot(ref.x - state.p[0], ref.y - state.p[1]),
                    x_ref=ref.x, y_ref=ref.y, v_ref=ref.v, omega_ref=ref.omega)

    def metrics(self, ts: dict[str, np.ndarray], window: np.ndarray) -> dict[str, Any]:
        e = ts["position_error"]
        fin = e[np.isfinite(e)]
        return {
            "final_position_error_m": float(fin[-1]) if fin.size else None,
            "max_position_error_after_settle_m": finite_maxabs(e[window]),
            "rms_position_error_m": finite_rms(e[window]),
            "max_abs_heading_error_after_settle_rad": finite_maxabs(ts["etheta"][window]),
            # e_θ is not a flat output: F → 0 holds with the robot facing forwards (0) or driving
            # backwards along the reference (π); which one the transient picks is measured here
            "final_abs_heading_error_rad": finite_maxabs(ts["etheta"][-1:]),
            "position_settle_time_s": settle_time(ts["t"], e, SETTLE_BOUND_M),
            "final_pose": [float(ts["p"][-1, 0]), float(ts["p"][-1, 1]), float(ts["theta"][-1, 0])],
        }


__all__ = ["SETTLE_BOUND_M", "WMRTask"]
