"""The rigid n-link chain common to both analytic models (book eq. 1.8).

Equations of motion with general link loads (book eq. 1.8, with the loads generalized to per-link forces and moments)::

    M(θ) θ̈ = W(θ) θ̇² + l (Sθ N F_x − Cθ N F_y) + τ_e + Dᵀ τ
    p̈      = (1/(n m)) [eᵀ F_x; eᵀ F_y]
    M = J I + m l² (Sθ V Sθ + Cθ V Cθ) = J I + m l² V ∘ cos(θ_i − θ_j)
    W = m l² (Cθ V Sθ − Sθ V Cθ)      = m l² V ∘ sin(θ_j − θ_i)

F_x, F_y are per-link forces at the link CM, τ_e per-link moments about the CM.
All functions are vectorized over links (no Python loop over links).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dposv as _dposv

from snake_mj.analytic.operators import Operators, operators
from snake_mj.params import RobotParams
from snake_mj.state import BookState

CosSin = tuple[np.ndarray, np.ndarray]


def solve_spd(M: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve M x = b for the symmetric positive definite M (LAPACK dposv: Cholesky).

    About 4× faster than ``np.linalg.solve`` for the small matrices of the hot path; falls
    back to LU if M is not numerically positive definite.
    """
    _, x, info = _dposv(M, b)
    if info != 0:
        return np.linalg.solve(M, b)
    return x


class ChainModel:
    """Rigid-chain kinematics and dynamics for a :class:`RobotParams` robot.

    Args:
        robot: link count, mass, half length l, inertia J and offset option.
    """

    def __init__(self, robot: RobotParams) -> None:
        self.robot = robot
        self.n = robot.n
        self.m = robot.mass
        self.l = robot.half_length
        self.J = robot.inertia
        self.ops: Operators = operators(robot.n, robot.offset)
        self._ml2V = self.m * self.l**2 * self.ops.V
        self._JI = self.J * np.eye(self.n)
        self._Dt = np.ascontiguousarray(self.ops.D.T)
        self._inv_nm = 1.0 / (self.n * self.m)

    # ----------------------------------------------------------------- state layout
    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Views (θ, p, θ̇, ṗ) into a flat state vector."""
        n = self.n
        a, b, c, d = BookState.slices(n)
        return x[a], x[b], x[c], x[d]

    # ----------------------------------------------------------------- kinematics
    def link_positions(self, theta: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Link CM positions X = −l Nᵀ cos θ + e p_x, Y = −l Nᵀ sin θ + e p_y (book eq. 1.3)."""
        Nt = self.ops.Nt
        return -self.l * (Nt @ np.cos(theta)) + p[0], -self.l * (Nt @ np.sin(theta)) + p[1]

    def link_velocities(
        self, theta: np.ndarray, theta_dot: np.ndarray, p_dot: np.ndarray, cs: CosSin | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Ẋ = l Nᵀ Sθ θ̇ + e ṗ_x, Ẏ = −l Nᵀ Cθ θ̇ + e ṗ_y (book eq. 1.4).

        ``cs`` optionally passes (cos θ, sin θ) already computed by the caller.
        """
        c, s = cs if cs is not None else (np.cos(theta), np.sin(theta))
        Nt = self.ops.Nt
        return self.l * (Nt @ (s * theta_dot)) + p_dot[0], -self.l * (Nt @ (c * theta_dot)) + p_dot[1]

    def cm_from_head(
        self, theta: np.ndarray, theta_dot: np.ndarray, head_pos: np.ndarray, head_vel: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Invert the kinematics: p, ṗ from the head-link CM position and velocity."""
        Nt_n = self.ops.Nt[-1]
        p = np.array(
            [head_pos[0] + self.l * Nt_n @ np.cos(theta), head_pos[1] + self.l * Nt_n @ np.sin(theta)]
        )
        p_dot = np.array(
            [
                head_vel[0] - self.l * Nt_n @ (np.sin(theta) * theta_dot),
                head_vel[1] + self.l * Nt_n @ (np.cos(theta) * theta_dot),
            ]
        )
        return p, p_dot

    # ----------------------------------------------------------------- dynamics
    def mass_matrix(self, theta: np.ndarray) -> np.ndarray:
        """M(θ) = J I + m l² (Sθ V Sθ + Cθ V Cθ) (book eq. 1.8)."""
        c, s = np.cos(theta), np.sin(theta)
        return self._JI + self._ml2V * (np.outer(c, c) + np.outer(s, s))

    def mw(self, theta: np.ndarray, cs: CosSin | None = None) -> tuple[np.ndarray, np.ndarray]:
        """M(θ) and W(θ) from one evaluation of the trigonometric products."""
        c, s = cs if cs is not None else (np.cos(theta), np.sin(theta))
        d = theta[:, None] - theta[None, :]
        return self._JI + self._ml2V * np.cos(d), self._ml2V * np.sin(-d)

    def generalized_load(
        self, theta: np.ndarray, Fx: np.ndarray, Fy: np.ndarray, cs: CosSin | None = None
    ) -> np.ndarray:
        """l SCθᵀ F = l (Sθ N F_x − Cθ N F_y): link CM forces mapped to the θ equation."""
        c, s = cs if cs is not None else (np.cos(theta), np.sin(theta))
        N = self.ops.N
        return self.l * (s * (N @ Fx) - c * (N @ Fy))

    def accelerations(
        self,
        theta: np.ndarray,
        theta_dot: np.ndarray,
        Fx: np.ndarray,
        Fy: np.ndarray,
        tau_e: np.ndarray | float,
        tau: np.ndarray,
        cs: CosSin | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """θ̈ and p̈ of book eq. 1.8 with general link loads (forces at CM, moments τ_e)."""
        M, W = self.mw(theta, cs)
        rhs = W @ (theta_dot * theta_dot) + self.generalized_load(theta, Fx, Fy, cs) + tau_e + self._Dt @ tau
        theta_ddot = solve_spd(M, rhs)
        p_ddot = np.array((Fx.sum(), Fy.sum())) * self._inv_nm
        return theta_ddot, p_ddot

    # ----------------------------------------------------------------- energy
    def kinetic_energy(self, theta: np.ndarray, theta_dot: np.ndarray, p_dot: np.ndarray) -> float:
        """T = ½ m (|Ẋ|² + |Ẏ|²) + ½ J |θ̇|² (book §1.2)."""
        Xd, Yd = self.link_velocities(theta, theta_dot, p_dot)
        return 0.5 * self.m * float(Xd @ Xd + Yd @ Yd) + 0.5 * self.J * float(theta_dot @ theta_dot)
