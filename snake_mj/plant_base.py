"""The small interface every plant implements, and the analytic plant.

A plant is driven by the one control loop (:mod:`snake_mj.runner`) in the book's coordinates:
``reset(state)`` → repeatedly ``set_ground_friction(ct, cn)``, ``step(tau)``, ``observe()``,
``health()``. Torques are in book order (τ_i acts on link i from link i+1, i = 1..n−1, N m) and
are saturated at the actuator limit by the plant. ``step`` advances exactly one control period
with the torque held.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from snake_mj.analytic import ChannelModel, PlanarModel
from snake_mj.errors import ParameterError, SimulationDiverged
from snake_mj.integrate import rk4_hold, stable_substeps
from snake_mj.state import BookState

MAX_RATE = 1e3
"""|θ̇| (rad/s) above which a run is declared diverged."""
MAX_SPEED = 1e2
"""|ṗ| (m/s) above which a run is declared diverged."""


@dataclass
class Health:
    """Per-step health report of a plant (NaN where a quantity does not apply).

    Attributes:
        normal_force_ratio: Σ ground normal force / (n m g) (MuJoCo planar).
        links_without_contact: links with no active ground contact (MuJoCo planar).
        max_lift_m: highest link above its resting height (m).
        warnings: number of new MuJoCo warnings during the last step.
        nan: a NaN/Inf appeared in the state.
        extra: engine-specific signals (wall forces, pair coefficients, ...).
    """

    normal_force_ratio: float = math.nan
    links_without_contact: int = 0
    max_lift_m: float = math.nan
    warnings: int = 0
    nan: bool = False
    extra: dict[str, float] = field(default_factory=dict)


class Plant(ABC):
    """One snake plant in book coordinates (see the module docstring)."""

    kind: str  # "planar" or "channel"
    engine: str  # "analytic" or "mujoco"
    n: int
    control_dt: float
    torque_limit: float
    time: float

    @abstractmethod
    def reset(self, state: BookState) -> None:
        """Put the plant exactly in ``state`` at t = 0 (MuJoCo: resting on the floor)."""

    @abstractmethod
    def step(self, tau: np.ndarray) -> np.ndarray:
        """Hold ``tau`` (saturated) for one control period; return the applied torque."""

    @abstractmethod
    def observe(self) -> BookState:
        """The current state θ, p, θ̇, ṗ (copies)."""

    def set_ground_friction(self, ct: float, cn: float) -> None:
        """Set the true ground friction from the book's viscous coefficients (N s/m).

        Coulomb plants use μ = κ c (spec 40, "MuJoCo mapping"). Channel plants ignore it.
        """

    def health(self) -> Health:
        """Health of the last step."""
        return Health()

    def physics_dt(self) -> float:
        """The internal integration step (s)."""
        return self.control_dt

    def saturate(self, tau: np.ndarray) -> np.ndarray:
        """Clip to ±torque_limit; reject a wrong shape."""
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (self.n - 1,):
            raise ValueError(f"tau must have shape ({self.n - 1},), got {tau.shape}")
        return np.clip(tau, -self.torque_limit, self.torque_limit)

    def _check(self, x: np.ndarray) -> None:
        """Raise :class:`SimulationDiverged` on NaN/Inf or an exploding state."""
        n = self.n
        if not np.all(np.isfinite(x)):
            bad = int(np.flatnonzero(~np.isfinite(x))[0])
            raise SimulationDiverged(self.time, f"state[{bad}]", x[bad])
        rate = float(np.max(np.abs(x[n + 2 : 2 * n + 2])))
        if rate > MAX_RATE:
            raise SimulationDiverged(self.time, "max |theta_dot| (rad/s)", rate)
        speed = float(np.hypot(*x[2 * n + 2 :]))
        if speed > MAX_SPEED:
            raise SimulationDiverged(self.time, "|p_dot| (m/s)", speed)


class AnalyticPlant(Plant):
    """The book's analytic model integrated with fixed-step RK4, torque held per period.

    Args:
        model: a :class:`PlanarModel` (viscous or Coulomb ground friction) or a
            :class:`ChannelModel`.
        control_dt: control period (s).
        substeps: RK4 steps per period, or ``"auto"``: enough for stability of the current
            friction coefficients (1 for the book's viscous law at 1 ms; about 20 for the
            Coulomb law at ε_v = 1e-4 m/s), 4 for the channel.
        kappa: Coulomb coefficients μ = κ c (s/m) when the planar law is Coulomb.
        torque_limit: actuator limit (N m); the robot's own when None.
    """

    engine = "analytic"

    def __init__(
        self,
        model: PlanarModel | ChannelModel,
        control_dt: float = 1e-3,
        substeps: int | str = "auto",
        kappa: float = 0.2,
        torque_limit: float | None = None,
    ) -> None:
        if not (control_dt > 0) or not math.isfinite(control_dt):
            raise ParameterError("control_dt_s", control_dt, "must be a positive finite number")
        if substeps != "auto" and (not isinstance(substeps, int) or substeps < 1):
            raise ParameterError("analytic.substeps", substeps, "must be 'auto' or an integer >= 1")
        self.model = model
        self.kind = "channel" if isinstance(model, ChannelModel) else "planar"
        self.n = model.n
        self.control_dt = float(control_dt)
        self.kappa = float(kappa)
        self.torque_limit = model.robot.torque_limit if torque_limit is None else float(torque_limit)
        self._substeps_opt = substeps
        self._coef: tuple[float, float] | None = None
        self._substeps = self._pick_substeps()
        self._x = np.zeros(2 * self.n + 4)
        self.time = 0.0

    def _pick_substeps(self) -> int:
        if self._substeps_opt != "auto":
            return int(self._substeps_opt)
        if isinstance(self.model, ChannelModel):
            return max(4, stable_substeps(self.model.stiffness_rate(), self.control_dt))
        return stable_substeps(self.model.stiffness_rate(self._coef), self.control_dt)

    @property
    def substeps(self) -> int:
        """RK4 steps per control period currently in use."""
        return self._substeps

    def physics_dt(self) -> float:
        return self.control_dt / self._substeps

    @property
    def coefficients(self) -> tuple[float, float] | None:
        """The ground friction pair in the law's own units (None: the model default)."""
        return self._coef

    def set_ground_friction(self, ct: float, cn: float) -> None:
        if self.kind != "planar":
            return
        assert isinstance(self.model, PlanarModel)
        coef = (ct, cn) if self.model.law == "viscous" else (self.kappa * ct, self.kappa * cn)
        if coef != self._coef:
            self._coef = coef
            if self._substeps_opt == "auto":
                self._substeps = self._pick_substeps()

    def reset(self, state: BookState) -> None:
        if state.n != self.n:
            raise ValueError(f"state has n = {state.n} links, plant has {self.n}")
        self._x = state.to_vector()
        self.time = 0.0

    def step(self, tau: np.ndarray) -> np.ndarray:
        tau = self.saturate(tau)
        model, coef = self.model, self._coef
        if isinstance(model, PlanarModel):
            f = lambda y: model.rhs(y, tau, coef)
        else:
            f = lambda y: model.rhs(y, tau)
        with np.errstate(all="ignore"):
            x = rk4_hold(f, self._x, self.control_dt, self._substeps)
        self.time += self.control_dt
        self._check(x)
        self._x = x
        return tau

    def observe(self) -> BookState:
        return BookState.from_vector(self._x)

    def health(self) -> Health:
        """The analytic planar model carries exactly m g per link; only NaN can go wrong here
        (an exploding state raises in :meth:`step`)."""
        return Health(nan=not bool(np.all(np.isfinite(self._x))))
