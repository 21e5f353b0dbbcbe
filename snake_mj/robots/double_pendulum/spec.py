"""The robot kind ``"double-pendulum"``: its scenario keys → parameters, task, plants, scene."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from snake_mj.checks import side_example_checks
from snake_mj.errors import ParameterError, ScenarioError
from snake_mj.robots.double_pendulum.model import PendulumParams
from snake_mj.robots.spec import RenderModel, RobotSpec, register

if TYPE_CHECKING:
    from snake_mj.plant.base import Plant
    from snake_mj.protocol import ControlContext
    from snake_mj.scenario import Scenario
    from snake_mj.task import Task


def pendulum_params(sc: Scenario) -> PendulumParams:
    """The double pendulum's ``[robot]``."""
    r = sc["robot"]
    try:
        return PendulumParams(mass=r["mass_kg"], length=r["link_length_m"], gravity=r["gravity_mps2"],
                              torque_limit=r["torque_limit_nm"])
    except ParameterError as e:
        raise ScenarioError(e.field, str(e)) from None


def _task(sc: Scenario) -> Task:
    from snake_mj.robots.double_pendulum.model import DoublePendulumModel, VHCReference
    from snake_mj.robots.double_pendulum.task import DoublePendulumTask

    params = pendulum_params(sc)
    ini = sc["initial"]
    q, qd = np.array(ini["theta_rad"], float), np.array(ini["theta_dot_radps"], float)
    return DoublePendulumTask(DoublePendulumModel(params).state(q, qd),
                              VHCReference(sc["reference"]["vhc_amplitude_rad"]), params)


def _analytic(sc: Scenario) -> Plant:
    from snake_mj.robots.double_pendulum.plant import AnalyticDoublePendulumPlant

    return AnalyticDoublePendulumPlant(pendulum_params(sc), sc["control_dt_s"], sc["analytic"]["substeps"])


def _mujoco(sc: Scenario) -> Plant:
    from snake_mj.robots.double_pendulum.mujoco import MujocoDoublePendulumPlant

    return MujocoDoublePendulumPlant(pendulum_params(sc), sc["control_dt_s"], sc["physics_dt_s"])


def _context(sc: Scenario) -> ControlContext:
    """The nominal parameters are the true ones: the book studies no mismatch here."""
    from snake_mj.protocol import ControlContext

    return ControlContext(None, None, sc["control_dt_s"], model=pendulum_params(sc))


def _scene(sc: Scenario) -> dict[str, Any]:
    return {"link_length_m": sc["robot"]["link_length_m"], "vhc_amplitude_rad": sc["reference"]["vhc_amplitude_rad"]}


def _render_model(sc: Scenario) -> RenderModel:
    from snake_mj.robots.double_pendulum.mujoco import PendulumPose, build_double_pendulum

    params = pendulum_params(sc)
    return (lambda model, prefix="": PendulumPose(model, params, prefix)), lambda: build_double_pendulum(params)


DROPS = ("gait", "friction", "analytic", "perturb")
"""The snake's tables of the common scenario tree (no gait, ground friction or perturbations; its
own ``analytic`` table in :data:`DEFAULTS`)."""

DEFAULTS: dict[str, Any] = {
    # book §1.4.2: unit point masses on unit massless links, q(0) = [π/2, 0], VHC θ1 = sin(2θ2)/4
    "duration_s": 10.0, "t_settle_s": 5.0,
    "robot": {"kind": "double-pendulum", "mass_kg": 1.0, "link_length_m": 1.0, "gravity_mps2": 9.81,
              "torque_limit_nm": math.inf},
    "initial": {"theta_rad": [math.pi / 2, 0.0], "theta_dot_radps": [0.0, 0.0]},
    "reference": {"vhc_amplitude_rad": 0.25},
    "analytic": {"substeps": 1},
}
"""The double pendulum's changes to the common scenario tree: its robot, initial state, reference
and analytic tables replace the snake's."""

SPEC = register(RobotSpec(
    name="double-pendulum", params=pendulum_params, task=_task, plants={"analytic": _analytic, "mujoco": _mujoco},
    context=_context, scene=_scene, render_model=_render_model, defaults=DEFAULTS, scene_style="pendulum",
    drops=DROPS, validate=side_example_checks,
))
"""The double pendulum's spec (its two models already match: no cross-check assumptions to set)."""
