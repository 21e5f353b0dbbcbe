"""The controller base class: what a controller declares and what it is told at construction.

The values passed each period (:class:`~snake_mj.protocol.Measurement`,
:class:`~snake_mj.protocol.Reference`, :class:`~snake_mj.protocol.ControlOutput`,
:class:`~snake_mj.protocol.Signal`) are defined in :mod:`snake_mj.protocol` and re-exported
here. A controller sees only the :class:`Measurement` (time, the measured state, the torque it
knows was applied during the last period after the actuator's saturation, and the task's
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

What ``snake-mj tune`` may change (:mod:`snake_mj.experiments.search_space`, :mod:`snake_mj.experiments.tune`), declared
by the controller too:

- ``tunable``: ``{key: Tunable(lo, hi, log)}`` of the ``Params`` keys a tuner may set;
  ``Tunable()`` is a positive gain between its scenario value ÷ 10 and × 10 on a log scale
  (``search_space.gains("KP", "KD")`` declares several); empty: not tunable;
- ``stability_bounds(ctx, values)``: ``{key: Bound(lo, hi, why)}`` from the law's stability
  conditions (TDC's (3.9), the sampled-data bound k·Te·λmax < 2); they tighten the default bounds;
- ``derived_gains(values, tuned)``: keys that follow from the tuned ones (C5's Γ from K_P, K_D);
- ``stability_violations()``: the conditions the built controller's gains break, checked before
  a tuning run (a trial that breaks one is a recorded failure, not run);
- ``stability_metrics``: the run metrics that report the law's margins during the run.

A user's controller declares its own the same way, e.g.
``tunable = {"kp": Tunable(), "kd": Tunable(0.1, 5.0), "alpha": Tunable(0.0, 1.0, log=False)}``.
"""

from __future__ import annotations

import warnings
from abc import ABC, abstractmethod
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np

from snake_mj.protocol import CompiledLaw, ControlContext, ControlOutput, Measurement, Reference, Signal
from snake_mj.tunable import Bound, Tunable


class ControllerWarning(UserWarning):
    """A controller setting that is legal but likely to misbehave (e.g. sampled-data instability)."""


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
    ``snake-mj compile`` warms one family in one process (:mod:`snake_mj.parallel.precompile`)."""
    tunable: ClassVar[dict[str, Tunable]] = {}
    """The ``Params`` keys ``snake-mj tune`` may change, with bounds and scale (module docstring)."""
    stability_metrics: ClassVar[tuple[str, ...]] = ()
    """Run metrics that report the law's stability margins (negative: a condition broken)."""
    speed_gain: ClassVar[str | None] = None
    """The ``Params`` key of K in the law's velocity loop λ̇ + K ṽ_t → 0 (None: no such loop). At a
    moving equilibrium ṽ_t = −λ̇/K: the run metrics report that speed error for the mean λ̇ measured
    (``vt_error_at_equilibrium_mps``), beside the measured ``mean_vt_error_mps``."""

    def __init__(self, ctx: ControlContext, params: Any | None = None) -> None:
        self.ctx = ctx
        self.params = params if params is not None else self.Params()
        self.reset()

    def speed_gain_value(self) -> float | None:
        """The value of :attr:`speed_gain` in these parameters (None: no velocity loop)."""
        return None if self.speed_gain is None else float(getattr(self.params, self.speed_gain))

    @classmethod
    def param_defaults(cls) -> dict[str, Any]:
        """The scenario keys this controller accepts, with their defaults."""
        p = cls.Params()
        return {f.name: getattr(p, f.name) for f in fields(p)}

    @classmethod
    def stability_bounds(cls, ctx: ControlContext, values: dict[str, Any]) -> dict[str, Bound]:
        """Bounds on single keys from the law's stability conditions, for the scenario's ``values``
        of the ``[controller]`` keys; they take precedence over the default search bounds."""
        return {}

    @classmethod
    def derived_gains(cls, values: dict[str, Any], tuned: dict[str, Any]) -> dict[str, Any]:
        """Keys that follow from the ``tuned`` ones given the scenario's ``values`` ({}: none)."""
        return {}

    def stability_violations(self) -> list[str]:
        """The stability conditions these gains break at the initial posture ([]: none)."""
        return []

    @abstractmethod
    def reset(self) -> None:
        """Return every internal state to its initial value (start of a run)."""

    @abstractmethod
    def step(self, meas: Measurement) -> ControlOutput:
        """Compute τ for the coming period from the measurement; advance internal states."""

    def compiled_law(self) -> CompiledLaw | None:
        """This controller's step as the loop's compiled blocks run it (:mod:`snake_mj.blocks`), or
        None (the default: every period runs :meth:`step` in Python). A law offers it only when
        its :meth:`step` is the compiled path of its own class, never for a subclass that may
        change what a period does."""
        return None


def bind_step(controller: Controller, owner: type, step: Any) -> None:
    """Make ``step`` (the chosen compiled or reference path) the instance's ``step``, one Python
    frame a control step instead of two, unless a subclass overrides ``owner.step`` (a user's
    controller derived from a book law keeps its own)."""
    if type(controller).step is owner.step:
        controller.step = step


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
