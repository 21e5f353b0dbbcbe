"""The interface every plant implements, and the ground-friction mixin.

A plant is driven by the one control loop (:mod:`snake_mj.runner`) in the book's coordinates:
``reset(state)`` → repeatedly ``step(tau)``, ``observe()`` and, at the logging stride,
``health()``. Torques are in book order (τ_i acts on link i from link i+1, i = 1..n−1, N m) and
are saturated at the actuator limit by the plant. ``step`` advances exactly one control period
with the torque held, and raises :class:`SimulationDiverged` on NaN or an exploding state at
every step (``health`` is a report, not the divergence check).

- :class:`Plant`: the robot-independent interface (``kind``, ``engine``, ``n``, ``control_dt``,
  ``torque_limit``, ``time``; ``reset``, ``step``, ``observe``, ``health``, ``physics_dt``,
  ``saturate``, ``_check``).
- :class:`GroundFrictionPlant`: mixin of the plants on a floor whose friction the schedule sets
  every control step (``set_ground_friction``, ``coulomb``, ``kappa``). Channel plants are not
  ground-friction plants: a control loop calls ``set_ground_friction`` only on instances of it.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from snake_mj.errors import SimulationDiverged
from snake_mj.plant._kernels import clip, state_status
from snake_mj.state import BookState

MAX_RATE = 1e3
"""|θ̇| (rad/s) above which a run is declared diverged."""
MAX_SPEED = 1e2
"""|ṗ| (m/s) above which a run is declared diverged."""


@dataclass
class Health:
    """Health report of a plant (NaN where a quantity does not apply).

    Attributes:
        normal_force_ratio: Σ ground normal force / (n m g) at the last step (MuJoCo planar).
        links_without_contact: links with no active ground contact at the last step (MuJoCo planar).
        max_lift_m: highest link above its resting height at the last step (m).
        warnings: number of new MuJoCo warnings since the previous ``health()`` call (or the
            reset): the last step's when it is called every step, none lost when it is called
            only at the logging stride.
        nan: a NaN/Inf appeared in the state.
        extra: engine-specific signals (wall forces, pair coefficients, ...).
    """

    normal_force_ratio: float = math.nan
    links_without_contact: int = 0
    max_lift_m: float = math.nan
    warnings: int = 0
    nan: bool = False
    extra: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class CompiledPlant:
    """A plant's period as the loop's compiled blocks run it (:mod:`snake_mj.blocks`).

    Attributes:
        family: the compiled period's registry key (e.g. ``"mujoco-chain"``).
        args: () → the block kernel's plant arguments now, in its order (they may change
            between blocks: the analytic plant's friction coefficients and substep count).
        state: () → a writable copy of the observed flat book state.
        store: (time, x) → the plant's time and observed state after a block.
        diverged: (nan, x) → raise as the plant's own step raises at the state ``x`` after a
            period that failed the divergence check (``nan``: a non-finite engine state).
        friction: whether the block can write the task's ground friction into the plant.
        health: (the kernel's health output) → the plant's :class:`Health` after a block's lead
            period, as ``health()`` would give it there; None: the kernel does not read this
            plant's health, and a block takes no lead period (:meth:`snake_mj.blocks.Block.run`).
    """

    family: str
    args: Callable[[], tuple]
    state: Callable[[], np.ndarray]
    store: Callable[[float, np.ndarray], None]
    diverged: Callable[[bool, np.ndarray], None]
    friction: bool = False
    health: Callable[[np.ndarray], Health] | None = None


class Plant(ABC):
    """One plant in book coordinates (see the module docstring); robot-independent.

    Attributes:
        kind: the robot kind the plant simulates (``"planar"``, ``"channel"``, ``"double-pendulum"``,
            ``"wmr"``).
        engine: ``"analytic"`` or ``"mujoco"``.
        n: number of links.
        control_dt: control period (s).
        torque_limit: actuator limit (N m).
        time: simulated time since the last reset (s).
    """

    kind: str
    engine: str
    n: int
    control_dt: float
    torque_limit: float
    time: float
    input_unit: str = "N m"
    """Unit of the input vector (the logged ``tau_cmd``/``tau``)."""
    input_label: str = "τ"
    """Symbol of the input vector."""
    power_map: np.ndarray | None = None
    """A (n_inputs × n) map from θ̇ to the rates the inputs work on (power τ · A θ̇); None: the
    snake's joint rates φ̇_i = θ̇_i − θ̇_{i+1} (the loop's compiled fast path)."""

    @property
    def n_inputs(self) -> int:
        """Length of the input vector (the snake: n − 1 joint torques)."""
        return self.n - 1

    @abstractmethod
    def reset(self, state: BookState) -> None:
        """Put the plant exactly in ``state`` at t = 0 (MuJoCo: resting on the floor)."""

    @abstractmethod
    def step(self, tau: np.ndarray) -> np.ndarray:
        """Hold ``tau`` (saturated) for one control period; return the applied torque.

        Raises:
            SimulationDiverged: NaN/Inf or an exploding state after the step (checked every step).
        """

    @abstractmethod
    def observe(self) -> BookState:
        """The current state θ, p, θ̇, ṗ (copies)."""

    def health(self) -> Health:
        """Health of the last step (see :class:`Health`)."""
        return Health()

    def compiled_plant(self) -> CompiledPlant | None:
        """This plant's period as the loop's compiled blocks run it, or None (the default: every
        period runs :meth:`step` in Python). A plant offers it only when :meth:`step` is its own
        class's compiled path, unchanged on the instance (the bench's recording wraps it)."""
        return None

    def physics_dt(self) -> float:
        """The internal integration step (s)."""
        return self.control_dt

    def saturate(self, tau: np.ndarray) -> np.ndarray:
        """Clip to ±torque_limit; reject a wrong shape (a robot with other actuators overrides it)."""
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (self.n_inputs,):
            raise ValueError(f"tau must have shape ({self.n_inputs},), got {tau.shape}")
        # = np.clip(tau, -lim, lim) value for value (NaN kept; the limit is > 0), compiled: one call
        # instead of two ufuncs, whose overhead dominates on n − 1 values
        return clip(tau, self.torque_limit)

    def _check(self, x: np.ndarray) -> None:
        """Raise :class:`SimulationDiverged` on NaN/Inf or an exploding flat book state ``x``
        (layout of :mod:`snake_mj.state`; a robot with another state overrides this)."""
        code, v = state_status(x, self.n, MAX_RATE, MAX_SPEED)
        if code == 1:
            bad = int(v)
            raise SimulationDiverged(self.time, f"state[{bad}]", x[bad])
        if code == 2:
            raise SimulationDiverged(self.time, "max |theta_dot| (rad/s)", v)
        if code == 3:
            raise SimulationDiverged(self.time, "|p_dot| (m/s)", v)

class GroundFrictionPlant(ABC):
    """Mixin of the plants whose ground friction the schedule sets every control step.

    Attributes:
        coulomb: the plant's ground friction is Coulomb (μ = κ c: every MuJoCo planar plant, the
            analytic planar plant with law ``"coulomb"``); False for the viscous law.
        kappa: Coulomb coefficient per unit viscous coefficient (s/m), μ = κ c.
    """

    coulomb: bool
    kappa: float

    @abstractmethod
    def set_ground_friction(self, ct: float, cn: float) -> None:
        """Set the true ground friction from the book's viscous coefficients (N s/m).

        Coulomb plants use μ = κ c (κ: ``friction.kappa`` of the scenario), viscous ones c.
        """


__all__ = ["CompiledPlant", "MAX_RATE", "MAX_SPEED", "GroundFrictionPlant", "Health", "Plant"]
