"""The double pendulum of book §1.4.2: what a controller may know of it.

Parameters, the analytic model and the virtual holonomic constraint (the task's reference); no
plant, no task, no MuJoCo (those are :mod:`~snake_mj.robots.double_pendulum.plant`,
:mod:`~snake_mj.robots.double_pendulum.task` and :mod:`~snake_mj.robots.double_pendulum.mujoco`).

Convention (derived here, and matched by the MJCF of :mod:`snake_mj.robots.double_pendulum.mujoco`):
two massless links of length l in a vertical plane, a point mass m at the tip of each; θ1, θ2
are the *absolute* angles of links 1 and 2 from the upward vertical (θ = 0: pointing up, θ = π:
hanging). Tip positions (horizontal x, height z)::

    x1 = l sin θ1,            z1 = l cos θ1
    x2 = x1 + l sin θ2,       z2 = z1 + l cos θ2

so that T = ½ m l² (2 θ̇1² + 2 cos(θ1 − θ2) θ̇1 θ̇2 + θ̇2²) and V = m g l (2 cos θ1 + cos θ2).
Lagrange's equations give M(q) q̈ + C(q, q̇) q̇ + G(q) = B τ (book eq. 1.22 with m = l = 1)::

    M = m l² [[2, cos(θ1 − θ2)], [cos(θ1 − θ2), 1]]
    C q̇ = m l² [ sin(θ1 − θ2) θ̇2²,  −sin(θ1 − θ2) θ̇1² ]
    G = ∂V/∂q = −m g l [2 sin θ1, sin θ2]
    B = [1, 0]ᵀ   (one motor between the ground and link 1; the elbow is passive)

The sign of C: the book's print of (1.22) has +sin(θ1 − θ2) θ̇1 in the second row; that sign
breaks the power balance dE/dt = τ θ̇1 at zero input (``tests/test_double_pendulum.py`` checks
both), the minus sign above conserves energy. θ2 = π (hanging) is the stable equilibrium of
the passive link, as the book says after Fig. 1.5.

Units:

| field | symbol | unit | book |
|---|---|---|---|
| ``PendulumParams.mass`` | m | kg (each tip mass) | 1 |
| ``PendulumParams.length`` | l | m (each link) | 1 |
| ``PendulumParams.gravity`` | g | m/s² | 9.81 |
| ``PendulumParams.torque_limit`` | | N m | none (∞) |

The robot state is carried in :class:`snake_mj.state.BookState` with ``theta = (θ1, θ2)``,
``theta_dot``, and ``p``, ``p_dot`` the centre of mass of the two tip masses (m, m/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from snake_mj.checks import positive
from snake_mj.errors import ParameterError
from snake_mj.state import BookState


@dataclass(frozen=True)
class PendulumParams:
    """Double pendulum parameters (module docstring's table); validated on construction."""

    mass: float = 1.0
    length: float = 1.0
    gravity: float = 9.81
    torque_limit: float = math.inf

    def __post_init__(self) -> None:
        positive("robot", "mass_kg", self.mass)
        positive("robot", "link_length_m", self.length)
        positive("robot", "torque_limit_nm", self.torque_limit, allow_inf=True)  # inf: none
        if not (self.gravity >= 0) or not math.isfinite(self.gravity):
            raise ParameterError("robot.gravity_mps2", self.gravity, "must be a finite number >= 0")


class DoublePendulumModel:
    """The double pendulum's dynamics (module docstring), flat state x = [θ1, θ2, θ̇1, θ̇2]."""

    B = np.array([1.0, 0.0])

    def __init__(self, params: PendulumParams) -> None:
        self.params = params
        self._ml2 = params.mass * params.length**2
        self._mgl = params.mass * params.gravity * params.length

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) (kg m²)."""
        c = math.cos(q[0] - q[1])
        return self._ml2 * np.array([[2.0, c], [c, 1.0]])

    def coriolis(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """C(q, q̇) q̇ (N m), with the energy-conserving sign (module docstring)."""
        s = math.sin(q[0] - q[1])
        return self._ml2 * np.array([s * qd[1] ** 2, -s * qd[0] ** 2])

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """G(q) = ∂V/∂q (N m)."""
        return -self._mgl * np.array([2.0 * math.sin(q[0]), math.sin(q[1])])

    def acceleration(self, q: np.ndarray, qd: np.ndarray, tau: float) -> np.ndarray:
        """q̈ = M⁻¹ (B τ − C q̇ − G)."""
        return np.linalg.solve(self.mass_matrix(q), self.B * tau - self.coriolis(q, qd) - self.gravity(q))

    def rhs(self, x: np.ndarray, tau: float) -> np.ndarray:
        """ẋ of the flat state with the shoulder torque ``tau`` held."""
        return np.concatenate([x[2:], self.acceleration(x[:2], x[2:], tau)])

    def energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """T + V (J); dE/dt = τ θ̇1 (the motor's power) along every solution."""
        T = 0.5 * float(qd @ self.mass_matrix(q) @ qd)
        V = self._mgl * (2.0 * math.cos(q[0]) + math.cos(q[1]))
        return T + V

    def tips(self, q: np.ndarray) -> np.ndarray:
        """Tip positions [[x1, z1], [x2, z2]] (m) for q of shape (2,) or (2, T) (then (2, 2, T))."""
        l = self.params.length
        s, c = np.sin(q), np.cos(q)
        p1 = np.array([l * s[0], l * c[0]])
        return np.array([p1, p1 + np.array([l * s[1], l * c[1]])])

    def cm(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Centre of mass of the two tip masses and its velocity (m, m/s), in the (x, z) plane."""
        l = self.params.length
        s, c = np.sin(q), np.cos(q)
        p = 0.5 * l * np.array([2 * s[0] + s[1], 2 * c[0] + c[1]])
        pd = 0.5 * l * np.array([2 * c[0] * qd[0] + c[1] * qd[1], -2 * s[0] * qd[0] - s[1] * qd[1]])
        return p, pd

    def state(self, q: np.ndarray, qd: np.ndarray) -> BookState:
        """The :class:`BookState` of (q, q̇)."""
        p, pd = self.cm(q, qd)
        return BookState(q, p, qd, pd)


# ----------------------------------------------------------------------------- the reference
@dataclass(frozen=True)
class VHCReference:
    """The virtual holonomic constraint θ1 = φ(θ2) = A sin(2 θ2) (book eq. 1.23: A = 1/4).

    Attributes:
        amplitude: A (rad).
    """

    amplitude: float = 0.25

    def phi(self, th2: float) -> tuple[float, float, float]:
        """(φ, φ', φ'') at θ2."""
        a = self.amplitude
        return a * math.sin(2 * th2), 2 * a * math.cos(2 * th2), -4 * a * math.sin(2 * th2)


__all__ = ["DoublePendulumModel", "PendulumParams", "VHCReference"]
