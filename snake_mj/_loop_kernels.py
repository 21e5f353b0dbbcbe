"""Small compiled helpers of the control loop (numba, on-disk cache): the per-step totals and the
non-finite torque check of :func:`snake_mj.runner.run_loop`.

They replace a handful of numpy calls on 10-element arrays per control step, whose cost is call
overhead, not arithmetic.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def step_totals(applied: np.ndarray, tau_cmd: np.ndarray, theta_dot: np.ndarray,
                limit: float) -> tuple[float, int, int, float]:
    """Per-step bookkeeping of the loop: (|τ·φ̇| with φ̇ = D θ̇, any joint over the limit, how
    many, ‖τ_applied‖)."""
    power = 0.0
    norm2 = 0.0
    over = 0
    for i in range(applied.shape[0]):
        power += applied[i] * (theta_dot[i] - theta_dot[i + 1])
        norm2 += applied[i] * applied[i]
        if abs(tau_cmd[i]) > limit:
            over += 1
    return abs(power), int(over > 0), over, math.sqrt(norm2)


@numba.njit(cache=True)
def step_totals_mapped(applied: np.ndarray, tau_cmd: np.ndarray, theta_dot: np.ndarray,
                       rate_map: np.ndarray) -> tuple[float, int, int, float]:
    """:func:`step_totals` for a robot whose inputs work on ``rate_map @ θ̇`` (a plant's
    ``power_map``; NaN entries make the power NaN); an input is saturated when the plant
    changed it."""
    power = 0.0
    norm2 = 0.0
    over = 0
    for i in range(applied.shape[0]):
        rate = 0.0
        for j in range(theta_dot.shape[0]):
            rate += rate_map[i, j] * theta_dot[j]
        power += applied[i] * rate
        norm2 += applied[i] * applied[i]
        if applied[i] != tau_cmd[i]:
            over += 1
    return abs(power), int(over > 0), over, math.sqrt(norm2)


@numba.njit(cache=True)
def first_nonfinite(a: np.ndarray) -> int:
    """Index of the first non-finite entry of a 1-d array, −1 when all are finite."""
    for i in range(a.shape[0]):
        if not math.isfinite(a[i]):
            return i
    return -1
