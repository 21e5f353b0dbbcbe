"""The controller interface: explicit state, ``reset()``, one ``step`` per control period.

A controller sees only the measurement (t, θ, θ̇, p, ṗ) and its own nominal model; it never
imports MuJoCo or a plant. Each controller declares its parameters as a frozen dataclass
(``Params``), whose field names are the scenario's ``[controller]`` keys (the symbols of spec 30).
"""

from __future__ import annotations

import math
import warnings
from abc import ABC, abstractmethod
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

import numpy as np

from snake_mj.params import ChannelParams, GaitParams, RobotParams


class ControllerWarning(UserWarning):
    """A controller setting that is legal but likely to misbehave (e.g. sampled-data instability)."""


@dataclass(frozen=True)
class Measurement:
    """What a controller may see at time t (s): θ, θ̇ (rad, rad/s), p, ṗ (m, m/s), book order."""

    t: float
    theta: np.ndarray
    theta_dot: np.ndarray
    p: np.ndarray
    p_dot: np.ndarray


@dataclass
class ControlOutput:
    """Torque command τ (N m, book order) and the signals the controller wants logged."""

    tau: np.ndarray
    signals: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ControlContext:
    """Everything a controller is told about the task (never the plant's true friction).

    Attributes:
        robot: link count, mass, length, inertia, offset option (the nominal robot).
        gait: serpenoid amplitude and phase lag.
        heading_ref: θ_ref (rad).
        speed_ref: v_ref (m/s).
        control_dt: control period Te (s).
        channel: nominal channel parameters (channel controllers only).
    """

    robot: RobotParams
    gait: GaitParams
    heading_ref: float
    speed_ref: float
    control_dt: float
    channel: ChannelParams | None = None


@dataclass
class Compensator:
    """Double-integrator compensator states λ, λ̇, φ0, φ̇0 (book eqs. 1.30), exactly integrated
    over one period with the input held: x += ẋ Te + ½ u Te², ẋ += u Te (spec 30)."""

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
    """Base class. Subclasses set ``kind``, ``Params`` and implement ``reset`` and ``step``."""

    kind: ClassVar[str]
    Params: ClassVar[type]
    robot_kinds: ClassVar[tuple[str, ...]] = ("planar",)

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


def check_finite_gain(name: str, value: float) -> None:
    """Raise ValueError for a NaN or infinite gain, naming it."""
    if not math.isfinite(value):
        raise ValueError(f"controller.{name} = {value!r}: must be finite")


def warn(msg: str) -> None:
    warnings.warn(msg, ControllerWarning, stacklevel=3)
