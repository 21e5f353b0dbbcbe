"""Value checks of a resolved scenario tree (ranges, enumerations, divisibility, sizes).

The type check of :func:`snake_mj.scenarios.load` makes sure every key has its default's type;
:func:`validate` then checks what types cannot: every number finite (±inf only where it means
"no limit"), each numeric key in its range (:data:`_RANGES`), the enumerations, the whole
multiples between the periods, and the sizes that bound a run's cost (:data:`N_LINKS_MAX`,
:data:`PHYSICS_STEPS_MAX`, :data:`SUBSTEPS_MAX`, :data:`ITERATIONS_MAX`); a robot kind's spec
checks its own tables after it (``RobotSpec.validate``: the snake's :func:`snake_checks`, the side
examples' :func:`side_example_checks`). Every error is a :class:`snake_mj.errors.ScenarioError`
naming the key (exit 2 on the command line).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from snake_mj.errors import ScenarioError
from snake_mj.integrate import SUBSTEPS_MAX  # the analytic plant checks its automatic count too

ENGINES = ("analytic", "mujoco")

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
TURN = 2 * math.pi


@dataclass(frozen=True)
class _Range:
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


_BODY = "a body's size: beyond it MuJoCo refuses the body or the model's products overflow"
_POSITIVE = _Range(0.0, lo_open=True)
_NONNEGATIVE = _Range(0.0)
_RANGES: dict[str, _Range] = {
    "duration_s": _POSITIVE, "control_dt_s": _POSITIVE, "physics_dt_s": _POSITIVE, "log_dt_s": _POSITIVE,
    "t_settle_s": _NONNEGATIVE,
    "reference.heading_rad": _Range(-TURN, TURN, why="one turn either way reaches every direction"),
    "reference.speed_mps": _NONNEGATIVE,
    "initial.heading_rad": _Range(-TURN, TURN, why="one turn either way reaches every direction"),
    "gait.alpha_rad": _Range(0.0, math.pi / 2, lo_open=True,
                             why="the serpenoid's joint amplitude (eq. 1.28); beyond π/2 neighbouring links fold"),
    "gait.delta_rad": _Range(0.0, TURN, lo_open=True, hi_open=True, why="the phase lag between joints, one period"),
    "friction.ct": _NONNEGATIVE, "friction.cn": _NONNEGATIVE, "friction.kappa": _NONNEGATIVE,
    "friction.resample_s": _POSITIVE,
    "analytic.eps_v": _Range(0.0, 1.0, lo_open=True, why="the slip speed below which the Coulomb law is "
                             "linear; above the snake's speeds the law is no longer Coulomb"),
    "robot.mass_kg": _Range(1e-4, 1e4, why=_BODY), "robot.link_length_m": _Range(1e-3, 1e2, why=_BODY),
    "robot.inertia_kgm2": _Range(1e-10, 1e4, why=_BODY),
    "robot.torque_limit_nm": _Range(0.0, lo_open=True, inf_ok=True, why="inf: no limit"),
    "robot.radius_m": _POSITIVE,
    "robot.wheel_radius_m": _Range(1e-3, 10.0, why=_BODY), "robot.track_m": _Range(1e-3, 100.0, why=_BODY),
}
"""Ranges of the numeric keys (checked where the key exists in the robot kind's tree); the parameter
dataclasses (:mod:`snake_mj.params`, :mod:`snake_mj.perturb`, the controllers' ``Params``) check
their own fields again when the scenario is built."""
_INF_OK = frozenset({"robot.torque_limit_nm", "robot.max_wheel_speed_radps"})
"""Keys where inf means "no limit"; every other number in a scenario must be finite."""
SEED_MAX = 2**63 - 1
"""Largest ``seed`` (TOML's integers are 64-bit; numpy's generators take any integer >= 0)."""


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


def _integer(key: str, v: Any, lo: int, hi: int, why: str = "") -> None:
    if isinstance(v, bool) or not isinstance(v, int) or not (lo <= v <= hi):
        raise ScenarioError(key, f"bad value {v!r}: must be an integer in [{lo}, {hi}]" + (f" ({why})" if why else ""))


def validate(t: dict[str, Any]) -> None:
    """Value checks of the common keys the type check cannot make (ranges, enumerations,
    divisibility); a robot kind checks its own tables after these (``RobotSpec.validate``)."""
    _check_finite(t)
    for key, rng in _RANGES.items():
        head, _, leaf = key.rpartition(".")
        table = t.get(head) if head else t
        if isinstance(table, dict) and leaf in table:
            rng.check(key, table[leaf])
    _integer("seed", t["seed"], 0, SEED_MAX)
    from snake_mj.analytic.kernels import KERNELS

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


def snake_checks(t: dict[str, Any]) -> None:
    """The snake's tables (``robot``, ``initial``, ``friction``, ``analytic``, ``mujoco``): the
    value checks of both snake kinds, after :func:`validate`."""
    r = t["robot"]
    _integer("robot.n", r["n"], 2, N_LINKS_MAX, "a snake has at least 2 links; N_LINKS_MAX in "
             "snake_mj/scenarios/validation.py gives the reason for the most")
    if r["radius_m"] >= r["link_length_m"] / 2:
        raise ScenarioError("robot.radius_m", f"bad value {r['radius_m']!r}: must be smaller than half the link "
                            f"length {r['link_length_m'] / 2:g} m (the capsule's end caps)")
    where = _Range(-POSITION_MAX_M, POSITION_MAX_M, why="POSITION_MAX_M in snake_mj/scenarios/validation.py")
    for i, x in enumerate(t["initial"]["p_m"]):
        where.check(f"initial.p_m[{i}]", x)
    from snake_mj.mjcf_builder import CONTACT_OPTIONS
    from snake_mj.params import OFFSETS, WALL_LAWS
    from snake_mj.schedules import SCHEDULES

    if r["offset"] not in OFFSETS:
        raise ScenarioError("robot.offset", f"bad value {r['offset']!r}: must be one of {OFFSETS}")
    if r["contact"] not in CONTACT_OPTIONS:
        raise ScenarioError("robot.contact", f"bad value {r['contact']!r}: must be one of {CONTACT_OPTIONS}")
    f = t["friction"]
    if f["schedule"] not in SCHEDULES:
        raise ScenarioError("friction.schedule", f"bad value {f['schedule']!r}: must be one of {SCHEDULES}")
    if f["wall"] not in WALL_LAWS:
        raise ScenarioError("friction.wall", f"bad value {f['wall']!r}: must be one of {WALL_LAWS}")
    if "wall_friction" in t["mujoco"]:
        from snake_mj.mjcf_builder import WALL_FRICTION_OPTIONS

        if t["mujoco"]["wall_friction"] not in WALL_FRICTION_OPTIONS:
            raise ScenarioError("mujoco.wall_friction", f"bad value {t['mujoco']['wall_friction']!r}: must be one "
                                f"of {WALL_FRICTION_OPTIONS}")
    a = t["analytic"]
    if a["friction_law"] not in ("viscous", "coulomb"):
        raise ScenarioError("analytic.friction_law", f"bad value {a['friction_law']!r}: 'viscous' or 'coulomb'")
    if a["substeps"] != "auto":
        _integer("analytic.substeps", a["substeps"], 1, SUBSTEPS_MAX, "or 'auto'")
    _Range(0.0, r["link_length_m"] / 2, why="the contact points' distance from the link CM; 0: at the CM").check(
        "analytic.contact_s", a["contact_s"])
    if f["resample_s"] < t["control_dt_s"]:
        raise ScenarioError("friction.resample_s", f"bad value {f['resample_s']!r}: shorter than the control period "
                            f"control_dt_s = {t['control_dt_s']!r} (the friction is set once a period)")
    mj = t["mujoco"]
    if mj["solver"] not in MUJOCO_SOLVERS:
        raise ScenarioError("mujoco.solver", f"bad value {mj['solver']!r}: must be one of {MUJOCO_SOLVERS}")
    _integer("mujoco.iterations", mj["iterations"], 0, ITERATIONS_MAX, "0: the model's own")


def side_example_checks(t: dict[str, Any]) -> None:
    """The side examples' arrays hold finite numbers; the rest is checked by their parameter
    dataclasses when the scenario is built."""
    for key, v in t["initial"].items():
        if isinstance(v, list) and not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                           and math.isfinite(x) for x in v):
            raise ScenarioError(f"initial.{key}", f"bad value {v!r}: must be finite numbers")
    a = t.get("analytic", {})
    if "substeps" in a:
        _integer("analytic.substeps", a["substeps"], 1, SUBSTEPS_MAX)
    if "mujoco" in t:
        mj = t["mujoco"]
        if mj["solver"] not in MUJOCO_SOLVERS:
            raise ScenarioError("mujoco.solver", f"bad value {mj['solver']!r}: must be one of {MUJOCO_SOLVERS}")
        _integer("mujoco.iterations", mj["iterations"], 0, ITERATIONS_MAX, "0: the model's own")


__all__ = ["ENGINES", "ITERATIONS_MAX", "MUJOCO_SOLVERS", "N_LINKS_MAX", "PHYSICS_STEPS_MAX", "POSITION_MAX_M",
           "SEED_MAX", "SUBSTEPS_MAX", "side_example_checks", "snake_checks", "validate"]
