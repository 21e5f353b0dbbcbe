"""Statistics over a run's samples, shared by the tasks' metrics and the run metrics, and the mean
of a metric over runs.

Each reads only the finite samples and returns None when there are none, so that a metric reports
``null``, never a 0 it did not measure.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np


def finite_rms(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x**2))) if x.size else None


def mean_of_present(values: Iterable[Any]) -> float | None:
    """Mean of the values that are not None (None when there are none): a metric over runs, some of
    which did not report it."""
    xs = [v for v in values if v is not None]
    return sum(xs) / len(xs) if xs else None


def finite_mean(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(np.mean(x)) if x.size else None


def finite_maxabs(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(np.max(np.abs(x))) if x.size else None


def settle_time(t: np.ndarray, e: np.ndarray, bound: float) -> float | None:
    """The time from which |e| stays below ``bound`` to the end (NaN counts as above); None when
    the last sample is above it."""
    above = np.flatnonzero(~(np.abs(e) < bound))
    if not above.size:
        return 0.0
    return None if above[-1] == len(e) - 1 else float(t[above[-1] + 1])


def growth_ratio(t: np.ndarray, y: np.ndarray) -> float | None:
    """max |y| over the second half of the run / max |y| over the first half (finite samples), the
    measure of "remains bounded": at most 1 for a signal that stays within its early peak, above 1
    for one that keeps growing; None without finite samples in either half or with a zero first peak."""
    if t.size < 2:
        return None
    late = t >= t[0] + (t[-1] - t[0]) / 2
    first, second = finite_maxabs(y[~late]), finite_maxabs(y[late])
    return None if first is None or second is None or first == 0 else second / first


def first_time_below(t: np.ndarray, e: np.ndarray, bound: float) -> float | None:
    """The first time |e| < ``bound`` (s); None when it never is."""
    hit = np.flatnonzero(np.abs(e) < bound)
    return float(t[hit[0]]) if hit.size else None


def reversals_per_pass(x: np.ndarray, centre: float, hysteresis: float) -> float | None:
    """Direction reversals of a coordinate x(t) per pass across ``centre``, both counted with a
    ``hysteresis`` (a reversal: x retreats by more than it from its running extreme; a pass: x goes
    from more than it below the centre to more than it above, or back). 1 when every pass from one
    side to the other is one monotone sweep (a smooth wall-to-wall transition), more when x turns
    back on the way (bouncing off a wall, chattering); None when x never passes the centre."""
    x = x[np.isfinite(x)]
    if x.size < 2:
        return None
    reversals = passes = 0
    heading, extreme, side = 0, float(x[0]), 0
    for v in x.tolist():
        if heading == 0:
            if abs(v - extreme) > hysteresis:
                heading, extreme = (1 if v > extreme else -1), v
        elif heading * (v - extreme) > 0:
            extreme = v
        elif heading * (extreme - v) > hysteresis:
            reversals, heading, extreme = reversals + 1, -heading, v
        now = 1 if v > centre + hysteresis else (-1 if v < centre - hysteresis else side)
        if side and now != side:
            passes += 1
        side = now
    return reversals / passes if passes else None


def last_fraction(t: np.ndarray, fraction: float) -> np.ndarray:
    """The mask of the samples in the last ``fraction`` of the run's time span."""
    if t.size == 0:
        return np.zeros(0, dtype=bool)
    return t >= t[-1] - fraction * (t[-1] - t[0])


def drift(t: np.ndarray, y: np.ndarray) -> float | None:
    """The change of y across the span of ``t`` by its least-squares straight line (slope × span),
    over the finite samples: near 0 for a signal that has settled, however it oscillates; None with
    fewer than three finite samples."""
    ok = np.isfinite(y) & np.isfinite(t)
    if ok.sum() < 3:
        return None
    tt, yy = t[ok], y[ok]
    tc = tt - tt.mean()
    slope = float(np.dot(tc, yy - yy.mean()) / np.dot(tc, tc))
    return slope * float(tt[-1] - tt[0])


__all__ = ["drift", "finite_maxabs", "finite_mean", "finite_rms", "first_time_below", "growth_ratio", "last_fraction",
           "mean_of_present", "reversals_per_pass", "settle_time"]
