"""Scenario → the snake's typed parameters, task, controller context and scene (both kinds).

Parameter errors become ScenarioErrors naming the scenario key (``robot.link_length_m``, not the
parameter's ``robot.half_length``).
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Any

from snake_mj.errors import ParameterError, ScenarioError
from snake_mj.params import ChannelParams, GaitParams, RobotParams
from snake_mj.perturb import initial_offsets, perturb_params
from snake_mj.schedules import FrictionSchedule
from snake_mj.state import BookState

if TYPE_CHECKING:
    from snake_mj.protocol import ControlContext
    from snake_mj.robots.snake.mjcf import PlanarMJCF
    from snake_mj.scenario import Scenario
    from snake_mj.task import Task


def robot_params(sc: Scenario) -> RobotParams:
    """Robot parameters from ``[robot]`` (full link length 2l in the file)."""
    r = sc["robot"]
    try:
        return RobotParams(n=r["n"], mass=r["mass_kg"], half_length=r["link_length_m"] / 2,
                           inertia=r["inertia_kgm2"], offset=r["offset"], torque_limit=r["torque_limit_nm"])
    except ParameterError as e:
        raise ScenarioError(_scenario_key(e.field), str(e)) from None


def _scenario_key(field: str) -> str:
    return {"robot.mass": "robot.mass_kg", "robot.half_length": "robot.link_length_m",
            "robot.inertia": "robot.inertia_kgm2", "robot.torque_limit": "robot.torque_limit_nm"}.get(field, field)


def channel_params(sc: Scenario) -> ChannelParams:
    """Channel parameters from ``[channel]`` and ``friction.wall`` (b = half link length)."""
    c = sc["channel"]
    try:
        return ChannelParams(a=c["a_m"], b=sc["robot"]["link_length_m"] / 2, width=c["width_m"],
                             modulus=c["modulus_pa"], poisson=c["poisson"], r_rub=c["r_rub_m"],
                             mu_fric=c["mu_fric"], mu_tau=c["mu_tau"], k_con=c["k_con"], k_fric=c["k_fric"],
                             wall_law=sc["friction"]["wall"], eps_slip=c["eps_slip_mps"], damping=c["damping"])
    except ParameterError as e:
        raise ScenarioError(e.field, str(e)) from None


def gait_params(sc: Scenario) -> GaitParams:
    """The serpenoid gait of ``[gait]``."""
    return GaitParams(alpha=sc["gait"]["alpha_rad"], delta=sc["gait"]["delta_rad"])


def schedule(sc: Scenario) -> FrictionSchedule:
    """The true ground friction schedule of ``[friction]``."""
    f = sc["friction"]
    try:
        return FrictionSchedule(f["schedule"], f["ct"], f["cn"], f["resample_s"], sc["seed"])
    except ParameterError as e:
        raise ScenarioError(e.field, str(e)) from None


def initial_state(sc: Scenario) -> BookState:
    """Straight body along ``initial.heading_rad`` at rest with its CM at ``initial.p_m``, with the
    seeded ``perturb.initial_*`` offsets of the heading and of each link angle when set."""
    ini = sc["initial"]
    st = BookState.straight(sc["robot"]["n"], ini["heading_rad"], tuple(ini["p_m"]))
    p = perturb_params(sc)
    if p.initial_heading_sd_rad > 0 or p.initial_posture_sd_rad > 0:
        st = BookState(st.theta + initial_offsets(p, sc["seed"], sc["robot"]["n"]), st.p, st.theta_dot, st.p_dot)
    return st


def plant_robot(sc: Scenario) -> RobotParams:
    """The true robot: ``[robot]`` with ``perturb.torque_limit_nm`` when it is tighter."""
    robot = robot_params(sc)
    lim = perturb_params(sc).torque_limit_nm
    return replace(robot, torque_limit=lim) if 0 < lim < robot.torque_limit else robot


def nominal_robot(sc: Scenario) -> RobotParams:
    """The controller's nominal robot: the true one with ``perturb.nominal_*_scale`` applied."""
    p = perturb_params(sc)
    r = robot_params(sc)
    return replace(r, mass=r.mass * p.nominal_mass_scale, inertia=r.inertia * p.nominal_inertia_scale,
                   half_length=r.half_length * p.nominal_length_scale)


def solver_overrides(sc: Scenario) -> dict[str, Any]:
    """``mujoco.solver`` and ``mujoco.iterations`` where set (``""`` / 0: the model's own)."""
    mj = sc["mujoco"]
    return {k: v for k, v in (("solver", mj["solver"]), ("iterations", mj["iterations"])) if v}


def planar_mjcf(sc: Scenario, with_solver: bool = True) -> PlanarMJCF:
    """The planar MJCF options of a scenario."""
    from snake_mj.robots.snake.mjcf import PlanarMJCF

    extra = solver_overrides(sc) if with_solver else {}
    return PlanarMJCF(contact=sc["robot"]["contact"], radius=sc["robot"]["radius_m"], timestep=sc["physics_dt_s"],
                      **extra)


def snake_task(sc: Scenario, cls: type[Task], **extra: Any) -> Task:
    """The snake task ``cls`` from the initial state and ``[reference]`` (``extra``: its own keywords)."""
    ref = sc["reference"]
    return cls(initial_state(sc), ref["heading_rad"], ref["speed_mps"], **extra)


def snake_context(sc: Scenario, with_channel: bool = False) -> ControlContext:
    """What a snake controller is told: the nominal robot, the gait, the period (and the channel's
    parameters)."""
    from snake_mj.protocol import ControlContext

    return ControlContext(robot=nominal_robot(sc), gait=gait_params(sc), control_dt=sc["control_dt_s"],
                          channel=channel_params(sc) if with_channel else None, kernels=sc["kernels"])


def snake_scene(sc: Scenario) -> dict[str, Any]:
    """The snake's part of the scene description (the reference heading and the link geometry)."""
    return {"heading_rad": sc["reference"]["heading_rad"], "half_length_m": sc["robot"]["link_length_m"] / 2,
            "radius_m": sc["robot"]["radius_m"], "n": sc["robot"]["n"]}


__all__ = ["channel_params", "gait_params", "initial_state", "nominal_robot", "planar_mjcf", "plant_robot",
           "robot_params", "schedule", "snake_context", "snake_scene", "snake_task", "solver_overrides"]
