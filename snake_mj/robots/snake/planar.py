"""The robot kind ``"planar"``: the snake on flat ground under a friction schedule (book ch. 1-5)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from snake_mj.errors import ParameterError, ScenarioError
from snake_mj.params import GroundFriction
from snake_mj.robots.snake.checks import snake_checks
from snake_mj.robots.snake.scenario import (
    planar_mjcf,
    plant_robot,
    robot_params,
    schedule,
    snake_context,
    snake_scene,
    snake_task,
)
from snake_mj.robots.spec import RenderModel, RobotSpec, register

if TYPE_CHECKING:
    from snake_mj.plant.base import Plant
    from snake_mj.scenario import Scenario
    from snake_mj.task import Task


def _task(sc: Scenario) -> Task:
    from snake_mj.robots.snake.task import PlanarSnakeTask

    return snake_task(sc, PlanarSnakeTask, friction=schedule(sc), kappa=sc["friction"]["kappa"])


def _analytic(sc: Scenario) -> Plant:
    from snake_mj.analytic import PlanarModel
    from snake_mj.robots.snake.plant.analytic import AnalyticPlanarPlant

    robot = plant_robot(sc)
    a = sc["analytic"]
    try:
        fr = GroundFriction(law=a["friction_law"], eps_v=a["eps_v"])
        model = PlanarModel(robot, fr, contact_s=a["contact_s"] or None)
    except ParameterError as e:
        raise ScenarioError(f"analytic.{e.field.split('.')[-1]}", str(e)) from None
    return AnalyticPlanarPlant(model, sc["control_dt_s"], substeps=a["substeps"], kappa=sc["friction"]["kappa"],
                               kernels=sc["kernels"])


def _mujoco(sc: Scenario) -> Plant:
    from snake_mj.robots.snake.plant.mujoco_planar import MujocoPlanarPlant

    return MujocoPlanarPlant(plant_robot(sc), sc["control_dt_s"], planar=planar_mjcf(sc), kappa=sc["friction"]["kappa"],
                             kernels=sc["kernels"])


def _render_model(sc: Scenario) -> RenderModel:
    from snake_mj.robots.snake.mjcf import build_planar
    from snake_mj.robots.snake.plant.mujoco import ChainPose

    robot, opts = robot_params(sc), planar_mjcf(sc, with_solver=False)
    return (lambda model, prefix="": ChainPose(model, robot, prefix)), lambda: build_planar(robot, opts)


def _match_mujoco(sc: Scenario) -> None:
    """Coulomb ellipse with contact points matching the MJCF geometry on flat ground."""
    a = sc.data["analytic"]
    a["friction_law"] = "coulomb"
    r = sc.data["robot"]
    a["contact_s"] = 0.0 if r["contact"] == "point" else r["link_length_m"] / 2 - r["radius_m"]


DEFAULTS: dict[str, Any] = {
    "robot": {"kind": "planar", "n": 10, "mass_kg": 1.0, "link_length_m": 0.14, "inertia_kgm2": 0.0016,
              "offset": "neck", "torque_limit_nm": 7.0, "contact": "point", "radius_m": 0.02},
}
"""The planar snake's changes to the common scenario tree (which is the planar snake's otherwise)."""

SPEC = register(RobotSpec(
    name="planar", params=robot_params, task=_task, plants={"analytic": _analytic, "mujoco": _mujoco},
    context=snake_context, scene=snake_scene, render_model=_render_model, defaults=DEFAULTS, scene_style="snake",
    validate=snake_checks,
    # the stiffness rates of snake_mj.analytic.PlanarModel.stiffness_rate
    stiffness_keys=("friction.ct", "friction.cn", "friction.kappa", "analytic.eps_v", "robot.mass_kg",
                    "robot.inertia_kgm2", "analytic.contact_s", "control_dt_s"),
    matched_assumptions=_match_mujoco,
))
"""The planar snake's spec."""
