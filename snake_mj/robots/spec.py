"""A robot kind declares itself: :class:`RobotSpec`, and the registry :mod:`snake_mj.build` reads.

A robot is one module (or package) that builds a :class:`RobotSpec` from its own builders and
registers it with :func:`register`, as each dm_control suite domain declares its ``SUITE``.
:mod:`snake_mj.build` then looks the scenario's ``robot.kind`` up here (:func:`robot_spec`) and
never names a robot kind. The built-in robots' spec modules (:data:`BUILTIN`) are imported on the
first lookup, not when this module is: importing it, or :mod:`controllers` (which imports the
robots' ``model`` modules), loads no spec, no plant and no MuJoCo. A spec's builders import their
plants, tasks and MuJoCo modules when called.

A new robot kind is then one spec module plus its name in :data:`BUILTIN` (or a :func:`register`
call made before the first scenario of that kind is built), and its scenario defaults in
:mod:`snake_mj.scenarios`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from snake_mj.errors import ScenarioError

if TYPE_CHECKING:
    from controllers import ControlContext
    from snake_mj.plant.base import Plant
    from snake_mj.scenarios import Scenario
    from snake_mj.task import Task

RenderModel = tuple[Callable[..., Any], Callable[[], Any]]
"""(pose writer factory ``(model, prefix) → writer`` with ``write(qpos, state)``, factory of a
fresh MJCF root), for posing a run's model in a video."""


@dataclass(frozen=True)
class RobotSpec:
    """What :mod:`snake_mj.build` needs to make one robot kind's run from a scenario.

    Attributes:
        name: the robot kind (the scenario's ``robot.kind``).
        params: the typed parameters of ``[robot]`` (a ScenarioError naming the key when bad).
        task: the task (initial state, reference, errors, metrics).
        plants: engine (``"analytic"``, ``"mujoco"``) → its plant builder.
        context: what the robot's controllers are told (the nominal model).
        scene: the robot's part of the scene description (JSON-ready, for figures and videos).
        render_model: (pose writer factory, MJCF root factory) for a video (:data:`RenderModel`).
        stiffness_keys: the keys the analytic plant's automatic substep count depends on, named
            when the count is refused.
        matched_assumptions: sets the analytic engine to MuJoCo's assumptions in a scenario tree
            (the engine cross-check), in place; None where the two models already match.
        auto_friction: the true friction coefficient a controller's nominal friction key set to
            ``"auto"`` stands for (scaled by ``perturb.nominal_friction_scale``); None: no such key.
    """

    name: str
    params: Callable[[Scenario], Any]
    task: Callable[[Scenario], Task]
    plants: Mapping[str, Callable[[Scenario], Plant]]
    context: Callable[[Scenario], ControlContext]
    scene: Callable[[Scenario], dict[str, Any]]
    render_model: Callable[[Scenario], RenderModel]
    stiffness_keys: tuple[str, ...] = ()
    matched_assumptions: Callable[[Scenario], None] | None = None
    auto_friction: Callable[[Scenario], float] | None = None


ROBOTS: dict[str, RobotSpec] = {}
"""Robot kind → its spec, in registration order (:func:`robots` fills in the built-in ones)."""

BUILTIN = ("snake_mj.robots.snake.planar", "snake_mj.robots.snake.channel", "snake_mj.robots.double_pendulum.spec",
           "snake_mj.robots.wmr.spec")
"""The modules that register the shipped robot kinds (imported by :func:`robots`)."""


def register(spec: RobotSpec) -> RobotSpec:
    """Add a robot kind to the registry and return its spec (a module's ``SPEC = register(...)``).

    Raises:
        ValueError: another spec is registered under the same name.
    """
    known = ROBOTS.get(spec.name)
    if known is not None and known is not spec:
        raise ValueError(f"robot kind {spec.name!r} is registered already")
    ROBOTS[spec.name] = spec
    return spec


def robots() -> dict[str, RobotSpec]:
    """Every registered robot kind → its spec (the built-in ones imported on the first call)."""
    for module in BUILTIN:
        importlib.import_module(module)  # a module registers once: later imports are dict lookups
    return ROBOTS


def robot_spec(kind: str) -> RobotSpec:
    """The spec of robot kind ``kind``.

    Raises:
        ScenarioError: naming ``robot.kind`` when no robot of that kind is registered.
    """
    spec = robots().get(kind)
    if spec is None:
        raise ScenarioError("robot.kind", f"no robot kind {kind!r} is registered (kinds: {sorted(ROBOTS)})")
    return spec


__all__ = ["BUILTIN", "ROBOTS", "RenderModel", "RobotSpec", "register", "robot_spec", "robots"]
