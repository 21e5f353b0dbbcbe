"""The controller protocol: what a controller sees, what it returns, what it declares.

A controller sees only the :class:`Measurement` (time, the measured state, the torque it knows
was applied during the last period after the actuator's saturation, and the task's
:class:`Reference`) and its own nominal model from :mod:`snake_mj.analytic`; it never imports
MuJoCo or a plant. Each controller class declares:

- ``kind``: its name in the registry (``[controller] kind``);
- ``Params``: a frozen dataclass whose field names are the scenario's ``[controller]`` keys
  (spelled as the book's tables spell the gains; each docstring gives symbol, unit and table);
- ``signals``: the :class:`Signal` s it logs, with unit and label; the metrics, figures and the
  rerun writer iterate over these declarations;
- ``robot_kinds``: the robots it can drive.

``reset()`` returns every internal state to its initial value; ``step(meas)`` computes the torque
for the coming period and advances internal states. A user's own controller is a subclass in any
module, run with ``[controller] kind = "package.module:ClassName"`` or ``"path/to/file.py:ClassName"``
(see :func:`controllers.resolve` and the README).
"""

from __future__ import annotations

import warnings
from abc import ABC, abstractmethod
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar, NamedTuple

import numpy as np

from snake_mj.params import ChannelParams, GaitParams, RobotParams


class ControllerWarning(UserWarning):
    """A controller setting that is legal but likely to misbehave (e.g. sampled-data instability)."""


@dataclass(frozen=True)
class Reference:
    """The task's reference at one instant (book §1.6: θ_ref, v_ref; constant in the book's snake
    scenarios, time-varying for tasks that change heading).

    Attributes:
        heading: θ_ref (rad); heading_dot: θ̇_ref (rad/s); heading_ddot: θ̈_ref (rad/s²).
        speed: v_ref (m/s); speed_dot: v̇_ref (m/s²).
    """

    heading: float
    heading_dot: float = 0.0
    heading_ddot: float = 0.0
    speed: float = 0.0
    speed_dot: float = 0.0


class Measurement(NamedTuple):
    """What a controller may see at time t (s), book order (immutable; a NamedTuple because it is
    built every control step: 0.5 µs instead of a frozen dataclass's 2.2 µs).

    Attributes:
        t: time (s).
        theta, theta_dot: link angles (rad) and rates (rad/s).
        p, p_dot: CM position (m) and velocity (m/s).
        tau_applied: the torque applied during the last period after the actuator's saturation
            (N m, zeros at t = 0): what a real controller knows it sent (time-delay control).
        reference: the task's reference at t.
    """

    t: float
    theta: np.ndarray
    theta_dot: np.ndarray
    p: np.ndarray
    p_dot: np.ndarray
    tau_applied: np.ndarray | None = None
    reference: Reference | None = None


class ReferenceVector:
    """A :class:`Reference` as the compiled steps take it, [θ_ref, θ̇_ref, v_ref, v̇_ref, θ̈_ref],
    refilled only when the task hands over another one (a Reference is immutable)."""

    def __init__(self) -> None:
        self.array = np.zeros(5)
        self._last: Reference | None = None

    def fill(self, r: Reference) -> np.ndarray:
        """The array of ``r`` (the same array every call)."""
        if r is not self._last:
            a = self.array
            a[0], a[1], a[2], a[3], a[4] = r.heading, r.heading_dot, r.speed, r.speed_dot, r.heading_ddot
            self._last = r
        return self.array


@dataclass
class ControlOutput:
    """Torque command τ (N m, book order) and the declared signals' values this period."""

    tau: np.ndarray
    signals: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Signal:
    """A logged signal: name (the time-series key), unit, label, and how it is summarized.

    Attributes:
        name: key in ``timeseries.npz`` and in the rerun plots.
        unit: SI unit ("rad", "m/s", "N m", "-", ...).
        label: axis label (book symbol).
        plot: draw it as a time plot (vectors are drawn as their norm).
        figure: figure file stem ("" = the name).
        summary: metrics to report: "final", "max" (e.g. switching and adaptive gains), "min"
            (e.g. TDE margins), "min_abs", "rms"; a vector signal is summarized by its norm.
        logy: logarithmic y axis.
    """

    name: str
    unit: str
    label: str
    plot: bool = False
    figure: str = ""
    summary: tuple[str, ...] = ()
    logy: bool = False

    def as_dict(self) -> dict[str, Any]:
        return {"unit": self.unit, "label": self.label, "plot": self.plot, "figure": self.figure or self.name,
                "summary": list(self.summary), "logy": self.logy}


