"""The ground friction of a compiled block's periods (private; numba, on-disk cache).

A block (:mod:`snake_mj.blocks`) takes the friction (c_t, c_n) of each of its periods. Evaluated
in Python, the book's ch2 profile is a call a period (9 calls and an array, 10-15 µs a logged
period of C1 on the analytic engine); compiled, :func:`snake_mj.schedules.ch2_profile` gives the
same bits. Table 4.1's random schedule is a lookup into its draws
(:meth:`snake_mj.schedules.FrictionSchedule.draws_until`): 1.5 against 7.5 µs for a block of 9
periods called in Python. ``tests/test_runner_cli.py`` compares every period of 0-330 s.
"""

from __future__ import annotations

import numba
import numpy as np

from snake_mj.schedules import FrictionSchedule, ch2_profile, held_draw

_profile = numba.njit(cache=True)(ch2_profile)
_held_draw = numba.njit(cache=True)(held_draw)
_EXPONENTS = np.array([2.0, 3.0])  # read at run time: see ch2_profile


@numba.njit(cache=True)
def _ch2_periods(k0: int, dt: float, exps: np.ndarray, out: np.ndarray) -> None:
    for j in range(out.shape[0]):
        out[j, 0], out[j, 1] = _profile((k0 + j) * dt, exps[0], exps[1])


@numba.njit(cache=True)
def _random_periods(k0: int, dt: float, resample_s: float, table: np.ndarray, out: np.ndarray) -> None:
    for j in range(out.shape[0]):
        k = _held_draw((k0 + j) * dt, resample_s)
        out[j, 0], out[j, 1] = table[k, 0], table[k, 1]


def block_friction(schedule: FrictionSchedule, k0: int, count: int, dt: float) -> np.ndarray:
    """c(t) at t = k dt for k = k0, …, k0 + count − 1, as a (count, 2) array: what ``count`` calls of
    the schedule in time order return, bit for bit (the ch2 profile and the random schedule's
    lookup compiled, the constant schedule called)."""
    if schedule.kind == "ch2":
        out = np.empty((count, 2))
        _ch2_periods(k0, dt, _EXPONENTS, out)
        return out
    if schedule.kind == "ch4-random":  # the draws up to the last period's, drawn in time order
        out = np.empty((count, 2))
        _random_periods(k0, dt, schedule.resample_s, schedule.draws_until((k0 + count - 1) * dt), out)
        return out
    return np.array([schedule((k0 + j) * dt) for j in range(count)], dtype=float).reshape(count, 2)
