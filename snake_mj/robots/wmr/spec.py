"""The robot kind ``"wmr"``: its scenario keys → parameters, task, plants, scene."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from snake_mj.checks import side_example_checks
from snake_mj.errors import ParameterError, ScenarioError
from snake_mj.robots.spec import RenderModel, RobotSpec, register
from snake_mj.robots.wmr.model import WMRParams

if TYPE_CHECKING:
    from snake_mj.plant.base import Plant
    from snake_mj.protocol import ControlContext
    from snake_mj.scenario import Scenario
    from snake_mj.task import Task


def wmr_params(sc: Scenario) -> WMRParams:
    """The wheeled robot's ``[robot]`` (keys: :data:`WMRParams.KEYS`)."""
    r = sc["robot"]
    try:
        return WMRParams(**{f: r[key] for f, key in WMRParams.KEYS.items()})
    except ParameterError as e:
        raise ScenarioError(e.field, str(e)) from None


def _task(sc: Scenario) -> Task:
    from snake_mj.robots.wmr.task import WMRTask

    ini = sc["initial"]
    try:
        return WMRTask(sc["reference"]["trajectory"], tuple(ini["error_m"]), ini["heading_error_rad"])
    except ParameterError as e:
        raise ScenarioError(e.field, str(e)) from None


def _analytic(sc: Scenario) -> Plant:
    from snake_mj.robots.wmr.plant import AnalyticWMRPlant

    return AnalyticWMRPlant(wmr_params(sc), sc["control_dt_s"])


def _mujoco(sc: Scenario) -> Plant:
    from snake_mj.robots.wmr.mujoco import MujocoWMRPlant

    return MujocoWMRPlant(wmr_params(sc), sc["control_dt_s"], sc["physics_dt_s"])


def _context(sc: Scenario) -> ControlContext:
    """The nominal parameters are the true ones: the book studies no mismatch here."""
    from snake_mj.protocol import ControlContext

    return ControlContext(None, None, sc["control_dt_s"], model=wmr_params(sc))


def _scene(sc: Scenario) -> dict[str, Any]:
    return {"trajectory": sc["reference"]["trajectory"], "track_m": sc["robot"]["track_m"],
            "wheel_radius_m": sc["robot"]["wheel_radius_m"]}


def _render_model(sc: Scenario) -> RenderModel:
    from snake_mj.robots.wmr.model import pose_reference
    from snake_mj.robots.wmr.mujoco import WMRPose, build_wmr

    params = wmr_params(sc)
    traj = sc["reference"]["trajectory"]
    path = [(r.x, r.y) for r in (pose_reference(traj, t) for t in np.arange(0.0, sc["duration_s"], 0.25))]
    return (lambda model, prefix="": WMRPose(model, params, prefix)), lambda: build_wmr(params, reference_path=path)


DROPS = ("gait", "friction", "analytic", "perturb")
"""The snake's tables of the common scenario tree (no gait, ground friction, analytic options or
perturbations)."""

DEFAULTS: dict[str, Any] = {
    # book §5.2.6: F(0) = (0.1, 0.2), 20 s; the robot's dimensions are ours (snake_mj/robots/wmr/model.py)
    "duration_s": 20.0, "t_settle_s": 5.0,
    "robot": {"kind": "wmr", "wheel_radius_m": 0.03, "track_m": 0.15, "mass_kg": 1.0,
              "max_wheel_speed_radps": math.inf, "wheel_kv_nms": 0.05, "wheel_torque_limit_nm": 0.2,
              "wheel_friction": 1.0},
    "initial": {"error_m": [0.1, 0.2], "heading_error_rad": 0.0},
    "reference": {"trajectory": "circle"},
}
"""The wheeled robot's changes to the common scenario tree: its robot, initial state and
reference tables replace the snake's."""

SPEC = register(RobotSpec(
    name="wmr", params=wmr_params, task=_task, plants={"analytic": _analytic, "mujoco": _mujoco},
    context=_context, scene=_scene, render_model=_render_model, defaults=DEFAULTS, scene_style="wheeled",
    drops=DROPS, validate=side_example_checks,
))
"""The wheeled robot's spec (its two models already match: no cross-check assumptions to set)."""