@dataclass(frozen=True)
class ControlContext:
    """What a controller is told about the task at construction (never the plant's truth).

    Attributes:
        robot: link count, mass, length, inertia, offset option (the nominal robot).
        gait: serpenoid amplitude and phase lag.
        control_dt: control period Te (s).
        channel: nominal channel parameters (channel controllers only).
        kernels: implementation of the nominal-model terms, ``"numba"`` or ``"numpy"``
            (:func:`snake_mj.analytic.kernels.kernels`).
        model: the nominal parameters of a robot that is not a snake (robot and gait are then
            None): :class:`snake_mj.robots.double_pendulum.PendulumParams`,
            :class:`snake_mj.robots.wmr.WMRParams`.
    """

    robot: RobotParams | None
    gait: GaitParams | None
    control_dt: float
    channel: ChannelParams | None = None
    kernels: str = "numpy"
    model: Any = None


@dataclass
class Compensator:
    """Double-integrator compensator states λ, λ̇, φ0, φ̇0 (book eqs. 1.30), exactly integrated
    over one period with the input held: x += ẋ Te + ½ u Te², ẋ += u Te."""

    lam: float = 0.0
    lam_dot: float = 0.0
    phi0: float = 0.0
    phi0_dot: float = 0.0

    def advance(self, u_lam: float, u_phi0: float, dt: float) -> None:
        self.lam += self.lam_dot * dt + 0.5 * u_lam * dt * dt
        self.lam_dot += u_lam * dt
        self.phi0 += self.phi0_dot * dt + 0.5 * u_phi0 * dt * dt
        self.phi0_dot += u_phi0 * dt


class Controller(ABC):
    """Base class. Subclasses set ``kind``, ``Params``, ``signals`` and implement ``reset``/``step``."""

    kind: ClassVar[str]
    Params: ClassVar[type]
    signals: ClassVar[tuple[Signal, ...]] = ()
    robot_kinds: ClassVar[tuple[str, ...]] = ("planar",)
    kernel_family: ClassVar[str] = ""
    """Controllers that call the same compiled kernels name the same family ("": none shared);
    ``snake-mj compile`` warms one family in one process (:mod:`snake_mj.precompile`)."""

    def __init__(self, ctx: ControlContext, params: Any | None = None) -> None:
        self.ctx = ctx
        self.params = params if params is not None else self.Params()
        self.reset()

    @classmethod
    def param_defaults(cls) -> dict[str, Any]:
        """The scenario keys this controller accepts, with their defaults."""
        p = cls.Params()
        return {f.name: getattr(p, f.name) for f in fields(p)}

    @abstractmethod
    def reset(self) -> None:
        """Return every internal state to its initial value (start of a run)."""

    @abstractmethod
    def step(self, meas: Measurement) -> ControlOutput:
        """Compute τ for the coming period from the measurement; advance internal states."""


def require(name: str, ok: bool, value: Any, rule: str) -> None:
    """Raise ValueError naming the scenario key ``controller.<name>`` when ``ok`` is false (for the
    ``__post_init__`` of a controller's Params; the builder turns it into a scenario error)."""
    if not ok:
        raise ValueError(f"controller.{name} = {value!r}: {rule}")


def require_signs(params: Any, positive: tuple[str, ...] = (), nonnegative: tuple[str, ...] = ()) -> None:
    """:func:`require` each named field of ``params`` > 0 (``positive``: gains the error dynamics
    need positive, a Hurwitz polynomial) or >= 0 (``nonnegative``: rates, nominal coefficients)."""
    for name in positive:
        v = getattr(params, name)
        require(name, v > 0, v, "must be > 0")
    for name in nonnegative:
        v = getattr(params, name)
        require(name, v >= 0, v, "must be >= 0")


F2_FORMS = ("manifold", "state")
"""How f2 = v̇_t (book eq. 1.37) is evaluated: on the VHC manifold or from the state."""


def warn(msg: str) -> None:
    warnings.warn(msg, ControllerWarning, stacklevel=3)


COMPENSATOR_SIGNALS = (
    Signal("lam", "rad", "λ"),
    Signal("lam_dot", "rad/s", "λ̇ [rad/s]", plot=True, figure="gait_frequency"),
    Signal("phi0", "rad", "φ0 [rad]", plot=True, figure="offset"),
    Signal("phi0_dot", "rad/s", "φ̇0"),
    Signal("u_lam", "rad/s²", "u_λ"),
    Signal("u_phi0", "rad/s²", "u_φ0"),
    Signal("h", "rad", "‖h‖ [rad]", plot=True, figure="vhc_norm", logy=True),
    Signal("psi3", "-", "ψ3", summary=("min_abs",)),
)
"""Signals of every VHC controller (book eqs. 1.29-1.30): compensator states, inputs, VHC error."""
