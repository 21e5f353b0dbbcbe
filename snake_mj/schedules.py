"""True plant friction schedules c(t) = (c_t, c_n) in N s/m (book §2.5.1, Table 4.1).

- ``ch2``: the book's polynomial profile (§2.5.1, Fig. 2.3), continuous at 100 s and 200 s,
  held at its 300 s value afterwards.
- ``ch4-random``: c_t ~ U[0.1, 0.5], c_n ~ U[0.6, 3] (Table 4.1), redrawn every ``resample_s``
  from a generator seeded by the scenario seed, held in between.
- ``constant``: fixed (c_t, c_n).

MuJoCo and the Coulomb analytic law use μ = κ c(t) (the plant applies κ).
"""

from __future__ import annotations

import math

import numpy as np

from snake_mj.errors import ParameterError

SCHEDULES = ("ch2", "ch4-random", "constant")


def ch2_polynomial(t: float) -> tuple[float, float]:
    """Book §2.5.1 friction profile (N s/m) at time t (s)."""
    return ch2_profile(t, 2.0, 3.0)


def ch2_profile(t: float, e2: float, e3: float) -> tuple[float, float]:
    """:func:`ch2_polynomial` with t² and t³ as ``math.pow(t, e2)``, ``math.pow(t, e3)`` (e2 = 2,
    e3 = 3): the C library's ``pow``, as Python's ``t**k`` is. Written once for Python and for
    compiled code (:mod:`snake_mj.robots.snake._friction_kernel`), where exponents passed at run
    time keep ``pow`` (constant ones would be folded into products, rounded differently)."""
    if t < 0.0:  # = min(max(t, 0), 300), NaN and −0.0 included, without two builtin calls
        t = 0.0
    elif t > 300.0:
        t = 300.0
    if t <= 100.0:
        t3, t2 = math.pow(t, e3), math.pow(t, e2)
        return (-8e-7 * t3 + 1.2e-4 * t2 + 0.1, -4.8e-6 * t3 + 7.2e-4 * t2 + 0.6)
    if t <= 200.0:
        return (0.5, 3.0)
    t3, t2 = math.pow(t, e3), math.pow(t, e2)
    return (8e-7 * t3 - 6e-4 * t2 + 0.144 * t - 10.7, 4.8e-6 * t3 - 0.0036 * t2 + 0.864 * t - 64.2)


def held_draw(t: float, resample_s: float) -> int:
    """The index k of the random schedule's draw held at time t (held from t = k ``resample_s``;
    the 1e-9 keeps a t that rounding puts just below a multiple on that multiple's draw). Compiled
    for a block's periods in :mod:`snake_mj.robots.snake._friction_kernel`."""
    return int(math.floor(t / resample_s + 1e-9))


class FrictionSchedule:
    """c(t) for one run.

    Args:
        kind: ``"ch2"``, ``"ch4-random"`` or ``"constant"``.
        ct, cn: the constant schedule's coefficients (N s/m).
        resample_s: hold time of the random schedule (s).
        seed: seed of the random schedule's generator.
    """

    def __init__(self, kind: str = "constant", ct: float = 0.5, cn: float = 3.0,
                 resample_s: float = 1.0, seed: int = 0) -> None:
        if kind not in SCHEDULES:
            raise ParameterError("friction.schedule", kind, f"must be one of {SCHEDULES}")
        if kind == "ch4-random" and not (resample_s > 0 and math.isfinite(resample_s)):
            raise ParameterError("friction.resample_s", resample_s, "must be a positive finite number")
        for name, v in (("ct", ct), ("cn", cn)):
            if not (v >= 0) or not math.isfinite(v):
                raise ParameterError(f"friction.{name}", v, "must be a non-negative finite number")
        self.kind, self.ct, self.cn, self.resample_s, self.seed = kind, ct, cn, resample_s, seed
        self._draws: list[tuple[float, float]] = []
        self._table = np.empty((0, 2))  # the draws as rows, for a compiled block (draws_until)
        self._rng = np.random.default_rng(seed)
        self._at = {"ch2": ch2_polynomial, "constant": self._constant}.get(kind, self._random)

    def __call__(self, t: float) -> tuple[float, float]:
        return self._at(t)

    def _constant(self, t: float) -> tuple[float, float]:
        return (self.ct, self.cn)

    def _random(self, t: float) -> tuple[float, float]:
        k = held_draw(t, self.resample_s)
        while len(self._draws) <= k:  # draws happen in time order: reproducible for a seed
            self._draws.append((float(self._rng.uniform(0.1, 0.5)), float(self._rng.uniform(0.6, 3.0))))
        return self._draws[k]

    def draws_until(self, t: float) -> np.ndarray:
        """The random schedule's draws up to the one held at ``t`` (drawn now if not yet, in the
        order :meth:`__call__` draws them), as rows (c_t, c_n) of an array whose row k holds from
        t = k ``resample_s``; more rows may follow. For a compiled block: the same values as the
        calls, without a call a period.

        Raises:
            ValueError: the schedule is not ``ch4-random``.
        """
        if self.kind != "ch4-random":
            raise ValueError(f"draws_until: the {self.kind!r} schedule draws nothing (only 'ch4-random' does)")
        self._random(t)
        if self._table.shape[0] < len(self._draws):  # a new draw: at most once a resample_s
            self._table = np.array(self._draws)
        return self._table
