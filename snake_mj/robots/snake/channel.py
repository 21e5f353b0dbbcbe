"""The robot kind ``"channel"``: the snake between two compliant walls (book ch. 6)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from snake_mj.errors import ScenarioError
from snake_mj.robots.snake.checks import snake_checks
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
    from snake_mj.plant.base import Plant
    from snake_mj.protocol import ControlContext
    from snake_mj.scenario import Scenario
    from snake_mj.task import Task


def _task(sc: Scenario) -> Task:
    from snake_mj.analytic import ChannelModel
    from snake_mj.robots.snake.task import ChannelSnakeTask

    return snake_task(sc, ChannelSnakeTask, geometry=ChannelModel(robot_params(sc), channel_params(sc)))


def _analytic(sc: Scenario) -> Plant:
    from snake_mj.analytic import ChannelModel
    from snake_mj.robots.snake.plant.analytic import AnalyticChannelPlant

    return AnalyticChannelPlant(ChannelModel(plant_robot(sc), channel_params(sc)), sc["control_dt_s"],
                                substeps=sc["analytic"]["substeps"], kernels=sc["kernels"])


def _mujoco(sc: Scenario) -> Plant:
    from snake_mj.robots.snake.mjcf import ChannelMJCF
    from snake_mj.robots.snake.plant.mujoco_channel import MujocoChannelPlant

    opts = ChannelMJCF(timestep=sc["physics_dt_s"], wall_friction=sc["mujoco"]["wall_friction"],
                       **solver_overrides(sc))
    return MujocoChannelPlant(plant_robot(sc), sc["control_dt_s"], channel=channel_params(sc), channel_mjcf=opts,
                              kernels=sc["kernels"])


def _context(sc: Scenario) -> ControlContext:
    return snake_context(sc, with_channel=True)


def _scene(sc: Scenario) -> dict[str, Any]:
    return {**snake_scene(sc), "channel_width_m": sc["channel"]["width_m"], "a_m": sc["channel"]["a_m"]}


def _render_model(sc: Scenario) -> RenderModel:
    from snake_mj.robots.snake.mjcf import build_channel
    from snake_mj.robots.snake.plant.mujoco import ChainPose

    robot, ch = robot_params(sc), channel_params(sc)
    return (lambda model, prefix="": ChainPose(model, robot, prefix)), lambda: build_channel(robot, ch)


def _match_mujoco(sc: Scenario) -> None:
    """Nothing when MuJoCo applies the wall law itself (``mujoco.wall_friction = "applied"``: the
    same law on both engines); the ``ratchet`` law for the book's when MuJoCo's cone realizes it
    (``"native"``)."""
    if sc.data["mujoco"]["wall_friction"] == "native" and sc.data["friction"]["wall"] == "book":
        sc.data["friction"]["wall"] = "ratchet"  # what MuJoCo's cone realizes of the book's law


def _validate(t: dict[str, Any]) -> None:
    """The snake's checks, then: the straight initial body (link ellipses of semi-axes l along, a
    across) lies between the walls x = 0 and x = width: a body started in a wall meets Hertz forces
    of kN and diverges."""
    snake_checks(t)
    n, l = t["robot"]["n"], t["robot"]["link_length_m"] / 2
    a, width = t["channel"]["a_m"], t["channel"]["width_m"]
    h, x = t["initial"]["heading_rad"], t["initial"]["p_m"][0]
    c, s = math.cos(h), math.sin(h)
    half = (n - 1) * l * abs(c) + math.hypot(l * c, a * s)  # the extreme link CM plus its ellipse's reach
    if not (x - half > 0 and x + half < width):
        raise ScenarioError("initial.p_m", f"bad value {t['initial']['p_m']!r}: the straight body at "
                            f"initial.heading_rad = {h:g} reaches x = {x - half:.4g} .. {x + half:.4g} m, outside the "
                            f"channel 0 .. {width:g} m (channel.width_m)")


CHANNEL: dict[str, Any] = {
    "width_m": 0.15, "a_m": 0.02, "modulus_pa": 0.05e6, "poisson": 0.49, "r_rub_m": 0.001,
    "mu_fric": 0.5, "mu_tau": 0.4, "k_con": 1000.0, "k_fric": 150.0, "eps_slip_mps": 1e-4,
    "damping": "link",
}
"""The default ``[channel]`` table."""

DEFAULTS: dict[str, Any] = {
    "robot": {"kind": "channel", "n": 10, "mass_kg": 1.0, "link_length_m": 0.2, "inertia_kgm2": 0.0026,
              "offset": "neck", "torque_limit_nm": math.inf, "contact": "point", "radius_m": 0.02},
    "channel": CHANNEL,
    "reference": {"heading_rad": math.pi / 2, "speed_mps": 0.07},
    "gait": {"alpha_rad": 0.35, "delta_rad": 1.048},
    "initial": {"heading_rad": math.pi / 2, "p_m": [CHANNEL["width_m"] / 2, 0.0]},
    "friction.schedule": "constant",
    # how MuJoCo realizes the wall friction: "applied" (the wall law as a force; realizes every
    # law) or "native" (MuJoCo's friction cone; only resists slip), see snake_mj.plant
    "mujoco.wall_friction": "applied",
    # MuJoCo's first-order step at 1 ms holds each wall force for the whole control period, as
    # the controller's cancellation assumes, and so reports a VHC error 5× below the converged
    # one (C8, 20 s: RMS ‖h‖ 0.0074 at 1 ms, 0.034 at 0.25 ms, 0.037 at 0.125 ms, analytic 0.038)
    "physics_dt_s": 0.00025,
}
"""The channel snake's changes to the common scenario tree (applied in this order)."""

SPEC = register(RobotSpec(
    name="channel", params=robot_params, task=_task, plants={"analytic": _analytic, "mujoco": _mujoco},
    context=_context, scene=_scene, render_model=_render_model, defaults=DEFAULTS, scene_style="snake",
    validate=_validate,
    # the stiffness rates of the channel model's wall contact and friction
    stiffness_keys=("channel.modulus_pa", "channel.poisson", "channel.a_m", "channel.mu_fric", "channel.k_fric",
                    "robot.mass_kg", "robot.inertia_kgm2", "robot.link_length_m", "control_dt_s"),
    matched_assumptions=_match_mujoco,
    auto_friction=lambda sc: sc["channel"]["mu_fric"],  # C8's nominal_mu_fric = "auto"
))
"""The channel snake's spec."""
