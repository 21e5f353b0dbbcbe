"""The wheeled mobile robot's analytic plant: the kinematic model of book eq. 5.3, stepped exactly.

:class:`WMRPlant` is the base of both engines' plants (two inputs (v, ω), saturated through the
wheels, :func:`snake_mj.robots.wmr.model.saturate_inputs`); :class:`AnalyticWMRPlant` integrates
(5.3) exactly over each period with (v, ω) held (:func:`~snake_mj.robots.wmr.model.unicycle_step`).
The MuJoCo plant is :class:`snake_mj.robots.wmr.mujoco.MujocoWMRPlant`.
"""

from __future__ import annotations

import math

import numpy as np

from snake_mj.errors import ParameterError
from snake_mj.plant.base import Plant
from snake_mj.robots.wmr.model import WMRParams, saturate_inputs, unicycle_step
from snake_mj.state import BookState


class WMRPlant(Plant):
    """Base of the WMR plants: n = 1 (θ), two inputs (v, ω) saturated through the wheels."""

    kind = "wmr"
    n_inputs = 2
    input_unit = "m/s, rad/s"
    input_label = "u = (v, ω)"
    power_map = np.full((2, 1), np.nan)  # kinematic inputs: the model knows no mechanical work (energy null)
    params: WMRParams

    def saturate(self, tau: np.ndarray) -> np.ndarray:
        return saturate_inputs(self.params, tau)


class AnalyticWMRPlant(WMRPlant):
    """The kinematic model (5.3) integrated exactly per period (module docstring).

    ``observe`` gives the velocities of the inputs applied during the last period (zero at t = 0).
    """

    engine = "analytic"

    def __init__(self, params: WMRParams, control_dt: float = 1e-3) -> None:
        if not (control_dt > 0) or not math.isfinite(control_dt):
            raise ParameterError("control_dt_s", control_dt, "must be a positive finite number")
        self.params = params
        self.n = 1
        self.control_dt = float(control_dt)
        self.torque_limit = math.inf
        self.time = 0.0
        self._x = np.zeros(3)
        self._u = np.zeros(2)

    def reset(self, state: BookState) -> None:
        self._x = np.array([state.p[0], state.p[1], state.theta[0]], dtype=float)
        self._u = np.zeros(2)
        self.time = 0.0

    def step(self, tau: np.ndarray) -> np.ndarray:
        u = self.saturate(tau)
        self._x, self._u = unicycle_step(self._x, float(u[0]), float(u[1]), self.control_dt), u
        self.time += self.control_dt
        self._check(self.observe().to_vector())
        return u

    def observe(self) -> BookState:
        x, (v, w) = self._x, self._u
        return BookState(x[2:3], x[:2], np.array([w]), np.array([v * math.cos(x[2]), v * math.sin(x[2])]))


__all__ = ["AnalyticWMRPlant", "WMRPlant"]
