"""The analytic plants: the book's models integrated with fixed-step RK4, torque held per period.

:class:`AnalyticPlant` holds the shared stepping, state I/O and health;
:class:`AnalyticPlanarPlant` (:class:`~snake_mj.analytic.PlanarModel`, viscous or Coulomb ground
friction) and :class:`AnalyticChannelPlant` (:class:`~snake_mj.analytic.ChannelModel`) give the
right-hand side and the automatic substep count. No branching on the robot inside a plant: one
class per robot and engine.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections.abc import Callable

import numpy as np

from snake_mj._loop_kernels import first_nonfinite
from snake_mj.analytic import ChannelModel, PlanarModel
from snake_mj.analytic.chain import ChainModel
from snake_mj.backend import DEFAULT_KERNELS, KERNELS, choose
from snake_mj.errors import ParameterError
from snake_mj.integrate import RK4_REAL_AXIS_LIMIT, STABLE_SAFETY, SUBSTEPS_MAX, rk4_hold, stable_substeps
from snake_mj.plant.base import MAX_RATE, MAX_SPEED, CompiledPlant, GroundFrictionPlant, Health, Plant
from snake_mj.robots.snake.plant._kernels import advance_checked
from snake_mj.state import BookState, state_length


class AnalyticPlant(Plant):
    """The book's analytic model integrated with fixed-step RK4, torque held per period.

    Shared stepping, state I/O and health; a subclass gives the held-torque right-hand side
    (:meth:`_rhs`) and the automatic substep count (:meth:`_auto_substeps`).

    Args:
        model: the analytic model (a :class:`ChainModel` with ``rhs``).
        control_dt: control period (s).
        substeps: RK4 steps per period, or ``"auto"`` (see the subclasses).
        torque_limit: actuator limit (N m); the robot's own when None.
        kernels: ``"numpy"`` (the reference: :func:`snake_mj.integrate.rk4_hold` over the
            model's ``rhs``) or ``"numba"`` (the compiled RK4 of :mod:`snake_mj.analytic._rk4_kernel`,
            the same arithmetic per step; agreement within 1e-9 per period).
    """

    engine = "analytic"

    def __init__(
        self,
        model: ChainModel,
        control_dt: float = 1e-3,
        substeps: int | str = "auto",
        torque_limit: float | None = None,
        kernels: str = DEFAULT_KERNELS,
    ) -> None:
        if not (control_dt > 0) or not math.isfinite(control_dt):
            raise ParameterError("control_dt_s", control_dt, "must be a positive finite number")
        if substeps != "auto" and (not isinstance(substeps, int) or substeps < 1):
            raise ParameterError("analytic.substeps", substeps, "must be 'auto' or an integer >= 1")
        self.model = model
        self.n = model.n
        self.control_dt = float(control_dt)
        self.torque_limit = model.robot.torque_limit if torque_limit is None else float(torque_limit)
        self._substeps_opt = substeps
        self._substeps = self._pick_substeps()
        self._x = np.zeros(state_length(self.n))
        self._tau_shape = (self.n - 1,)
        self._slices = BookState.slices(self.n)
        self.time = 0.0
        if kernels not in KERNELS:
            raise ParameterError("kernels", kernels, "must be 'numba' or 'numpy'")
        self.kernels = kernels
        # the period's strategy, chosen once: saturation, RK4 and the state check in one compiled call, or numpy
        self._period = choose(kernels, self._bind_compiled, lambda: self._period_reference)

    def _bind_compiled(self):
        """The compiled RK4's constant arrays and default coefficients, once; the compiled period."""
        from snake_mj.analytic import fast

        prep = fast.prepare(self.model)
        self._prm, self._default_coef = prep.prm, prep.coef
        return self._period_compiled

    @abstractmethod
    def _rhs(self, tau: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
        """The autonomous right-hand side ẋ = f(x) with ``tau`` (and the friction) held."""

    @abstractmethod
    def _kernel_inputs(self) -> tuple[np.ndarray, float, float]:
        """(prm, c1, c2) of :func:`snake_mj.analytic._rk4_kernel.rk4_hold_chain` for this plant now."""

    def _advance_numpy(self, tau: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            return rk4_hold(self._rhs(tau), self._x, self.control_dt, self._substeps)

    @abstractmethod
    def _auto_substeps(self) -> int:
        """RK4 steps per period that keep the integration stable (``substeps="auto"``)."""

    def _pick_substeps(self) -> int:
        if self._substeps_opt != "auto":
            k = int(self._substeps_opt)
        else:
            k = self._auto_substeps()
        if k > SUBSTEPS_MAX:
            raise ParameterError(
                "analytic.substeps",
                k if k < 10**12 else float(k),
                f"more than SUBSTEPS_MAX = {SUBSTEPS_MAX} RK4 steps per "
                "control period (the model's stiffness: lower the friction or wall coefficients, raise "
                "analytic.eps_v or robot.mass_kg, or shorten control_dt_s)",
            )
        return k

    @property
    def substeps(self) -> int:
        """RK4 steps per control period currently in use."""
        return self._substeps

    def physics_dt(self) -> float:
        return self.control_dt / self._substeps

    def reset(self, state: BookState) -> None:
        if state.n != self.n:
            raise ValueError(f"state has n = {state.n} links, plant has {self.n}")
        self._x = state.to_vector()
        self._x.setflags(write=False)  # observe() hands out views
        self.time = 0.0

    def _period_compiled(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(the state after one period, the applied torque) by one compiled call."""
        tau = np.asarray(tau, dtype=float)
        if tau.shape != self._tau_shape:
            raise ValueError(f"tau must have shape ({self.n - 1},), got {tau.shape}")
        prm, c1, c2 = self._kernel_inputs()
        x, applied = np.empty(self._x.shape[0]), np.empty(self._tau_shape[0])
        code, _ = advance_checked(self._x, tau, self.torque_limit, prm, c1, c2, self.control_dt, self._substeps,
                                  MAX_RATE, MAX_SPEED, x, applied)
        self.time += self.control_dt
        if code:
            self._check(x)  # raises with the reason
        return x, applied

    def _period_reference(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(the state after one period, the applied torque) in numpy."""
        tau = self.saturate(tau)
        x = self._advance_numpy(tau)
        self.time += self.control_dt
        self._check(x)
        return x, tau

    def step(self, tau: np.ndarray) -> np.ndarray:
        x, tau = self._period(tau)
        x.setflags(write=False)  # observe() hands out views
        self._x = x
        return tau

    def compiled_plant(self) -> CompiledPlant | None:
        """The period of :meth:`_period_compiled` for the loop's compiled blocks (family
        ``"analytic-chain"``; the friction coefficients and the substep count read at each block),
        when :meth:`step` is one a block runs (:meth:`_block_substeps`) and the instance's is
        unchanged."""
        resub = self._block_substeps()
        if resub is None or "step" in vars(self) or self._period != self._period_compiled or self.power_map is not None:
            return None

        fr = self._block_friction

        def args() -> tuple:
            prm, c1, c2 = self._kernel_inputs()
            return (*(fr() or (False, 0.0, -math.inf, math.inf)), prm, c1, c2, self._substeps, resub,
                    self.torque_limit, MAX_RATE, MAX_SPEED, self.control_dt)

        def store(time: float, x: np.ndarray) -> None:
            self.time = time
            x.setflags(write=False)
            self._x = x
            self._after_block()

        def diverged(nan: bool, x: np.ndarray) -> None:
            self._check(x)  # the state stays the one before the period, as when step() raises

        return CompiledPlant("analytic-chain", args, lambda: np.array(self._x), store, diverged,
                             friction=fr() is not None, health=_lead_health)

    def _block_friction(self) -> tuple[bool, float, float, float] | None:
        """(Coulomb law, κ, and the interval of the larger coefficient that keeps the substep
        count) when a compiled block can set the ground friction as ``set_ground_friction``
        does; None: this plant has no ground friction."""
        return None

    def _block_substeps(self) -> tuple | None:
        """How a compiled block picks each period's substep count: () the current one throughout
        (this class's :meth:`step`); None: a block cannot run this plant's step (a subclass's)."""
        return () if type(self).step is AnalyticPlant.step else None

    def _after_block(self) -> None:
        """What :meth:`step` does after a period that a block does not (nothing here)."""

    def observe(self) -> BookState:
        x = self._x  # replaced, never written, by step()
        a, b, c, d = self._slices
        return BookState.trusted(x[a], x[b], x[c], x[d])

    def health(self) -> Health:
        """The analytic planar model carries exactly m g per link; only NaN can go wrong here
        (an exploding state raises in :meth:`step`)."""
        return Health(nan=first_nonfinite(self._x) >= 0)  # compiled: np.all(np.isfinite(x)) is 3-5 µs a logged period


def _lead_health(hout: np.ndarray) -> Health:
    """:meth:`AnalyticPlant.health` after a block's lead period, from the kernel's health output
    (:func:`snake_mj.blocks._kernels.analytic_chain`: ``hout[4]``, NaN in the state)."""
    return Health(nan=bool(hout[4] != 0.0))


class AnalyticPlanarPlant(AnalyticPlant, GroundFrictionPlant):
    """The planar snake on flat ground (:class:`PlanarModel`, viscous or Coulomb friction law).

    Args:
        model: the planar model; its law decides what :meth:`set_ground_friction` sets.
        control_dt: control period (s).
        substeps: RK4 steps per period, or ``"auto"``: enough for stability of the current
            friction coefficients (1 for the book's viscous law at 1 ms; about 20 for the
            Coulomb law at ε_v = 1e-4 m/s), re-picked when the coefficients change.
        kappa: Coulomb coefficients μ = κ c (s/m) when the law is Coulomb.
        torque_limit: actuator limit (N m); the robot's own when None.
    """

    kind = "planar"

    def __init__(
        self,
        model: PlanarModel,
        control_dt: float = 1e-3,
        substeps: int | str = "auto",
        kappa: float = 0.2,
        torque_limit: float | None = None,
        kernels: str = DEFAULT_KERNELS,
    ) -> None:
        self.kappa = float(kappa)
        self.coulomb = model.law == "coulomb"
        self._coef: tuple[float, float] | None = None
        self._kernel_coef = (0.0, 0.0)
        # the interval of larger coefficients c_max that give the current substep count (see
        # _substeps_interval): a c(t) that changes every step (the ch2 profile) re-picks the count
        # only when c_max leaves it, not every step
        self._same_substeps = (math.inf, -math.inf)
        super().__init__(model, control_dt, substeps, torque_limit, kernels)

    def _bind_compiled(self):
        period = super()._bind_compiled()
        self._kernel_coef = (float(self._default_coef[0]), float(self._default_coef[1]))
        return period

    def _auto_substeps(self) -> int:
        return stable_substeps(self.model.stiffness_rate(self._coef), self.control_dt)

    def _rhs(self, tau: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
        model, coef = self.model, self._coef
        return lambda y: model.rhs(y, tau, coef)

    def _kernel_inputs(self) -> tuple[np.ndarray, float, float]:
        ct, cn = self._kernel_coef  # float(c_t), float(c_n) of the coefficients in force (set_ground_friction)
        return self._prm, ct, cn

    @property
    def coefficients(self) -> tuple[float, float] | None:
        """The ground friction pair in the law's own units (None: the model default)."""
        return self._coef

    def set_ground_friction(self, ct: float, cn: float) -> None:
        coef = (self.kappa * ct, self.kappa * cn) if self.coulomb else (ct, cn)
        if coef != self._coef:
            self._coef = coef
            self._kernel_coef = (float(coef[0]), float(coef[1]))
            if self._substeps_opt == "auto":
                c = max(coef)  # = stiffness_rate's c_max
                lo, hi = self._same_substeps
                if not lo <= c <= hi:  # (NaN too: then the pick raises)
                    try:
                        self._substeps = self._pick_substeps()
                    except ParameterError as e:  # name what set the stiffness: the task's ground friction
                        raise ParameterError(e.field, e.value, f"{e.reason}; at the true ground "
                                             f"friction (c_t, c_n) = ({ct:g}, {cn:g}) N s/m of friction.ct, "
                                             "friction.cn or friction.schedule") from None
                    self._same_substeps = self._substeps_interval(c, self._substeps)

    def _block_friction(self) -> tuple[bool, float, float, float] | None:
        lo, hi = self._same_substeps if self._substeps_opt == "auto" else (-math.inf, math.inf)
        return self.coulomb, self.kappa, lo, hi

    def _substeps_interval(self, c: float, k: int) -> tuple[float, float]:
        """An interval [lo, hi] ∋ c of c_max on which the automatic substep count is k (as at c).

        The count, ``stable_substeps(stiffness_rate(coef))``, depends on c_max = max(coef) alone
        and does not decrease with it for c_max ≥ 0: products and quotients by positive
        constants, a square and a ceiling, each monotone in floating point too. So every c_max
        between two points of count k has count k, and a bisection finds the ends (about 60
        evaluations, once per change of the count)."""
        if not (c >= 0.0 and math.isfinite(c)):
            return (math.inf, -math.inf)  # empty: pick every time

        def count(v: float) -> int | None:
            try:
                return stable_substeps(self.model.stiffness_rate((v, v)), self.control_dt)
            except (ValueError, OverflowError, ZeroDivisionError):
                return None

        def end(inside: float, outside: float) -> float:  # the last point of count k from inside
            for _ in range(200):
                mid = 0.5 * (inside + outside)
                if mid == inside or mid == outside:
                    break
                if count(mid) == k:
                    inside = mid
                else:
                    outside = mid
            return inside

        if count(c) != k:
            return (math.inf, -math.inf)
        up = max(2.0 * c, 1e-300)
        while count(up) == k and up < 1e300:
            up *= 2.0
        hi = end(c, up) if count(up) != k else up
        lo = 0.0 if count(0.0) == k else end(c, 0.0)
        return (lo, hi)


class AnalyticChannelPlant(AnalyticPlant):
    """The snake of elliptical links in the channel (:class:`ChannelModel`); no ground friction.

    Args:
        model: the channel model.
        control_dt: control period (s).
        substeps: RK4 steps per period, or ``"auto"``: re-picked every control period from the
            state, at least :data:`MIN_CHANNEL_SUBSTEPS` and as many as the wall contact's fastest
            rate at that state needs (:meth:`ChannelModel.stiffness_rate`: the Hertz spring and
            the slope of the wall law, which makes the ``ratchet`` law need tens of substeps).
        torque_limit: actuator limit (N m); the robot's own when None.
    """

    kind = "channel"

    def __init__(
        self,
        model: ChannelModel,
        control_dt: float = 1e-3,
        substeps: int | str = "auto",
        torque_limit: float | None = None,
        kernels: str = DEFAULT_KERNELS,
    ) -> None:
        from snake_mj.analytic.channel import REFERENCE_DEPTH_M

        self._floor_force = float(model.hertz(REFERENCE_DEPTH_M))
        super().__init__(model, control_dt, substeps, torque_limit, kernels)
        # the stiffness bound of the substep count, compiled (agreement to rounding) or the model's
        self._stiffness_rate = choose(kernels, self._compiled_stiffness_rate, lambda: model.stiffness_rate)

    def _compiled_stiffness_rate(self):
        from snake_mj.analytic._channel_kernels import channel_rate_kernel

        prm, floor = self._prm, self._floor_force
        return lambda x: channel_rate_kernel(x, prm, floor)

    def _auto_substeps(self) -> int:
        return max(MIN_CHANNEL_SUBSTEPS, stable_substeps(self.model.stiffness_rate(), self.control_dt))

    def _substeps_at(self, x: np.ndarray) -> int:
        return max(MIN_CHANNEL_SUBSTEPS, stable_substeps(self._stiffness_rate(x), self.control_dt))

    def reset(self, state: BookState) -> None:
        super().reset(state)
        if self._substeps_opt == "auto":
            self._substeps = self._substeps_at(self._x)

    def step(self, tau: np.ndarray) -> np.ndarray:
        applied = super().step(tau)
        if self._substeps_opt == "auto":  # the next period's count, from the state it starts at
            self._substeps = self._substeps_at(self._x)
        return applied

    def _block_substeps(self) -> tuple | None:
        """A fixed count throughout (()), or, with ``substeps = "auto"``, the count re-picked after
        every period in the block as :meth:`step` re-picks it (:func:`snake_mj.blocks._kernels._substeps`:
        the floor force, :data:`MIN_CHANNEL_SUBSTEPS`, the safety and the limit of
        :func:`stable_substeps`; on the compiled stiffness rate only)."""
        if type(self).step is not AnalyticChannelPlant.step:
            return None
        if self._substeps_opt != "auto":
            return ()
        if self.kernels != "numba":
            return None
        return (self._floor_force, MIN_CHANNEL_SUBSTEPS, STABLE_SAFETY, RK4_REAL_AXIS_LIMIT)

    def _after_block(self) -> None:
        if self._substeps_opt == "auto":  # the next period's count, as step() picks it (and refuses a bad rate)
            self._substeps = self._substeps_at(self._x)

    def _rhs(self, tau: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
        model = self.model
        return lambda y: model.rhs(y, tau)

    def _kernel_inputs(self) -> tuple[np.ndarray, float, float]:
        return self._prm, float(self._default_coef[0]), 0.0  # (μ_fric, unused)


MIN_CHANNEL_SUBSTEPS = 4
"""Fewest RK4 substeps per control period of the analytic channel: the book's wall law at 1 ms
gives the same run with 4 and with 64 (10 s of C8: CM within 1e-10 m)."""


__all__ = ["MIN_CHANNEL_SUBSTEPS", "AnalyticChannelPlant", "AnalyticPlanarPlant", "AnalyticPlant"]
