"""Scenario (data) → task, plant, controller, run configuration and scene description.

The only module that reads scenario keys: everything downstream sees typed parameters, a
:class:`snake_mj.task.Task`, a :class:`snake_mj.runner.RunConfig` and a scene dict. Errors name
the scenario key (exit 2 on the command line). Robot kinds, engines and tasks are looked up in
registries (:data:`TASK_BUILDERS`, :data:`PLANT_BUILDERS`), not chosen by ``if`` branches.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import fields, replace
from typing import Any

import numpy as np

from controllers import ControlContext, Controller, ControllerNotFound, resolve
from snake_mj.errors import ControlPeriodError, ParameterError, ScenarioError
from snake_mj.params import ChannelParams, GaitParams, GroundFriction, RobotParams
from snake_mj.perturb import Perturbation, PerturbParams, initial_offsets
from snake_mj.plant.base import Plant
from snake_mj.runner import RunConfig
from snake_mj.scenarios import Scenario
from snake_mj.schedules import FrictionSchedule
from snake_mj.state import BookState
from snake_mj.task import TASKS, Task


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
    return GaitParams(alpha=sc["gait"]["alpha_rad"], delta=sc["gait"]["delta_rad"])


def schedule(sc: Scenario) -> FrictionSchedule:
    f = sc["friction"]
    try:
        return FrictionSchedule(f["schedule"], f["ct"], f["cn"], f["resample_s"], sc["seed"])
    except ParameterError as e:
        raise ScenarioError(e.field, str(e)) from None


def perturb_params(sc: Scenario) -> PerturbParams:
    """The ``[perturb]`` table (all off by default, and for the side examples, which have no such
    table; see :mod:`snake_mj.perturb`)."""
    return PerturbParams(**sc.data.get("perturb", {}))


def make_perturbation(sc: Scenario) -> Perturbation | None:
    """The run's measurement and actuation perturbations, or None when none is set."""
    p = perturb_params(sc)
    return Perturbation(p, sc["seed"]) if p.acts_in_loop else None


def initial_state(sc: Scenario) -> BookState:
    """Straight body along ``initial.heading_rad`` at rest with its CM at ``initial.p_m``, with the
    seeded ``perturb.initial_*`` offsets of the heading and of each link angle when set."""
    ini = sc["initial"]
    st = BookState.straight(sc["robot"]["n"], ini["heading_rad"], tuple(ini["p_m"]))
    p = perturb_params(sc)
    if p.initial_heading_sd_rad > 0 or p.initial_posture_sd_rad > 0:
        st = BookState(st.theta + initial_offsets(p, sc["seed"], sc["robot"]["n"]), st.p, st.theta_dot, st.p_dot)
    return st


def run_config(sc: Scenario, duration_s: float | None = None) -> RunConfig:
    """Duration, control and logging periods, settling time."""
    return RunConfig(duration_s=sc["duration_s"] if duration_s is None else float(duration_s),
                     control_dt_s=sc["control_dt_s"], log_dt_s=sc["log_dt_s"], t_settle_s=sc["t_settle_s"])


# ----------------------------------------------------------------------------- tasks
def _snake_task(sc: Scenario, **extra: Any) -> Task:
    ref = sc["reference"]
    return TASKS[sc.robot_kind](initial_state(sc), ref["heading_rad"], ref["speed_mps"], **extra)


def _planar_task(sc: Scenario) -> Task:
    return _snake_task(sc, friction=schedule(sc), kappa=sc["friction"]["kappa"])


def _channel_task(sc: Scenario) -> Task:
    from snake_mj.analytic import ChannelModel

    return _snake_task(sc, geometry=ChannelModel(robot_params(sc), channel_params(sc)))


def pendulum_params(sc: Scenario):
    """The double pendulum's ``[robot]`` (:class:`snake_mj.robots.double_pendulum.model.PendulumParams`)."""
    from snake_mj.robots.double_pendulum.model import PendulumParams

    r = sc["robot"]
    try:
        return PendulumParams(mass=r["mass_kg"], length=r["link_length_m"], gravity=r["gravity_mps2"],
                              torque_limit=r["torque_limit_nm"])
    except ParameterError as e:
        raise ScenarioError(e.field, str(e)) from None


