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




PAIRWISE_BLOCK = 128
"""numpy's ``PW_BLOCKSIZE``: the longest run :func:`numpy_sum` adds without splitting it."""


@numba.njit(cache=True)
def _pairwise_leaf(a: np.ndarray, lo: int, count: int) -> float:
    """numpy's sum of a run of at most :data:`PAIRWISE_BLOCK` values (:func:`numpy_sum`)."""
    if count < 8:
        res = 0.0
        for i in range(lo, lo + count):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = lo + 8
    end = lo + count - count % 8
    while i < end:
        r0 += a[i]
        r1 += a[i + 1]
        r2 += a[i + 2]
        r3 += a[i + 3]
        r4 += a[i + 4]
        r5 += a[i + 5]
        r6 += a[i + 6]
        r7 += a[i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < lo + count:
        res += a[i]
        i += 1
    return res


@numba.njit(cache=True)
def numpy_sum(a: np.ndarray, lo: int, count: int) -> float:
    """``a[lo:lo + count].sum()`` with numpy's own order of additions (its pairwise summation of a
    contiguous float64 run, ``pairwise_sum`` in numpy's ``loops_utils.h.src``: under 8 values in
    turn from 0.0, up to :data:`PAIRWISE_BLOCK` in 8 running sums, a longer run as the sum of its
    halves, split at a multiple of 8), so that compiled code gives the bits numpy gives
    (tests/test_plant_kernels.py against ``np.sum``). numpy recurses; this walks the same tree
    with a stack of its own, since numba's on-disk cache of a self-recursive function crashes
    when it is loaded (a segmentation fault at the first call, measured)."""
    if count <= PAIRWISE_BLOCK:
        return _pairwise_leaf(a, lo, count)
    # frames: [lo, count, the left half's sum known]; left: that sum
    f_lo, f_n, f_left_done = np.empty(64, np.int64), np.empty(64, np.int64), np.zeros(64, np.bool_)
    f_left = np.empty(64)
    sp = 1
    f_lo[0], f_n[0], f_left_done[0] = lo, count, False
    value = 0.0
    while sp:
        top = sp - 1
        c = f_n[top]
        if c <= PAIRWISE_BLOCK:  # a leaf: its sum goes up
            value = _pairwise_leaf(a, f_lo[top], c)
            sp -= 1
            while sp:  # deliver ``value`` to the frames above
                top = sp - 1
                if f_left_done[top]:
                    value = f_left[top] + value
                    sp -= 1
                    continue
                f_left[top], f_left_done[top] = value, True
                half = f_n[top] // 2
                half -= half % 8
                f_lo[sp], f_n[sp], f_left_done[sp] = f_lo[top] + half, f_n[top] - half, False  # the right half
                sp += 1
                break
            continue
        half = c // 2
        half -= half % 8
        f_lo[sp], f_n[sp], f_left_done[sp] = f_lo[top], half, False  # the left half first
        sp += 1
    return value
