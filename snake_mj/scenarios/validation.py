"""Value checks of a resolved scenario tree (ranges, enumerations, divisibility, sizes).

The type check of :func:`snake_mj.scenarios.load` makes sure every key has its default's type;
:func:`validate` then checks what types cannot: every number finite (±inf only where it means
"no limit"), each numeric key in its range (:data:`_RANGES`), the enumerations, the whole
multiples between the periods, and the sizes that bound a run's cost (the limits of
:mod:`snake_mj.checks`); a robot kind's spec checks its own tables after it (``RobotSpec.validate``:
the snake's :func:`snake_mj.robots.snake.checks.snake_checks`, the side examples'
:func:`snake_mj.checks.side_example_checks`). Every error is a :class:`snake_mj.errors.ScenarioError`
naming the key (exit 2 on the command line).
"""

from __future__ import annotations

import math
from typing import Any

from snake_mj.backend import KERNELS
from snake_mj.checks import (
    ITERATIONS_MAX,
    MUJOCO_SOLVERS,
    N_LINKS_MAX,
    PHYSICS_STEPS_MAX,
    POSITION_MAX_M,
    SEED_MAX,
    Range,
    integer,
)
from snake_mj.errors import ScenarioError
from snake_mj.integrate import SUBSTEPS_MAX  # the analytic plant checks its automatic count too

ENGINES = ("analytic", "mujoco")
TURN = 2 * math.pi


_BODY = "a body's size: beyond it MuJoCo refuses the body or the model's products overflow"
_POSITIVE = Range(0.0, lo_open=True)
_NONNEGATIVE = Range(0.0)
_RANGES: dict[str, Range] = {
    "duration_s": _POSITIVE, "control_dt_s": _POSITIVE, "physics_dt_s": _POSITIVE, "log_dt_s": _POSITIVE,
    "t_settle_s": _NONNEGATIVE,
    "reference.heading_rad": Range(-TURN, TURN, why="one turn either way reaches every direction"),
    "reference.speed_mps": _NONNEGATIVE,
    "initial.heading_rad": Range(-TURN, TURN, why="one turn either way reaches every direction"),
    "gait.alpha_rad": Range(0.0, math.pi / 2, lo_open=True,
                             why="the serpenoid's joint amplitude (eq. 1.28); beyond π/2 neighbouring links fold"),
    "gait.delta_rad": Range(0.0, TURN, lo_open=True, hi_open=True, why="the phase lag between joints, one period"),
    "friction.ct": _NONNEGATIVE, "friction.cn": _NONNEGATIVE, "friction.kappa": _NONNEGATIVE,
    "friction.resample_s": _POSITIVE,
    "analytic.eps_v": Range(0.0, 1.0, lo_open=True, why="the slip speed below which the Coulomb law is "
                             "linear; above the snake's speeds the law is no longer Coulomb"),
    "robot.mass_kg": Range(1e-4, 1e4, why=_BODY), "robot.link_length_m": Range(1e-3, 1e2, why=_BODY),
    "robot.inertia_kgm2": Range(1e-10, 1e4, why=_BODY),
    "robot.torque_limit_nm": Range(0.0, lo_open=True, inf_ok=True, why="inf: no limit"),
    "robot.radius_m": _POSITIVE,
    "robot.wheel_radius_m": Range(1e-3, 10.0, why=_BODY), "robot.track_m": Range(1e-3, 100.0, why=_BODY),
}
"""Ranges of the numeric keys (checked where the key exists in the robot kind's tree); the parameter
dataclasses (:mod:`snake_mj.params`, :mod:`snake_mj.perturb`, the controllers' ``Params``) check
their own fields again when the scenario is built."""
_INF_OK = frozenset({"robot.torque_limit_nm", "robot.max_wheel_speed_radps"})
"""Keys where inf means "no limit"; every other number in a scenario must be finite."""


def _check_finite(tree: dict[str, Any], prefix: str = "") -> None:
    """NaN anywhere, and ±inf outside :data:`_INF_OK`, is an error naming the key."""
    for k, v in tree.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            _check_finite(v, key + ".")
            continue
        flat = v if isinstance(v, list) else [v]
        while any(isinstance(x, list) for x in flat):
            flat = [y for x in flat for y in (x if isinstance(x, list) else [x])]
        for x in flat:
            if isinstance(x, float) and (math.isnan(x) or (math.isinf(x) and key not in _INF_OK)):
                raise ScenarioError(key, f"bad value {v!r}: must be finite")


def validate(t: dict[str, Any]) -> None:
    """Value checks of the common keys the type check cannot make (ranges, enumerations,
    divisibility); a robot kind checks its own tables after these (``RobotSpec.validate``)."""
    _check_finite(t)
    for key, rng in _RANGES.items():
        head, _, leaf = key.rpartition(".")
        table = t.get(head) if head else t
        if isinstance(table, dict) and leaf in table:
            rng.check(key, table[leaf])
    integer("seed", t["seed"], 0, SEED_MAX)
    if t["kernels"] not in KERNELS:
        raise ScenarioError("kernels", f"bad value {t['kernels']!r}: must be one of {KERNELS}")
    if not t["engines"]:
        raise ScenarioError("engines", "bad value []: name at least one of " + str(ENGINES))
    for e in t["engines"]:
        if e not in ENGINES:
            raise ScenarioError("engines", f"bad value {e!r}: must be in {ENGINES}")
    k = t["control_dt_s"] / t["physics_dt_s"]
    if abs(k - round(k)) > 1e-9 * k or round(k) < 1:
        raise ScenarioError("control_dt_s", f"bad value {t['control_dt_s']!r}: not a whole multiple of "
                            f"physics_dt_s = {t['physics_dt_s']!r}")
    if round(k) > PHYSICS_STEPS_MAX:
        raise ScenarioError("physics_dt_s", f"bad value {t['physics_dt_s']!r}: {round(k)} physics steps per control "
                            f"period, more than {PHYSICS_STEPS_MAX} (raise physics_dt_s or shorten control_dt_s)")
    ratio = t["log_dt_s"] / t["control_dt_s"]
    if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
        raise ScenarioError("log_dt_s", f"bad value {t['log_dt_s']!r}: must be a whole multiple of "
                            f"control_dt_s = {t['control_dt_s']!r}")


__all__ = ["ENGINES", "ITERATIONS_MAX", "MUJOCO_SOLVERS", "N_LINKS_MAX", "PHYSICS_STEPS_MAX", "POSITION_MAX_M",
           "SEED_MAX", "SUBSTEPS_MAX", "validate"]
