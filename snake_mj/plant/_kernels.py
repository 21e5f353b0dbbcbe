"""Small compiled helpers every plant uses (numba, on-disk cache): the saturation and the check of
a flat book state. The snake's own (its book-state read, contact sums and the analytic period)
are :mod:`snake_mj.robots.snake.plant._kernels`.

They replace a handful of numpy calls on 10-element arrays per control step, whose cost is call
overhead, not arithmetic. Results go into arrays the caller allocates: a compiled call that
returns an array pays for boxing it, more than the allocation in Python.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from snake_mj.analytic._layout import p_dot_index, theta_dot_index


@numba.njit(cache=True)
def state_status(x: np.ndarray, n: int, max_rate: float, max_speed: float) -> tuple[int, float]:
    """Check a flat book state (θ, p, θ̇, ṗ): (0, 0) when sound; (1, index) for the first
    non-finite entry; (2, max |θ̇|) over ``max_rate``; (3, |ṗ|) over ``max_speed``."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return 1, float(i)
    rate = 0.0
    td, pd = theta_dot_index(n), p_dot_index(n)
    for i in range(td, td + n):
        rate = max(rate, abs(x[i]))
    if rate > max_rate:
        return 2, rate
    speed = math.hypot(x[pd], x[pd + 1])
    if speed > max_speed:
        return 3, speed
    return 0, 0.0


@numba.njit(cache=True)
def clip(a: np.ndarray, limit: float) -> np.ndarray:
    """min(max(a, −limit), limit) elementwise (NaN stays NaN), a new array."""
    out = np.empty_like(a)
    clip_into(a, limit, out)
    return out


@numba.njit(cache=True)
def clip_into(a: np.ndarray, limit: float, out: np.ndarray) -> None:
    """out = :func:`clip` (a, limit), written into ``out``."""
    for i in range(a.shape[0]):
        v = a[i]
        out[i] = -limit if v < -limit else (limit if v > limit else v)


