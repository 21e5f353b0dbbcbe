"""Scenario (data) → one :class:`Assembly` of a run: plant, controller, task, run settings, labels
and perturbation.

With the robots' specs (:mod:`snake_mj.robots.spec`), the only module that reads scenario keys:
everything downstream sees typed parameters, a :class:`snake_mj.task.Task`, a
:class:`snake_mj.runner.RunConfig` and a scene dict. Errors name the scenario key (exit 2 on the
command line). The robot kind's task, plants, controller context, scene and video model come
from its :class:`snake_mj.robots.spec.RobotSpec`, looked up by ``robot.kind`` once per call
(:func:`assemble` makes the whole run from one lookup): this module names no robot kind.

Every run is assembled here, by :func:`assemble`, and run by :func:`snake_mj.runner.run_loop`; the
single-part builders (:func:`make_plant`, :func:`make_controller`, ...) are for the tests and the
tools that need one part.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import fields
from typing import Any

from controllers import Controller
from snake_mj.errors import ControlPeriodError, ParameterError, ScenarioError
from snake_mj.perturb import Perturbation, perturb_params
from snake_mj.plant.base import Plant
from snake_mj.protocol import ControlContext
from snake_mj.robots.spec import RenderModel, RobotSpec, robot_spec
from snake_mj.runner import Assembly, RunConfig
from snake_mj.scenario import Scenario
from snake_mj.scenarios import controller_class
from snake_mj.task import Task


def assemble(sc: Scenario, engine: str, duration_s: float | None = None) -> Assembly:
    """The whole run of scenario ``sc`` on ``engine`` (``duration_s``: instead of the scenario's),
    from one lookup of its robot kind's spec; errors name the scenario key."""
    spec = robot_spec(sc.robot_kind)
    plant, controller = _plant(sc, spec, engine), _controller(sc, spec)
    info = _run_info(sc, spec, engine) | {"speed_gain": controller.speed_gain_value()}
    return Assembly(plant=plant, controller=controller, task=spec.task(sc), config=run_config(sc, duration_s),
                    info=info, perturbation=make_perturbation(sc))


def robot_params(sc: Scenario) -> Any:
    """The typed parameters of ``[robot]`` (the snake's :class:`snake_mj.params.RobotParams`, a
    side example's own; a ScenarioError naming the key when one is bad)."""
    return robot_spec(sc.robot_kind).params(sc)


def make_perturbation(sc: Scenario) -> Perturbation | None:
    """The run's measurement and actuation perturbations, or None when none is set."""
    p = perturb_params(sc)
    return Perturbation(p, sc["seed"]) if p.acts_in_loop else None


def run_config(sc: Scenario, duration_s: float | None = None) -> RunConfig:
    """Duration, control and logging periods, settling time."""
    return RunConfig(duration_s=sc["duration_s"] if duration_s is None else float(duration_s),
                     control_dt_s=sc["control_dt_s"], log_dt_s=sc["log_dt_s"], t_settle_s=sc["t_settle_s"])


def make_task(sc: Scenario) -> Task:
    """The scenario's task (initial state, reference, friction schedule, errors, metrics)."""
    return robot_spec(sc.robot_kind).task(sc)


def make_plant(sc: Scenario, engine: str) -> Plant:
    """The analytic or MuJoCo plant of a scenario."""
    return _plant(sc, robot_spec(sc.robot_kind), engine)


def _plant(sc: Scenario, spec: RobotSpec, engine: str) -> Plant:
    if engine not in sc["engines"]:
        raise ScenarioError("engine", f"{engine!r} is not supported by scenario {sc.name!r} "
                            f"(engines: {sc['engines']})")
    builder = spec.plants.get(engine)
    if builder is None:
        raise ScenarioError("engine", f"no {engine!r} plant for robot kind {sc.robot_kind!r}")
    try:
        return builder(sc)
    except ControlPeriodError as e:
        raise ScenarioError("control_dt_s", str(e)) from None
    except ParameterError as e:
        keys = spec.stiffness_keys if e.field == "analytic.substeps" else ()
        inputs = ", ".join(f"{k} = {_value(sc, k)!r}" for k in keys)
        raise ScenarioError(e.field, str(e) + (f"; the keys that set it: {inputs}" if inputs else "")) from None


NOMINAL_FRICTION_KEYS = ("nominal_ct", "nominal_cn", "nominal_mu_fric")
"""Controller keys that ``perturb.nominal_friction_scale`` multiplies (``"auto"``: the robot spec's
:attr:`~snake_mj.robots.spec.RobotSpec.auto_friction`, C8's channel μ_fric)."""


def _value(sc: Scenario, dotted: str) -> Any:
    node: Any = sc.data
    for part in dotted.split("."):
        node = node[part]
    return node


# ----------------------------------------------------------------------------- controllers
def make_controller(sc: Scenario) -> Controller:
    """The scenario's controller with its ``[controller]`` parameters (unknown keys are errors)."""
    return _controller(sc, robot_spec(sc.robot_kind))


def _controller(sc: Scenario, spec: RobotSpec) -> Controller:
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
                    v = _auto_friction(sc, spec, k)
                values[k] = float(v) * scale
    try:
        params = cls.Params(**values)
    except (ValueError, TypeError) as e:
        raise ScenarioError("controller", str(e)) from None
    ctx = spec.context(sc)
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        try:
            return cls(ctx, params)
        except (ValueError, TypeError, ParameterError) as e:
            raise ScenarioError("controller", f"{kind!r} rejected its parameters: {e}") from None


def _auto_friction(sc: Scenario, spec: RobotSpec, key: str) -> float:
    auto = spec.auto_friction
    if auto is None:
        raise ScenarioError(f"controller.{key}", f"'auto' stands for no friction of a {sc.robot_kind!r} robot")
    return auto(sc)


def make_context(sc: Scenario) -> ControlContext:
    """What the scenario's controller is told (its robot kind's nominal model)."""
    return robot_spec(sc.robot_kind).context(sc)


# ----------------------------------------------------------------------------- descriptions
def scene(sc: Scenario) -> dict[str, Any]:
    """What figures, recordings and videos need to know about the scene (JSON-ready): the robot
    kind, its drawing style (:attr:`~snake_mj.robots.spec.RobotSpec.scene_style`), the scenario's
    name and the kind's own description."""
    return _scene(sc, robot_spec(sc.robot_kind))


def _scene(sc: Scenario, spec: RobotSpec) -> dict[str, Any]:
    return {"kind": sc.robot_kind, "style": spec.scene_style, "scenario": sc.name, **spec.scene(sc)}


def run_info(sc: Scenario, engine: str) -> dict[str, Any]:
    """Labels of a run for its metrics (scenario, engine, controller, seed, options; the snake's
    offset, κ and perturbations only where the robot has them)."""
    return _run_info(sc, robot_spec(sc.robot_kind), engine)


def _run_info(sc: Scenario, spec: RobotSpec, engine: str) -> dict[str, Any]:
    return {"scenario": sc.name, "engine": engine, "controller": sc.controller_kind, "seed": sc["seed"],
            "offset": sc["robot"].get("offset"), "kappa": sc.data.get("friction", {}).get("kappa"),
            "robot_kind": sc.robot_kind, "control_dt_s": sc["control_dt_s"], "scenario_file": sc.to_toml(),
            "scene": _scene(sc, spec), "perturb": perturb_params(sc).active}


def matched_assumptions(sc: Scenario) -> Scenario:
    """The analytic engine set to MuJoCo's assumptions (the engine cross-check), by the robot
    kind's :attr:`~snake_mj.robots.spec.RobotSpec.matched_assumptions` (the side examples' models
    already match: nothing to set). Modifies and returns ``sc``."""
    match = robot_spec(sc.robot_kind).matched_assumptions
    if match is not None:
        match(sc)
    return sc


def render_models(sc: Scenario) -> RenderModel:
    """(pose writer factory, factory of a fresh MJCF root) for posing a run's model in a video."""
    return robot_spec(sc.robot_kind).render_model(sc)


__all__ = [
    "NOMINAL_FRICTION_KEYS", "Assembly", "assemble", "controller_class", "make_context", "make_controller",
    "make_perturbation", "make_plant", "make_task", "matched_assumptions", "perturb_params", "render_models",
    "robot_params", "run_config", "run_info", "scene",
]
