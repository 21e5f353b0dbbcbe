"""The book's state (θ, p, θ̇, ṗ) and its flat-vector layout.

Layout of the flat state used by the analytic integrators (length 2n + 4)::

    x = [θ_1 … θ_n, p_x, p_y, θ̇_1 … θ̇_n, ṗ_x, ṗ_y]

θ are absolute link angles (rad, counter-clockwise from the global X axis, link n = head),
p is the robot's centre of mass (m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


# The flat layout's offsets, named once for numpy and compiled code alike (the kernels call these
# same functions: snake_mj.analytic._layout makes them callable from numba).
def p_index(n: int) -> int:
    """Where p = (p_x, p_y) starts in the flat state of n links."""
    return n


def theta_dot_index(n: int) -> int:
    """Where θ̇_1 … θ̇_n start in the flat state of n links."""
    return n + 2


def p_dot_index(n: int) -> int:
    """Where ṗ = (ṗ_x, ṗ_y) starts in the flat state of n links."""
    return 2 * n + 2


def state_length(n: int) -> int:
    """The length of the flat state of n links, 2n + 4."""
    return 2 * n + 4


@dataclass(frozen=True)
class BookState:
    """Snake state in book coordinates. Arrays are copies owned by the instance."""

    theta: np.ndarray
    p: np.ndarray
    theta_dot: np.ndarray
    p_dot: np.ndarray

    def __post_init__(self) -> None:
        for name in ("theta", "p", "theta_dot", "p_dot"):
            object.__setattr__(self, name, np.array(getattr(self, name), dtype=float, copy=True))
        n = self.theta.shape[0]
        if self.theta.shape != (n,) or self.theta_dot.shape != (n,):
            raise ValueError(f"theta and theta_dot must both have shape (n,), got "
                             f"{self.theta.shape} and {self.theta_dot.shape}")
        if self.p.shape != (2,) or self.p_dot.shape != (2,):
            raise ValueError(f"p and p_dot must have shape (2,), got {self.p.shape}, {self.p_dot.shape}")

    @property
    def n(self) -> int:
        """Number of links."""
        return int(self.theta.shape[0])

    def to_vector(self) -> np.ndarray:
        """The flat state vector (see the module docstring)."""
        return np.concatenate([self.theta, self.p, self.theta_dot, self.p_dot])

    @classmethod
    def from_vector(cls, x: np.ndarray) -> BookState:
        """Inverse of :meth:`to_vector`."""
        x = np.asarray(x, dtype=float)
        n = (x.shape[0] - 4) // 2
        if x.shape != (state_length(n),) or n < 2:
            raise ValueError(f"state vector must have length 2n+4 with n >= 2, got {x.shape}")
        a, b, c, d = cls.slices(n)
        return cls(x[a], x[b], x[c], x[d])

    @classmethod
    def trusted(cls, theta: np.ndarray, p: np.ndarray, theta_dot: np.ndarray, p_dot: np.ndarray) -> BookState:
        """Around arrays of the right shapes that nobody modifies afterwards (no copies, no checks:
        the plants' hot path, where the constructor's copies would be paid every step)."""
        s = object.__new__(cls)
        # the instance dict directly: what four object.__setattr__ calls would fill, in one call
        s.__dict__.update(theta=theta, p=p, theta_dot=theta_dot, p_dot=p_dot)
        return s

    @staticmethod
    def slices(n: int) -> tuple[slice, slice, slice, slice]:
        """The slices of θ, p, θ̇, ṗ in the flat vector: a plant that builds a state every step keeps
        them and hands out ``trusted(x[a], x[b], x[c], x[d])``, views into the vector."""
        p, td, pd = p_index(n), theta_dot_index(n), p_dot_index(n)
        return slice(0, p), slice(p, p + 2), slice(td, td + n), slice(pd, pd + 2)

    @classmethod
    def straight(cls, n: int, heading: float = 0.0, p: tuple[float, float] = (0.0, 0.0)) -> BookState:
        """All links along ``heading`` at rest with the CM at ``p``."""
        return cls(np.full(n, heading), np.array(p, float), np.zeros(n), np.zeros(2))


__all__ = ["BookState", "p_dot_index", "p_index", "state_length", "theta_dot_index"]
