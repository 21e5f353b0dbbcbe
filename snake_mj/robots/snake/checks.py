"""The value checks of the snake's own scenario tables (``robot``, ``initial``, ``friction``,
``analytic``, ``mujoco``), made after the common ones (:func:`snake_mj.scenarios.validation.validate`)
for both snake kinds; each error a :class:`snake_mj.errors.ScenarioError` naming the key."""

from __future__ import annotations

from typing import Any

from snake_mj.checks import ITERATIONS_MAX, MUJOCO_SOLVERS, N_LINKS_MAX, POSITION_MAX_M, Range, integer
from snake_mj.errors import ScenarioError
from snake_mj.integrate import SUBSTEPS_MAX


def snake_checks(t: dict[str, Any]) -> None:
    """The snake's tables (``robot``, ``initial``, ``friction``, ``analytic``, ``mujoco``): the
    value checks of both snake kinds, after :func:`validate`."""
    r = t["robot"]
    integer("robot.n", r["n"], 2, N_LINKS_MAX, "a snake has at least 2 links; N_LINKS_MAX in "
             "snake_mj/checks.py gives the reason for the most")
    if r["radius_m"] >= r["link_length_m"] / 2:
        raise ScenarioError("robot.radius_m", f"bad value {r['radius_m']!r}: must be smaller than half the link "
                            f"length {r['link_length_m'] / 2:g} m (the capsule's end caps)")
    where = Range(-POSITION_MAX_M, POSITION_MAX_M, why="POSITION_MAX_M in snake_mj/checks.py")
    for i, x in enumerate(t["initial"]["p_m"]):
        where.check(f"initial.p_m[{i}]", x)
    from snake_mj.params import OFFSETS, WALL_LAWS
    from snake_mj.robots.snake.mjcf import CONTACT_OPTIONS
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
        from snake_mj.robots.snake.mjcf import WALL_FRICTION_OPTIONS

        if t["mujoco"]["wall_friction"] not in WALL_FRICTION_OPTIONS:
            raise ScenarioError("mujoco.wall_friction", f"bad value {t['mujoco']['wall_friction']!r}: must be one "
                                f"of {WALL_FRICTION_OPTIONS}")
    a = t["analytic"]
    if a["friction_law"] not in ("viscous", "coulomb"):
        raise ScenarioError("analytic.friction_law", f"bad value {a['friction_law']!r}: 'viscous' or 'coulomb'")
    if a["substeps"] != "auto":
        integer("analytic.substeps", a["substeps"], 1, SUBSTEPS_MAX, "or 'auto'")
    Range(0.0, r["link_length_m"] / 2, why="the contact points' distance from the link CM; 0: at the CM").check(
        "analytic.contact_s", a["contact_s"])
    if f["resample_s"] < t["control_dt_s"]:
        raise ScenarioError("friction.resample_s", f"bad value {f['resample_s']!r}: shorter than the control period "
                            f"control_dt_s = {t['control_dt_s']!r} (the friction is set once a period)")
    mj = t["mujoco"]
    if mj["solver"] not in MUJOCO_SOLVERS:
        raise ScenarioError("mujoco.solver", f"bad value {mj['solver']!r}: must be one of {MUJOCO_SOLVERS}")
    integer("mujoco.iterations", mj["iterations"], 0, ITERATIONS_MAX, "0: the model's own")


__all__ = ["snake_checks"]