def wmr_params(sc: Scenario):
    """The wheeled robot's ``[robot]`` (:class:`snake_mj.robots.wmr.model.WMRParams`)."""
    from snake_mj.robots.wmr.model import WMRParams

    r = sc["robot"]
    try:
        return WMRParams(**{f: r[key] for f, key in WMRParams.KEYS.items()})
    except ParameterError as e:
        raise ScenarioError(e.field, str(e)) from None


def _pendulum_task(sc: Scenario) -> Task:
    from snake_mj.robots.double_pendulum.model import DoublePendulumModel, VHCReference
    from snake_mj.robots.double_pendulum.task import DoublePendulumTask

    params = pendulum_params(sc)
    ini = sc["initial"]
    q, qd = np.array(ini["theta_rad"], float), np.array(ini["theta_dot_radps"], float)
    return DoublePendulumTask(DoublePendulumModel(params).state(q, qd),
                              VHCReference(sc["reference"]["vhc_amplitude_rad"]), params)


def _wmr_task(sc: Scenario) -> Task:
    from snake_mj.robots.wmr.task import WMRTask

    ini = sc["initial"]
    try:
        return WMRTask(sc["reference"]["trajectory"], tuple(ini["error_m"]), ini["heading_error_rad"])
    except ParameterError as e:
        raise ScenarioError(e.field, str(e)) from None


TASK_BUILDERS: dict[str, Callable[[Scenario], Task]] = {
    "planar": _planar_task, "channel": _channel_task, "double-pendulum": _pendulum_task, "wmr": _wmr_task}
"""Robot kind → the task of a scenario."""


def make_task(sc: Scenario) -> Task:
    """The scenario's task (initial state, reference, friction schedule, errors, metrics)."""
    return TASK_BUILDERS[sc.robot_kind](sc)


# ----------------------------------------------------------------------------- plants
def _analytic_planar(sc: Scenario) -> Plant:
    from snake_mj.analytic import PlanarModel
    from snake_mj.plant.analytic import AnalyticPlanarPlant

    robot = plant_robot(sc)
    a = sc["analytic"]
    try:
        fr = GroundFriction(law=a["friction_law"], eps_v=a["eps_v"])
        model = PlanarModel(robot, fr, contact_s=a["contact_s"] or None)
    except ParameterError as e:
        raise ScenarioError(f"analytic.{e.field.split('.')[-1]}", str(e)) from None
    return AnalyticPlanarPlant(model, sc["control_dt_s"], substeps=a["substeps"], kappa=sc["friction"]["kappa"],
                               kernels=sc["kernels"])


def _analytic_channel(sc: Scenario) -> Plant:
    from snake_mj.analytic import ChannelModel
    from snake_mj.plant.analytic import AnalyticChannelPlant

    return AnalyticChannelPlant(ChannelModel(plant_robot(sc), channel_params(sc)), sc["control_dt_s"],
                                substeps=sc["analytic"]["substeps"], kernels=sc["kernels"])


def _solver_overrides(sc: Scenario) -> dict[str, Any]:
    mj = sc["mujoco"]
    return {k: v for k, v in (("solver", mj["solver"]), ("iterations", mj["iterations"])) if v}  # "" / 0: model's


def planar_mjcf(sc: Scenario, with_solver: bool = True):
    """The planar MJCF options of a scenario."""
    from snake_mj.mjcf_builder import PlanarMJCF

    extra = _solver_overrides(sc) if with_solver else {}
    return PlanarMJCF(contact=sc["robot"]["contact"], radius=sc["robot"]["radius_m"], timestep=sc["physics_dt_s"],
                      **extra)


def _mujoco_planar(sc: Scenario) -> Plant:
    from snake_mj.plant.mujoco_planar import MujocoPlanarPlant

    return MujocoPlanarPlant(plant_robot(sc), sc["control_dt_s"], planar=planar_mjcf(sc), kappa=sc["friction"]["kappa"],
                             kernels=sc["kernels"])


def _mujoco_channel(sc: Scenario) -> Plant:
    from snake_mj.mjcf_builder import ChannelMJCF
    from snake_mj.plant.mujoco_channel import MujocoChannelPlant

    opts = ChannelMJCF(timestep=sc["physics_dt_s"], wall_friction=sc["mujoco"]["wall_friction"],
                       **_solver_overrides(sc))
    return MujocoChannelPlant(plant_robot(sc), sc["control_dt_s"], channel=channel_params(sc), channel_mjcf=opts,
                              kernels=sc["kernels"])


