"""The book's ch2 friction profile at a run of control periods, compiled (private; numba, on-disk cache).

A compiled block (:mod:`snake_mj.blocks`) takes the ground friction of each of its periods; the
Python loop evaluates :func:`snake_mj.schedules.ch2_polynomial` once a period, 1 µs a call, which
made a tenth of a logged period of C1 on the analytic engine. The same arithmetic compiled gives
the same bits: ``t**k`` is Python's ``pow`` of the C library, so the kernel calls ``math.pow``
with the exponents passed in at run time (a constant exponent would be folded into products,
rounded differently), and the products and sums keep the Python expression's order.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def ch2_periods(k0: int, dt: float, exps: np.ndarray, out: np.ndarray) -> None:
    """out[j] = ch2_polynomial((k0 + j) dt) for every row j of ``out`` (count × 2); ``exps`` =
    (2.0, 3.0)."""
    e2, e3 = exps[0], exps[1]
    for j in range(out.shape[0]):
        t = (k0 + j) * dt
        if t < 0.0:
            t = 0.0
        elif t > 300.0:
            t = 300.0
        if t <= 100.0:
            t3, t2 = math.pow(t, e3), math.pow(t, e2)
            out[j, 0] = -8e-7 * t3 + 1.2e-4 * t2 + 0.1
            out[j, 1] = -4.8e-6 * t3 + 7.2e-4 * t2 + 0.6
        elif t <= 200.0:
            out[j, 0] = 0.5
            out[j, 1] = 3.0
        else:
            t3, t2 = math.pow(t, e3), math.pow(t, e2)
            out[j, 0] = 8e-7 * t3 - 6e-4 * t2 + 0.144 * t - 10.7
            out[j, 1] = 4.8e-6 * t3 - 0.0036 * t2 + 0.864 * t - 64.2
