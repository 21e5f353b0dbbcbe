"""Constant matrices of the planar snake model (book §1.2; Liljebäck et al.)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from snake_mj.errors import ParameterError


@dataclass(frozen=True)
class Operators:
    """A, D, e, E, N (Liljebäck's K), V, H, the offset vector b and Nᵀ for n links.

    Attributes:
        A: (n−1)×n sum of neighbours.
        D: (n−1)×n difference of neighbours, φ = D θ.
        e: ones(n).
        E: 2n×2 block matrix [[e, 0], [0, e]].
        N: Aᵀ (D Dᵀ)⁻¹ D (n×n), so that X = −l Nᵀ cos θ + e p_x.
        V: Aᵀ (D Dᵀ)⁻¹ A (n×n).
        H: n×(n−1), θ = H φ + e θ_n, D H = I.
        b: offset vector (n−1): neck only [0 … 0 1] (eq. 1.29) or all ones (eq. 1.27).
    """

    n: int
    A: np.ndarray
    D: np.ndarray
    e: np.ndarray
    E: np.ndarray
    N: np.ndarray
    V: np.ndarray
    H: np.ndarray
    b: np.ndarray
    Nt: np.ndarray


@lru_cache(maxsize=64)
def operators(n: int, offset: str = "neck") -> Operators:
    """Build (and cache) the operators for an n-link snake.

    Raises:
        ParameterError: n < 2 or an unknown offset option.
    """
    if not isinstance(n, int) or n < 2:
        raise ParameterError("robot.n", n, "a snake needs an integer n >= 2 links")
    A = np.zeros((n - 1, n))
    D = np.zeros((n - 1, n))
    idx = np.arange(n - 1)
    A[idx, idx] = A[idx, idx + 1] = 1.0
    D[idx, idx] = 1.0
    D[idx, idx + 1] = -1.0
    e = np.ones(n)
    E = np.zeros((2 * n, 2))
    E[:n, 0] = 1.0
    E[n:, 1] = 1.0
    DDt_inv = np.linalg.inv(D @ D.T)
    N = A.T @ DDt_inv @ D
    V = A.T @ DDt_inv @ A
    H = np.triu(np.ones((n, n - 1)))
    H[n - 1, :] = 0.0
    if offset == "neck":
        b = np.zeros(n - 1)
        b[-1] = 1.0
    elif offset == "all":
        b = np.ones(n - 1)
    else:
        raise ParameterError("robot.offset", offset, "must be 'neck' or 'all'")
    for arr in (A, D, e, E, N, V, H, b):
        arr.setflags(write=False)
    Nt = np.ascontiguousarray(N.T)
    Nt.setflags(write=False)
    return Operators(n=n, A=A, D=D, e=e, E=E, N=N, V=V, H=H, b=b, Nt=Nt)

