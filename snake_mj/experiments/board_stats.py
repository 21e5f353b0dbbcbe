"""The board's statistics over seeds, by rliable (Agarwal et al., NeurIPS 2021): the only rliable import.

Per controller, task and engine: the interquartile mean (IQM) of the seeds' scores with its
stratified-bootstrap 95 % interval (:func:`iqm`), and the success rate with its Wilson interval
(:func:`wilson`). Across tasks: a performance profile (:func:`performance_profile`) and the
probability of improvement of one controller over another (:func:`probability_of_improvement`).

Every bootstrap is seeded, so a board's page repeats byte for byte: rliable's bootstrap (through
``arch``) draws from numpy's global generator whatever ``random_state`` it is given (measured:
two calls with ``RandomState(5)`` after different global seeds gave different intervals), so each
call runs under :func:`seeded`, which seeds the global generator from the call's own name and
restores the state after.

The bootstrap is rliable's (``get_interval_estimates``, ``create_performance_profile``); the
statistic it resamples is rliable's own estimator written as one numpy expression
(:func:`interquartile_mean`, :func:`mann_whitney`, :func:`fraction_above`: each tested equal to
rliable's), since the bootstrap calls it 2000 times per interval and rliable's scipy and
``np.vectorize`` forms made a board's statistics take 40 s.
"""

from __future__ import annotations

import contextlib
import math
import warnings
import zlib
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

REPS = 2000
"""Bootstrap resamples per interval (rliable's performance profiles use 2000 by default)."""
CONFIDENCE = 0.95


@contextlib.contextmanager
def seeded(name: str) -> Iterator[None]:
    """Numpy's global generator seeded from ``name`` (crc32) inside the block, restored after."""
    state = np.random.get_state()
    np.random.seed(zlib.crc32(name.encode()))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)  # arch's notice that random_state is deprecated
            yield
    finally:
        np.random.set_state(state)


def iqm(scores: Sequence[float] | np.ndarray, name: str) -> tuple[float, float, float]:
    """(IQM, low, high) of one group's seed scores (a sequence, or a runs × tasks array: then the
    bootstrap is stratified by task): the interquartile mean with its stratified bootstrap 95 %
    interval; the mean and a zero-width interval when every score is equal (a bootstrap of one
    value), or when there is a single run."""
    x = np.asarray(scores, dtype=float)
    if x.size == 0:
        return math.nan, math.nan, math.nan
    if x.shape[0] == 1 or np.all(x == x.flat[0]):
        return float(x.mean()), float(x.mean()), float(x.mean())
    from rliable import library as rly

    with seeded(name):
        point, interval = rly.get_interval_estimates({name: x.reshape(x.shape[0], -1)},
                                                     lambda s: np.array([interquartile_mean(s)]), reps=REPS,
                                                     confidence_interval_size=CONFIDENCE)
    return float(point[name][0]), float(interval[name][0, 0]), float(interval[name][1, 0])


def interquartile_mean(x: np.ndarray) -> float:
    """rliable's ``metrics.aggregate_iqm`` (scipy's ``trim_mean`` at 25 % of all values): the mean of
    the sorted values from ⌊n/4⌋ to n − ⌊n/4⌋, the same number (tested) in a sixth of the time
    inside the bootstrap's resamples."""
    v = np.sort(x, axis=None)
    k = int(0.25 * v.size)
    return float(v[k:v.size - k].mean())


def wilson(successes: int, n: int) -> tuple[float, float]:
    """The Wilson score interval (95 %) of a success rate ``successes / n``."""
    if n == 0:
        return math.nan, math.nan
    from scipy import stats

    ci = stats.binomtest(successes, n).proportion_ci(confidence_level=CONFIDENCE, method="wilson")
    return float(ci.low), float(ci.high)


def probability_of_improvement(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray,
                               name: str) -> tuple[float, float, float]:
    """(P(X > Y), low, high): the probability that a seed of X scores above a seed of Y (ties count
    half; rliable's Mann-Whitney form, averaged over the tasks of a runs × tasks array), with its
    stratified bootstrap 95 % interval (a zero-width one when both are constant, e.g. two rows
    that score 0 on every seed)."""
    a, b = np.asarray(x, float), np.asarray(y, float)
    a, b = a.reshape(a.shape[0], -1), b.reshape(b.shape[0], -1)
    if np.all(a == a.flat[0]) and np.all(b == b.flat[0]):  # every resample gives the same: no interval to draw
        p = mann_whitney(a, b)
        return p, p, p
    from rliable import library as rly

    with seeded(name):
        point, interval = rly.get_interval_estimates({name: [a, b]}, lambda s, t: np.array([mann_whitney(s, t)]),
                                                     reps=REPS, confidence_interval_size=CONFIDENCE)
    return float(point[name][0]), float(interval[name][0, 0]), float(interval[name][1, 0])


def mann_whitney(x: np.ndarray, y: np.ndarray) -> float:
    """rliable's ``metrics.probability_of_improvement`` (the Mann-Whitney U statistic over n·m, ties
    half, averaged over the tasks' columns) by broadcasting: the same number (tested) in a tenth of
    the time of its per-task ``scipy.stats.mannwhitneyu`` inside the bootstrap's 2000 resamples."""
    gt = (x[:, None, :] > y[None, :, :]).mean(axis=(0, 1))
    eq = (x[:, None, :] == y[None, :, :]).mean(axis=(0, 1))
    return float(np.mean(gt + 0.5 * eq))


def performance_profile(scores: dict[str, np.ndarray], taus: np.ndarray, name: str
                        ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """rliable's score distributions: per controller, the fraction of (seed, task) runs scoring above
    each threshold τ, with the bootstrap 95 % band (``scores``: controller → runs × tasks)."""
    from rliable import library as rly

    with seeded(name):
        return rly.create_performance_profile(scores, taus, custom_profile_func=fraction_above, reps=REPS,
                                              confidence_interval_size=CONFIDENCE)


def fraction_above(scores: np.ndarray, taus: np.ndarray) -> np.ndarray:
    """rliable's ``score_distributions`` (the fraction of all runs scoring above each τ) in one
    broadcast instead of its ``np.vectorize`` over τ: the same numbers (tested)."""
    return (np.reshape(scores, (-1, 1)) > np.reshape(taus, (1, -1))).mean(axis=0)


def mark_ties(rows: list[dict[str, Any]]) -> None:
    """Within rows ranked by their point estimate (best first), mark ``tied_with_above`` on every
    row whose interval [``iqm_lo``, ``iqm_hi``] overlaps the one of the row above it, and give
    each row its ``rank`` (tied rows share the rank of the first of their run of ties)."""
    rank = 0
    for i, r in enumerate(rows):
        above = rows[i - 1] if i else None
        tied = above is not None and not (r["iqm_hi"] < above["iqm_lo"] or above["iqm_hi"] < r["iqm_lo"])
        r["tied_with_above"] = bool(tied)
        rank = rank if tied else i + 1
        r["rank"] = rank


__all__ = ["CONFIDENCE", "REPS", "fraction_above", "interquartile_mean", "iqm", "mann_whitney", "mark_ties",
           "performance_profile", "probability_of_improvement", "seeded", "wilson"]