def _analytic_pendulum(sc: Scenario) -> Plant:
    from snake_mj.robots.double_pendulum.plant import AnalyticDoublePendulumPlant

    return AnalyticDoublePendulumPlant(pendulum_params(sc), sc["control_dt_s"], sc["analytic"]["substeps"])


def _mujoco_pendulum(sc: Scenario) -> Plant:
    from snake_mj.robots.double_pendulum.mujoco import MujocoDoublePendulumPlant

    return MujocoDoublePendulumPlant(pendulum_params(sc), sc["control_dt_s"], sc["physics_dt_s"])


def _analytic_wmr(sc: Scenario) -> Plant:
    from snake_mj.robots.wmr.plant import AnalyticWMRPlant

    return AnalyticWMRPlant(wmr_params(sc), sc["control_dt_s"])


def _mujoco_wmr(sc: Scenario) -> Plant:
    from snake_mj.robots.wmr.mujoco import MujocoWMRPlant

    return MujocoWMRPlant(wmr_params(sc), sc["control_dt_s"], sc["physics_dt_s"])


PLANT_BUILDERS: dict[tuple[str, str], Callable[[Scenario], Plant]] = {
    ("planar", "analytic"): _analytic_planar,
    ("channel", "analytic"): _analytic_channel,
    ("planar", "mujoco"): _mujoco_planar,
    ("channel", "mujoco"): _mujoco_channel,
    ("double-pendulum", "analytic"): _analytic_pendulum,
    ("double-pendulum", "mujoco"): _mujoco_pendulum,
    ("wmr", "analytic"): _analytic_wmr,
    ("wmr", "mujoco"): _mujoco_wmr,
}
"""(robot kind, engine) → plant builder."""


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


NOMINAL_FRICTION_KEYS = ("nominal_ct", "nominal_cn", "nominal_mu_fric")
"""Controller keys that ``perturb.nominal_friction_scale`` multiplies (C8's ``"auto"``: the channel's μ_fric)."""


def make_plant(sc: Scenario, engine: str) -> Plant:
    """The analytic or MuJoCo plant of a scenario."""
    if engine not in sc["engines"]:
        raise ScenarioError("engine", f"{engine!r} is not supported by scenario {sc.name!r} "
                            f"(engines: {sc['engines']})")
    builder = PLANT_BUILDERS.get((sc.robot_kind, engine))
    if builder is None:
        raise ScenarioError("engine", f"no {engine!r} plant for robot kind {sc.robot_kind!r}")
    try:
        return builder(sc)
    except ControlPeriodError as e:
        raise ScenarioError("control_dt_s", str(e)) from None
    except ParameterError as e:
        keys = STIFFNESS_KEYS.get(sc.robot_kind, ()) if e.field == "analytic.substeps" else ()
        inputs = ", ".join(f"{k} = {_value(sc, k)!r}" for k in keys)
        raise ScenarioError(e.field, str(e) + (f"; the keys that set it: {inputs}" if inputs else "")) from None


STIFFNESS_KEYS: dict[str, tuple[str, ...]] = {
    "planar": ("friction.ct", "friction.cn", "friction.kappa", "analytic.eps_v", "robot.mass_kg",
               "robot.inertia_kgm2", "analytic.contact_s", "control_dt_s"),
    "channel": ("channel.modulus_pa", "channel.poisson", "channel.a_m", "channel.mu_fric", "channel.k_fric",
                "robot.mass_kg", "robot.inertia_kgm2", "robot.link_length_m", "control_dt_s"),
}
"""Robot kind → the keys its analytic plant's automatic substep count depends on (the stiffness
rates of :meth:`snake_mj.analytic.PlanarModel.stiffness_rate` and of the channel model), named
when the count is refused."""


def _value(sc: Scenario, dotted: str) -> Any:
    node: Any = sc.data
    for part in dotted.split("."):
        node = node[part]
    return node


# ----------------------------------------------------------------------------- controllers
def controller_class(kind: str) -> type[Controller]:
    """The controller class of a ``controller.kind`` (error naming the key)."""
    try:
        return resolve(kind)
    except ControllerNotFound as e:
        raise ScenarioError("controller.kind", str(e)) from None


