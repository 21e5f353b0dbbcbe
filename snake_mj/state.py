"""The book's state (θ, p, θ̇, ṗ) and its flat-vector layout.

Layout of the flat state used by the analytic integrators (length 2n + 4)::

    x = [θ_1 … θ_n, p_x, p_y, θ̇_1 … θ̇_n, ṗ_x, ṗ_y]

θ are absolute link angles (rad, counter-clockwise from the global X axis, link n = head),
p is the robot's centre of mass (m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
        if x.shape != (2 * n + 4,) or n < 2:
            raise ValueError(f"state vector must have length 2n+4 with n >= 2, got {x.shape}")
        return cls(x[:n], x[n : n + 2], x[n + 2 : 2 * n + 2], x[2 * n + 2 :])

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
        return slice(0, n), slice(n, n + 2), slice(n + 2, 2 * n + 2), slice(2 * n + 2, 2 * n + 4)

    @classmethod
    def straight(cls, n: int, heading: float = 0.0, p: tuple[float, float] = (0.0, 0.0)) -> BookState:
        """All links along ``heading`` at rest with the CM at ``p``."""
        return cls(np.full(n, heading), np.array(p, float), np.zeros(n), np.zeros(2))
