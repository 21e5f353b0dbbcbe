"""The differential-drive wheeled mobile robot of book §5.2: what a controller may know of it.

Parameters, the kinematic model, the input saturation through the wheels, the reference
trajectories and the posture error; no plant, no task, no MuJoCo (those are
:mod:`~snake_mj.robots.wmr.plant`, :mod:`~snake_mj.robots.wmr.task` and
:mod:`~snake_mj.robots.wmr.mujoco`).

Kinematics (book eq. 5.3), q = (x, y, θ) of the wheel-axle centre, which the book takes as the
CM: ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω. The inputs (v, ω) reach the wheels as
ω_R = (v + ω B/2)/r, ω_L = (v − ω B/2)/r (book §5.2.1, B the track); each wheel's speed may be
limited to ±``max_wheel_speed`` (default none: the book's robot has no limit, and its law asks
for 142 rad/s at t = 0 from F(0) = (0.1, 0.2) on the cubic reference, and spikes of several
hundred rad/s whenever F1 nears the band ±ε; a limit is applied identically on both engines:
when a wheel saturates, the applied (v, ω) are the ones its clipped speeds give).
:func:`unicycle_step` integrates (5.3) exactly over a period with (v, ω) held (an arc of radius
v/ω); the analytic plant steps it.

The book gives no dimensions; this robot is a typical small one:

| field | symbol | unit | value |
|---|---|---|---|
| ``WMRParams.wheel_radius`` | r | m | 0.03 |
| ``WMRParams.track`` | B | m | 0.15 |
| ``WMRParams.mass`` | | kg (chassis 0.9 + wheels 2 × 0.05) | 1.0 |
| ``WMRParams.max_wheel_speed`` | | rad/s | ∞ (none, as the book's kinematic robot) |
| ``WMRParams.wheel_kv`` | k_v | N m s/rad (MuJoCo velocity servo) | 0.05 |
| ``WMRParams.wheel_torque_limit`` | | N m (MuJoCo motor torque) | 0.2 |
| ``WMRParams.wheel_friction`` | μ | 1 (MuJoCo wheel-floor) | 1.0 |

The state is carried in :class:`snake_mj.state.BookState` with ``theta = (θ,)``, ``p = (x, y)``
(m), ``theta_dot = (θ̇,)``, ``p_dot = (ẋ, ẏ)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from snake_mj.checks import positive
from snake_mj.errors import ParameterError
from snake_mj.state import BookState


@dataclass(frozen=True)
class WMRParams:
    """Wheeled mobile robot parameters (module docstring's table); validated on construction."""

    wheel_radius: float = 0.03
    track: float = 0.15
    mass: float = 1.0
    max_wheel_speed: float = math.inf
    wheel_kv: float = 0.05
    wheel_torque_limit: float = 0.2
    wheel_friction: float = 1.0

    KEYS: ClassVar[dict[str, str]] = {
        "wheel_radius": "wheel_radius_m", "track": "track_m", "mass": "mass_kg",
        "max_wheel_speed": "max_wheel_speed_radps", "wheel_kv": "wheel_kv_nms",
        "wheel_torque_limit": "wheel_torque_limit_nm", "wheel_friction": "wheel_friction"}
    """Field → key of the scenario's ``[robot]``."""

    def __post_init__(self) -> None:
        for name, key in self.KEYS.items():
            positive("robot", key, getattr(self, name), allow_inf=name == "max_wheel_speed")  # inf: no limit
        if self.mass <= 0.1:
            raise ParameterError("robot.mass_kg", self.mass, "must exceed the two 0.05 kg wheels")


def wheel_speeds(params: WMRParams, v: float, w: float) -> tuple[float, float]:
    """(ω_R, ω_L) (rad/s) of the inputs v (m/s), ω (rad/s) (book §5.2.1)."""
    half = 0.5 * w * params.track
    return (v + half) / params.wheel_radius, (v - half) / params.wheel_radius


def saturate_inputs(params: WMRParams, u: np.ndarray) -> np.ndarray:
    """(v, ω) as the wheels can give them: unchanged when no wheel exceeds ``max_wheel_speed``,
    else the (v, ω) of the clipped wheel speeds (a new array)."""
    u = np.asarray(u, dtype=float)
    if u.shape != (2,):
        raise ValueError(f"the input (v, ω) must have shape (2,), got {u.shape}")
    wr, wl = wheel_speeds(params, float(u[0]), float(u[1]))
    lim = params.max_wheel_speed
    if abs(wr) <= lim and abs(wl) <= lim:
        return u.copy()
    wr, wl = min(max(wr, -lim), lim), min(max(wl, -lim), lim)
    r = params.wheel_radius
    return np.array([0.5 * r * (wr + wl), r * (wr - wl) / params.track])


def unicycle_step(x: np.ndarray, v: float, w: float, dt: float) -> np.ndarray:
    """Exact solution of (5.3) over dt with (v, ω) held: x = (x, y, θ)."""
    th = x[2]
    if abs(w * dt) < 1e-9:  # straight (the arc formula's limit; error O((ω dt)²) ≈ 1e-18)
        return np.array([x[0] + v * dt * math.cos(th + 0.5 * w * dt), x[1] + v * dt * math.sin(th + 0.5 * w * dt),
                         th + w * dt])
    th1 = th + w * dt
    R = v / w
    return np.array([x[0] + R * (math.sin(th1) - math.sin(th)), x[1] - R * (math.cos(th1) - math.cos(th)), th1])


# ----------------------------------------------------------------------------- references
@dataclass(frozen=True)
class PoseReference:
    """The reference posture and inputs at one instant (book eq. 5.5, 5.7).

    Attributes:
        x, y: reference position (m); theta: reference heading atan2(ẏ_r, ẋ_r) (rad).
        v: v_r = ‖(ẋ_r, ẏ_r)‖ (m/s); omega: ω_r = (ẋ_r ÿ_r − ẏ_r ẍ_r)/v_r² (rad/s).
    """

    x: float
    y: float
    theta: float
    v: float
    omega: float


def _circle(t: float) -> tuple[float, float, float, float, float, float]:
    w = 0.4  # book §5.2.6: x_r = sin 0.4t, y_r = cos 0.4t
    s, c = math.sin(w * t), math.cos(w * t)
    return s, c, w * c, -w * s, -w * w * s, -w * w * c


def _cubic(t: float) -> tuple[float, float, float, float, float, float]:
    # book §5.2.6: x_r = 0.15t − 0.01125t² + 0.000375t³, y_r = 0.009t² − 0.0003t³
    return (0.15 * t - 0.01125 * t**2 + 0.000375 * t**3, 0.009 * t**2 - 0.0003 * t**3,
            0.15 - 0.0225 * t + 0.001125 * t**2, 0.018 * t - 0.0009 * t**2,
            -0.0225 + 0.00225 * t, 0.018 - 0.0018 * t)


TRAJECTORIES: dict[str, Callable[[float], tuple[float, ...]]] = {"circle": _circle, "cubic": _cubic}
"""Reference trajectories by ``reference.trajectory``: t → (x, y, ẋ, ẏ, ẍ, ÿ)."""


def pose_reference(trajectory: str, t: float) -> PoseReference:
    """The reference posture and inputs of a trajectory at t (s)."""
    x, y, xd, yd, xdd, ydd = TRAJECTORIES[trajectory](t)
    v2 = xd * xd + yd * yd
    return PoseReference(x, y, math.atan2(yd, xd), math.sqrt(v2), (xd * ydd - yd * xdd) / v2 if v2 > 0 else 0.0)


def wrap(a: float) -> float:
    """An angle in (−π, π]."""
    return math.pi - (math.pi - a) % (2 * math.pi)


def posture_error(ref: PoseReference, p: np.ndarray, theta: float) -> tuple[float, float, float]:
    """(e_x, e_y, e_θ): the posture error in the body frame (book eq. 5.6), e_θ wrapped."""
    c, s = math.cos(theta), math.sin(theta)
    dx, dy = ref.x - p[0], ref.y - p[1]
    return c * dx + s * dy, -s * dx + c * dy, wrap(ref.theta - theta)


def initial_pose(ref: PoseReference, ex: float, ey: float, etheta: float) -> BookState:
    """The robot at rest whose posture error from ``ref`` is (e_x, e_y, e_θ) (inverse of 5.6)."""
    th = ref.theta - etheta
    c, s = math.cos(th), math.sin(th)
    p = np.array([ref.x - (c * ex - s * ey), ref.y - (s * ex + c * ey)])
    return BookState(np.array([th]), p, np.zeros(1), np.zeros(2))


CHASSIS_HALF_M = (0.08, 0.055, 0.02)
"""Half sizes of the chassis box (m): the MJCF's body and the recording's."""


__all__ = ["CHASSIS_HALF_M", "PoseReference", "TRAJECTORIES", "WMRParams", "initial_pose", "pose_reference",
           "posture_error", "saturate_inputs", "unicycle_step", "wheel_speeds", "wrap"]