def make_controller(sc: Scenario) -> Controller:
    """The scenario's controller with its ``[controller]`` parameters (unknown keys are errors)."""
    kind = sc.controller_kind
    cls = controller_class(kind)
    if sc.robot_kind not in cls.robot_kinds:
        raise ScenarioError("controller.kind", f"{kind!r} does not drive a {sc.robot_kind!r} robot "
                            f"(it drives {list(cls.robot_kinds)})")
    values: dict[str, Any] = {k: v for k, v in sc["controller"].items() if k != "kind"}
    types = {f.name: str(f.type) for f in fields(cls.Params)}
    for k, v in values.items():
        if k not in types:
            raise ScenarioError(f"controller.{k}", f"unknown key for controller {kind!r} (keys: {sorted(types)})")
        if isinstance(v, float) and not math.isfinite(v):
            raise ScenarioError(f"controller.{k}", f"bad value {v!r}: must be finite")
        if isinstance(v, list) and types[k] in ("float", "int"):
            raise ScenarioError(f"controller.{k}", f"bad value {v!r}: must be a number")
    scale = perturb_params(sc).nominal_friction_scale
    if scale != 1.0:
        for k in NOMINAL_FRICTION_KEYS:
            if k in types:
                v = values.get(k, getattr(cls.Params(), k))
                if v == "auto":
                    v = sc["channel"]["mu_fric"]
                values[k] = float(v) * scale
    try:
        params = cls.Params(**values)
    except (ValueError, TypeError) as e:
        raise ScenarioError("controller", str(e)) from None
    ctx = CONTEXT_BUILDERS[sc.robot_kind](sc)
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        try:
            return cls(ctx, params)
        except (ValueError, TypeError, ParameterError) as e:
            raise ScenarioError("controller", f"{kind!r} rejected its parameters: {e}") from None


def _snake_context(sc: Scenario) -> ControlContext:
    return ControlContext(robot=nominal_robot(sc), gait=gait_params(sc), control_dt=sc["control_dt_s"],
                          channel=channel_params(sc) if sc.robot_kind == "channel" else None, kernels=sc["kernels"])


CONTEXT_BUILDERS: dict[str, Callable[[Scenario], ControlContext]] = {
    "planar": _snake_context, "channel": _snake_context,
    "double-pendulum": lambda sc: ControlContext(None, None, sc["control_dt_s"], model=pendulum_params(sc)),
    "wmr": lambda sc: ControlContext(None, None, sc["control_dt_s"], model=wmr_params(sc)),
}
"""Robot kind → what its controllers are told (the nominal model; the side examples' nominal
parameters are the true ones: the book studies no mismatch there)."""


# ----------------------------------------------------------------------------- descriptions
def _snake_scene(sc: Scenario) -> dict[str, Any]:
    meta: dict[str, Any] = {"heading_rad": sc["reference"]["heading_rad"],
                            "half_length_m": sc["robot"]["link_length_m"] / 2, "radius_m": sc["robot"]["radius_m"],
                            "n": sc["robot"]["n"]}
    if sc.robot_kind == "channel":
        meta.update(channel_width_m=sc["channel"]["width_m"], a_m=sc["channel"]["a_m"])
    return meta


SCENE_BUILDERS: dict[str, Callable[[Scenario], dict[str, Any]]] = {
    "planar": _snake_scene, "channel": _snake_scene,
    "double-pendulum": lambda sc: {"link_length_m": sc["robot"]["link_length_m"],
                                   "vhc_amplitude_rad": sc["reference"]["vhc_amplitude_rad"]},
    "wmr": lambda sc: {"trajectory": sc["reference"]["trajectory"], "track_m": sc["robot"]["track_m"],
                       "wheel_radius_m": sc["robot"]["wheel_radius_m"]},
}
"""Robot kind → its part of the scene description."""


def scene(sc: Scenario) -> dict[str, Any]:
    """What figures, recordings and videos need to know about the scene (JSON-ready)."""
    return {"kind": sc.robot_kind, "scenario": sc.name, **SCENE_BUILDERS[sc.robot_kind](sc)}


