"""A robot kind declares itself: :class:`RobotSpec`, and the registry :mod:`snake_mj.build` reads.

A robot is one module (or package) that builds a :class:`RobotSpec` from its own builders and
registers it with :func:`register`, as each dm_control suite domain declares its ``SUITE``.
:mod:`snake_mj.build` then looks the scenario's ``robot.kind`` up here (:func:`robot_spec`) and
never names a robot kind. The built-in robots' spec modules (:data:`BUILTIN`) are imported on the
first lookup, not when this module is: importing it, or :mod:`controllers` (which imports the
robots' ``model`` modules), loads no spec, no plant and no MuJoCo. A spec's builders import their
plants, tasks and MuJoCo modules when called.

A spec also carries the kind's scenario defaults (its changes to the common tree of
:mod:`snake_mj.scenarios`), the value checks of its own tables, and the drawing style of its
scene (the figures and the rerun world of :mod:`snake_mj.outputs.figures` and :mod:`snake_mj.outputs.rerun_log`
are keyed by style, so that a new snake-like kind draws as ``"snake"``). A new robot kind is
then one spec module plus its name in :data:`BUILTIN` (or a :func:`register` call made before
the first scenario of that kind is loaded).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from snake_mj.errors import ScenarioError

if TYPE_CHECKING:
    from snake_mj.plant.base import Plant
    from snake_mj.protocol import ControlContext
    from snake_mj.scenario import Scenario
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
        defaults: the kind's changes to the common scenario tree (:data:`snake_mj.scenarios.COMMON`),
            applied in order as ``--set`` would make them: a top-level key sets or adds that key
            whole (a table replaces the common table), a dotted key ``table.key`` sets one key of a
            table. Its ``robot`` table names the kind.
        scene_style: how figures and the rerun world draw the scene (``"snake"``, ``"pendulum"``,
            ``"wheeled"``: the keys of :data:`snake_mj.outputs.figures.SCENE_FIGURES`); :func:`snake_mj.build.scene`
            writes it into the scene as ``style``.
        drops: the tables of the common tree the kind does not have (removed before ``defaults``).
        validate: the value checks of the kind's own keys in a resolved tree, made after the
            common ones (:func:`snake_mj.scenarios.validation.validate`), a ScenarioError naming
            the key; None: the common checks are all.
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
    defaults: Mapping[str, Any]
    scene_style: str
    drops: tuple[str, ...] = ()
    validate: Callable[[dict[str, Any]], None] | None = None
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


def scene_style(scene: Mapping[str, Any]) -> str:
    """The drawing style of a scene description (:func:`snake_mj.build.scene`): its ``style``; for
    a scene written before scenes carried one, its kind's; ``"snake"`` for a scene naming neither
    (the planar snake's, as a scene without a kind always was)."""
    if "style" in scene:
        return str(scene["style"])
    return robot_spec(str(scene["kind"])).scene_style if "kind" in scene else "snake"


__all__ = ["BUILTIN", "ROBOTS", "RenderModel", "RobotSpec", "register", "robot_spec", "robots", "scene_style"]
