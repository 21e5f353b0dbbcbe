"""The robot kind ``"channel"``: the snake between two compliant walls (book ch. 6)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from snake_mj.robots.snake.scenario import (
    channel_params,
    plant_robot,
    robot_params,
    snake_context,
    snake_scene,
    snake_task,
    solver_overrides,
)
from snake_mj.robots.spec import RenderModel, RobotSpec, register

if TYPE_CHECKING:
    from controllers import ControlContext
    from snake_mj.plant.base import Plant
    from snake_mj.scenarios import Scenario
    from snake_mj.task import Task


def _task(sc: Scenario) -> Task:
    from snake_mj.analytic import ChannelModel
    from snake_mj.task import ChannelSnakeTask

    return snake_task(sc, ChannelSnakeTask, geometry=ChannelModel(robot_params(sc), channel_params(sc)))


def _analytic(sc: Scenario) -> Plant:
    from snake_mj.analytic import ChannelModel
    from snake_mj.plant.analytic import AnalyticChannelPlant

    return AnalyticChannelPlant(ChannelModel(plant_robot(sc), channel_params(sc)), sc["control_dt_s"],
                                substeps=sc["analytic"]["substeps"], kernels=sc["kernels"])


def _mujoco(sc: Scenario) -> Plant:
    from snake_mj.mjcf_builder import ChannelMJCF
    from snake_mj.plant.mujoco_channel import MujocoChannelPlant

    opts = ChannelMJCF(timestep=sc["physics_dt_s"], wall_friction=sc["mujoco"]["wall_friction"],
                       **solver_overrides(sc))
    return MujocoChannelPlant(plant_robot(sc), sc["control_dt_s"], channel=channel_params(sc), channel_mjcf=opts,
                              kernels=sc["kernels"])


def _context(sc: Scenario) -> ControlContext:
    return snake_context(sc, with_channel=True)


def _scene(sc: Scenario) -> dict[str, Any]:
    return {**snake_scene(sc), "channel_width_m": sc["channel"]["width_m"], "a_m": sc["channel"]["a_m"]}


def _render_model(sc: Scenario) -> RenderModel:
    from snake_mj.mjcf_builder import build_channel
    from snake_mj.plant.mujoco import ChainPose

    robot, ch = robot_params(sc), channel_params(sc)
    return (lambda model, prefix="": ChainPose(model, robot, prefix)), lambda: build_channel(robot, ch)


def _match_mujoco(sc: Scenario) -> None:
    """Nothing when MuJoCo applies the wall law itself (``mujoco.wall_friction = "applied"``: the
    same law on both engines); the ``ratchet`` law for the book's when MuJoCo's cone realizes it
    (``"native"``)."""
    if sc.data["mujoco"]["wall_friction"] == "native" and sc.data["friction"]["wall"] == "book":
        sc.data["friction"]["wall"] = "ratchet"  # what MuJoCo's cone realizes of the book's law


SPEC = register(RobotSpec(
    name="channel", params=robot_params, task=_task, plants={"analytic": _analytic, "mujoco": _mujoco},
    context=_context, scene=_scene, render_model=_render_model,
    # the stiffness rates of the channel model's wall contact and friction
    stiffness_keys=("channel.modulus_pa", "channel.poisson", "channel.a_m", "channel.mu_fric", "channel.k_fric",
                    "robot.mass_kg", "robot.inertia_kgm2", "robot.link_length_m", "control_dt_s"),
    matched_assumptions=_match_mujoco,
    auto_friction=lambda sc: sc["channel"]["mu_fric"],  # C8's nominal_mu_fric = "auto"
))
"""The channel snake's spec."""
