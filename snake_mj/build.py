"""Scenario (data) → parameters, plant, controller and friction schedule.

The only place where scenario keys are turned into objects; everything downstream sees typed
parameters. Errors name the scenario key (exit 2 on the command line).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import fields
from typing import Any


from controllers import PLANNED, REGISTRY, ControlContext, Controller
from snake_mj.errors import ParameterError, ScenarioError
from snake_mj.params import ChannelParams, GaitParams, GroundFriction, RobotParams
from snake_mj.plant_base import AnalyticPlant, Plant
from snake_mj.scenarios import Scenario
from snake_mj.schedules import FrictionSchedule
from snake_mj.state import BookState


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
                             wall_law=sc["friction"]["wall"], eps_slip=c["eps_slip_mps"])
    except ParameterError as e:
        raise ScenarioError(e.field, str(e)) from None


def gait_params(sc: Scenario) -> GaitParams:
    return GaitParams(alpha=sc["gait"]["alpha_rad"], delta=sc["gait"]["delta_rad"])


def schedule(sc: Scenario) -> FrictionSchedule:
    f = sc["friction"]
    try:
        return FrictionSchedule(f["schedule"], f["ct"], f["cn"], f["resample_s"], sc["seed"])
    except ParameterError as e:
        raise ScenarioError(e.field, str(e)) from None


def initial_state(sc: Scenario) -> BookState:
    """Straight body along ``initial.heading_rad`` at rest with its CM at ``initial.p_m``."""
    ini = sc["initial"]
    return BookState.straight(sc["robot"]["n"], ini["heading_rad"], tuple(ini["p_m"]))


def make_plant(sc: Scenario, engine: str) -> Plant:
    """The analytic or MuJoCo plant of a scenario."""
    if engine not in sc["engines"]:
        raise ScenarioError("engine", f"{engine!r} is not supported by scenario {sc.name!r} "
                            f"(engines: {sc['engines']})")
    robot = robot_params(sc)
    dt = sc["control_dt_s"]
    kappa = sc["friction"]["kappa"]
    if engine == "analytic":
        from snake_mj.analytic import ChannelModel, PlanarModel

        a = sc["analytic"]
        if sc.robot_kind == "channel":
            model = ChannelModel(robot, channel_params(sc))
        else:
            try:
                fr = GroundFriction(law=a["friction_law"], eps_v=a["eps_v"])
                model = PlanarModel(robot, fr, contact_s=a["contact_s"] or None)
            except ParameterError as e:
                raise ScenarioError(f"analytic.{e.field.split('.')[-1]}", str(e)) from None
        return AnalyticPlant(model, dt, substeps=a["substeps"], kappa=kappa)
    from snake_mj.errors import ControlPeriodError
    from snake_mj.mjcf_builder import PlanarMJCF
    from snake_mj.plant import MujocoPlant

    mj = sc["mujoco"]
    extra = {k: v for k, v in (("solver", mj["solver"]), ("iterations", mj["iterations"])) if v}  # "" / 0: model's
    try:
        if sc.robot_kind == "channel":
            from snake_mj.mjcf_builder import ChannelMJCF

            ch = channel_params(sc)
            opts = ChannelMJCF(timestep=sc["physics_dt_s"], **extra)
            return MujocoPlant("channel", robot, dt, channel=ch, channel_mjcf=opts, kappa=kappa)
        opts = PlanarMJCF(contact=sc["robot"]["contact"], radius=sc["robot"]["radius_m"],
                          timestep=sc["physics_dt_s"], **extra)
        return MujocoPlant("planar", robot, dt, planar=opts, kappa=kappa)
    except ControlPeriodError as e:
        raise ScenarioError("control_dt_s", str(e)) from None
    except ParameterError as e:
        raise ScenarioError(e.field, str(e)) from None


def make_controller(sc: Scenario) -> Controller:
    """The scenario's controller with its ``[controller]`` parameters."""
    kind = sc.controller_kind
    if kind in PLANNED:
        raise ScenarioError("controller.kind", f"{kind!r} ({PLANNED[kind]}) is not implemented yet")
    cls = REGISTRY[kind]
    if sc.robot_kind not in cls.robot_kinds:
        raise ScenarioError("controller.kind", f"{kind!r} does not drive a {sc.robot_kind!r} robot")
    values: dict[str, Any] = {k: v for k, v in sc["controller"].items() if k != "kind"}
    names = {f.name for f in fields(cls.Params)}
    try:
        params = cls.Params(**{k: v for k, v in values.items() if k in names})
    except ValueError as e:
        raise ScenarioError("controller", str(e)) from None
    for k, v in values.items():
        if isinstance(v, float) and not math.isfinite(v):
            raise ScenarioError(f"controller.{k}", f"bad value {v!r}: must be finite")
    ctx = ControlContext(
        robot=robot_params(sc), gait=gait_params(sc), heading_ref=sc["reference"]["heading_rad"],
        speed_ref=sc["reference"]["speed_mps"], control_dt=sc["control_dt_s"],
        channel=channel_params(sc) if sc.robot_kind == "channel" else None,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        return cls(ctx, params)


__all__ = ["channel_params", "gait_params", "initial_state", "make_controller", "make_plant", "robot_params",
           "schedule"]
