"""The double pendulum's analytic plant: book eq. 1.22 (the model of
:class:`snake_mj.robots.double_pendulum.model.DoublePendulumModel`) integrated with fixed-step RK4.

The MuJoCo plant is :class:`snake_mj.robots.double_pendulum.mujoco.MujocoDoublePendulumPlant`.
"""

from __future__ import annotations

import math

import numpy as np

from snake_mj.errors import ParameterError, SimulationDiverged
from snake_mj.integrate import rk4_hold
from snake_mj.plant_base import Plant
from snake_mj.robots.double_pendulum.model import DoublePendulumModel, PendulumParams
from snake_mj.state import BookState


class AnalyticDoublePendulumPlant(Plant):
    """The model of book eq. 1.22 integrated with fixed-step RK4, torque held per period.

    Args:
        params: the true pendulum.
        control_dt: control period (s).
        substeps: RK4 steps per period (at 1 ms one step keeps the energy of a free swing to
            about 1e-10 J over 10 s: ``tests/test_double_pendulum.py``).
    """

    kind = "double-pendulum"
    engine = "analytic"
    n_inputs = 1
    power_map = np.array([[1.0, 0.0]])  # the motor works on θ̇1

    def __init__(self, params: PendulumParams, control_dt: float = 1e-3, substeps: int = 1) -> None:
        if not (control_dt > 0) or not math.isfinite(control_dt):
            raise ParameterError("control_dt_s", control_dt, "must be a positive finite number")
        if not isinstance(substeps, int) or substeps < 1:
            raise ParameterError("analytic.substeps", substeps, "must be an integer >= 1")
        self.model = DoublePendulumModel(params)
        self.n = 2
        self.control_dt = float(control_dt)
        self.torque_limit = params.torque_limit
        self._substeps = substeps
        self._x = np.zeros(4)
        self.time = 0.0

    def physics_dt(self) -> float:
        return self.control_dt / self._substeps

    def reset(self, state: BookState) -> None:
        self._x = np.concatenate([state.theta, state.theta_dot]).astype(float)
        self.time = 0.0

    def step(self, tau: np.ndarray) -> np.ndarray:
        tau = self.saturate(tau)
        u = float(tau[0])
        try:
            with np.errstate(all="ignore"):
                x = rk4_hold(lambda y: self.model.rhs(y, u), self._x, self.control_dt, self._substeps)
        except (ValueError, OverflowError, np.linalg.LinAlgError) as e:  # math.cos(inf) inside an RK4 stage
            raise SimulationDiverged(self.time + self.control_dt, "pendulum state within the RK4 step",
                                     f"non-finite ({e})") from None
        self.time += self.control_dt
        self._check(self.model.state(x[:2], x[2:]).to_vector())
        self._x = x
        return tau

    def observe(self) -> BookState:
        return self.model.state(self._x[:2], self._x[2:])


__all__ = ["AnalyticDoublePendulumPlant"]
