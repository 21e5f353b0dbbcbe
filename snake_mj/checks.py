"""The value checks every robot's parameters and scenario tables share, and the limits on a run's size.

- parameter dataclasses (:mod:`snake_mj.params`, a robot's ``model`` module) check their fields in
  ``__post_init__`` with :func:`positive`, :func:`nonnegative` and :func:`check_fields_not_nan`
  (a :class:`snake_mj.errors.ParameterError` naming the field);
- scenario trees are checked key by key with :class:`Range` and :func:`integer` (a
  :class:`snake_mj.errors.ScenarioError` naming the key): the common keys by
  :func:`snake_mj.scenarios.validation.validate`, a robot kind's own by its spec's ``validate``
  (the snake's :func:`snake_mj.robots.snake.checks.snake_checks`, the side examples'
  :func:`side_example_checks`);
- the limits that bound a run's cost (:data:`N_LINKS_MAX`, :data:`PHYSICS_STEPS_MAX`,
  :data:`ITERATIONS_MAX`; the analytic substeps' is :data:`snake_mj.integrate.SUBSTEPS_MAX`), each
  with its measured reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from snake_mj.errors import ParameterError, ScenarioError
from snake_mj.integrate import SUBSTEPS_MAX


def check_fields_not_nan(obj: object, prefix: str) -> None:
    """A ParameterError naming ``prefix.field`` for the first numeric field of a dataclass that is NaN."""
    for f in fields(obj):  # type: ignore[arg-type]
        v = getattr(obj, f.name)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            continue
        if math.isnan(v):
            raise ParameterError(f"{prefix}.{f.name}", v, "NaN is not a valid value")


def positive(prefix: str, name: str, value: float, allow_inf: bool = False) -> None:
    """A ParameterError naming ``prefix.name`` unless ``value`` > 0 and finite (``allow_inf``: or +inf)."""
    if not (value > 0) or (math.isinf(value) and not allow_inf):
        raise ParameterError(f"{prefix}.{name}", value, "must be a positive finite number")


def nonnegative(prefix: str, name: str, value: float) -> None:
    """A ParameterError naming ``prefix.name`` unless ``value`` >= 0 and finite."""
    if not (value >= 0) or math.isinf(value):
        raise ParameterError(f"{prefix}.{name}", value, "must be a non-negative finite number")


N_LINKS_MAX = 200
"""Largest ``robot.n`` (one range for both engines, so that a scenario runs on either). MuJoCo:
dm_control's MJCF writer recurses once per nested link body and passes Python's recursion limit
at n ≈ 490; well before that the model is slow to make and to step (measured on a shared 2-core
machine: building, writing and compiling the MJCF 1.5 s at n = 200, 5 s at 400; a control step of
C1 about 9 ms at n = 100 and 39 ms at n = 200, so a 300 s run takes 3 h at n = 200). The analytic
model keeps n × n constraint matrices (C1 0.65 ms a step at n = 200; n = 10⁵ would need 75 GiB
for one of them)."""


PHYSICS_STEPS_MAX = 1000
"""Most physics steps per control period (control_dt_s / physics_dt_s): 1 µs MuJoCo steps at the
1 ms control period; finer steps only make a run slower (the catalog uses 1, the channel 4)."""


ITERATIONS_MAX = 1000
"""Most MuJoCo solver iterations per step (the models use 100 and stop at their tolerance sooner)."""


MUJOCO_SOLVERS = ("", "PGS", "CG", "Newton")
"""``mujoco.solver``: "" keeps the model's own (CG planar, Newton channel)."""


POSITION_MAX_M = 1e4
"""Largest |coordinate| of an initial position (m): beyond it float64 resolves less than 2 pm of
the snake's motion per metre of distance from the origin, and the figures' scales break."""


@dataclass(frozen=True)
class Range:
    """The values a numeric key takes: lo .. hi (each bound open or closed), ±inf allowed or not."""

    lo: float
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    inf_ok: bool = False
    why: str = ""

    def check(self, key: str, v: Any) -> None:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ScenarioError(key, f"bad value {v!r}: must be a number")
        if math.isnan(v) or (math.isinf(v) and not self.inf_ok):
            raise ScenarioError(key, f"bad value {v!r}: must be a finite number")
        below = v <= self.lo if self.lo_open else v < self.lo
        above = v >= self.hi if self.hi_open else v > self.hi
        if below or above:
            if math.isinf(self.hi):
                rule = f"must be {'>' if self.lo_open else '>='} {self.lo:g}"
            else:
                lo, hi = "(" if self.lo_open else "[", ")" if self.hi_open else "]"
                rule = f"must lie in {lo}{self.lo:g}, {self.hi:g}{hi}"
            raise ScenarioError(key, f"bad value {v!r}: {rule}" + (f" ({self.why})" if self.why else ""))


SEED_MAX = 2**63 - 1
"""Largest ``seed`` (TOML's integers are 64-bit; numpy's generators take any integer >= 0)."""


def integer(key: str, v: Any, lo: int, hi: int, why: str = "") -> None:
    """A ScenarioError naming ``key`` unless ``v`` is an integer (not a bool) in [lo, hi]."""
    if isinstance(v, bool) or not isinstance(v, int) or not (lo <= v <= hi):
        raise ScenarioError(key, f"bad value {v!r}: must be an integer in [{lo}, {hi}]" + (f" ({why})" if why else ""))



def side_example_checks(t: dict[str, Any]) -> None:
    """The side examples' arrays hold finite numbers; the rest is checked by their parameter
    dataclasses when the scenario is built."""
    for key, v in t["initial"].items():
        if isinstance(v, list) and not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                           and math.isfinite(x) for x in v):
            raise ScenarioError(f"initial.{key}", f"bad value {v!r}: must be finite numbers")
    a = t.get("analytic", {})
    if "substeps" in a:
        integer("analytic.substeps", a["substeps"], 1, SUBSTEPS_MAX)
    if "mujoco" in t:
        mj = t["mujoco"]
        if mj["solver"] not in MUJOCO_SOLVERS:
            raise ScenarioError("mujoco.solver", f"bad value {mj['solver']!r}: must be one of {MUJOCO_SOLVERS}")
        integer("mujoco.iterations", mj["iterations"], 0, ITERATIONS_MAX, "0: the model's own")


__all__ = ["ITERATIONS_MAX", "MUJOCO_SOLVERS", "N_LINKS_MAX", "PHYSICS_STEPS_MAX", "POSITION_MAX_M", "SEED_MAX",
           "Range", "check_fields_not_nan", "integer", "nonnegative", "positive", "side_example_checks"]