def run_info(sc: Scenario, engine: str) -> dict[str, Any]:
    """Labels of a run for its metrics (scenario, engine, controller, seed, options; the snake's
    offset, κ and perturbations only where the robot has them)."""
    return {"scenario": sc.name, "engine": engine, "controller": sc.controller_kind, "seed": sc["seed"],
            "offset": sc["robot"].get("offset"), "kappa": sc.data.get("friction", {}).get("kappa"),
            "robot_kind": sc.robot_kind, "control_dt_s": sc["control_dt_s"], "scenario_file": sc.to_toml(),
            "scene": scene(sc), "perturb": perturb_params(sc).active}


def matched_assumptions(sc: Scenario) -> Scenario:
    """The analytic engine set to MuJoCo's assumptions (the engine cross-check): Coulomb ellipse
    with contact points matching the MJCF geometry on flat ground; in the channel nothing when
    MuJoCo applies the wall law itself (``mujoco.wall_friction = "applied"``: the same law on both
    engines), the ``ratchet`` law for the book's when MuJoCo's cone realizes it (``"native"``); the
    side examples' models already match (nothing to set).
    Modifies and returns ``sc``."""
    if sc.robot_kind == "planar":
        a = sc.data["analytic"]
        a["friction_law"] = "coulomb"
        r = sc.data["robot"]
        a["contact_s"] = 0.0 if r["contact"] == "point" else r["link_length_m"] / 2 - r["radius_m"]
    elif sc.robot_kind == "channel" and sc.data["mujoco"]["wall_friction"] == "native" \
            and sc.data["friction"]["wall"] == "book":
        sc.data["friction"]["wall"] = "ratchet"  # what MuJoCo's cone realizes of the book's law
    return sc


def _planar_root(sc: Scenario):
    from snake_mj.mjcf_builder import build_planar
    from snake_mj.plant.mujoco import ChainPose

    robot, opts = robot_params(sc), planar_mjcf(sc, with_solver=False)
    return (lambda model, prefix="": ChainPose(model, robot, prefix)), lambda: build_planar(robot, opts)


def _channel_root(sc: Scenario):
    from snake_mj.mjcf_builder import build_channel
    from snake_mj.plant.mujoco import ChainPose

    robot, ch = robot_params(sc), channel_params(sc)
    return (lambda model, prefix="": ChainPose(model, robot, prefix)), lambda: build_channel(robot, ch)


def _pendulum_root(sc: Scenario):
    from snake_mj.robots.double_pendulum.mujoco import PendulumPose, build_double_pendulum

    params = pendulum_params(sc)
    return (lambda model, prefix="": PendulumPose(model, params, prefix)), lambda: build_double_pendulum(params)


def _wmr_root(sc: Scenario):
    from snake_mj.robots.wmr.model import pose_reference
    from snake_mj.robots.wmr.mujoco import WMRPose, build_wmr

    params = wmr_params(sc)
    traj = sc["reference"]["trajectory"]
    path = [(r.x, r.y) for r in (pose_reference(traj, t) for t in np.arange(0.0, sc["duration_s"], 0.25))]
    return (lambda model, prefix="": WMRPose(model, params, prefix)), lambda: build_wmr(params, reference_path=path)


MODEL_BUILDERS: dict[str, Callable[[Scenario], tuple[Callable[..., Any], Callable[[], Any]]]] = {
    "planar": _planar_root, "channel": _channel_root, "double-pendulum": _pendulum_root, "wmr": _wmr_root}
"""Robot kind → (pose writer factory ``(model, prefix) → writer`` with ``write(qpos, state)``,
factory of a fresh MJCF root), for posing a run's model in a video."""


def render_models(sc: Scenario) -> tuple[Callable[..., Any], Callable[[], Any]]:
    """(pose writer factory, factory of a fresh MJCF root) for posing a run's model in a video."""
    return MODEL_BUILDERS[sc.robot_kind](sc)


__all__ = [
    "CONTEXT_BUILDERS", "SCENE_BUILDERS", "MODEL_BUILDERS", "pendulum_params", "wmr_params",
    "NOMINAL_FRICTION_KEYS", "PLANT_BUILDERS", "TASK_BUILDERS", "channel_params", "controller_class",
    "gait_params", "initial_state", "make_perturbation", "nominal_robot", "perturb_params", "plant_robot",
    "make_controller", "make_plant", "make_task", "matched_assumptions", "render_models", "robot_params",
    "run_config", "run_info", "scene", "schedule",
]
