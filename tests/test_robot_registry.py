"""A robot kind is one spec and one registration (:mod:`snake_mj.robots.spec`): build finds a
registered kind without an edit of its own, every shipped kind builds each engine its scenarios
declare, and an unknown kind is a ScenarioError naming ``robot.kind``."""

from __future__ import annotations

import copy
import re
from pathlib import Path

import pytest

import snake_mj.build as build
from snake_mj.errors import ScenarioError
from snake_mj.robots import spec as registry
from snake_mj.robots.spec import RobotSpec, register, robot_spec, robots
from snake_mj.scenarios import ROBOT_KINDS, Scenario, defaults

SHIPPED = ("planar", "channel", "double-pendulum", "wmr")


def _scenario(kind: str) -> Scenario:
    """A side example's default tree relabelled as robot kind ``kind``."""
    data = copy.deepcopy(defaults("wmr", "wmr"))
    data["name"], data["robot"]["kind"] = f"{kind}-test", kind
    return Scenario(data, "test")


@pytest.fixture
def dummy():
    """A registered robot kind whose builders return labelled sentinels."""
    made: list[str] = []

    def builder(label):
        def build_it(sc):
            made.append(label)
            return (label, sc.name)
        return build_it

    spec = RobotSpec(name="test-dummy", params=builder("params"), task=builder("task"),
                     plants={"analytic": builder("analytic")}, context=builder("context"),
                     scene=lambda sc: {"dummy": True}, render_model=builder("render"),
                     matched_assumptions=lambda sc: sc.data.__setitem__("matched", True))
    register(spec)
    try:
        yield spec, made
    finally:
        del registry.ROBOTS[spec.name]


def test_the_shipped_kinds_are_registered_under_their_names() -> None:
    specs = robots()
    assert set(SHIPPED) <= set(specs) and set(ROBOT_KINDS) <= set(specs)
    for name, spec in specs.items():
        assert spec.name == name


@pytest.mark.parametrize("kind", SHIPPED)
def test_each_kind_has_a_plant_for_every_engine_its_scenarios_declare(kind: str) -> None:
    engines = defaults(kind)["engines"]
    plants = list(robot_spec(kind).plants)
    assert set(engines) <= set(plants), f"{kind}: engines {engines}, plants {plants}"


def test_build_finds_a_registered_kind(dummy) -> None:
    spec, made = dummy
    sc = _scenario("test-dummy")
    assert build.make_task(sc) == ("task", "test-dummy-test")
    assert build.make_plant(sc, "analytic") == ("analytic", "test-dummy-test")
    assert build.make_context(sc) == ("context", "test-dummy-test")
    assert build.robot_params(sc) == ("params", "test-dummy-test")
    assert build.render_models(sc) == ("render", "test-dummy-test")
    assert build.scene(sc) == {"kind": "test-dummy", "scenario": "test-dummy-test", "dummy": True}
    assert build.matched_assumptions(sc).data["matched"] is True
    assert made == ["task", "analytic", "context", "params", "render"]
    with pytest.raises(ScenarioError, match="no 'mujoco' plant for robot kind 'test-dummy'") as e:
        build.make_plant(sc, "mujoco")  # declared by the scenario, not by the spec
    assert e.value.key == "engine"


def test_a_second_spec_under_a_registered_name_is_refused(dummy) -> None:
    spec, _ = dummy
    register(spec)  # the same spec again (a module imported twice) is no change
    with pytest.raises(ValueError, match="test-dummy"):
        register(RobotSpec(name="test-dummy", params=spec.params, task=spec.task, plants={}, context=spec.context,
                           scene=spec.scene, render_model=spec.render_model))
    assert registry.ROBOTS["test-dummy"] is spec


@pytest.mark.parametrize("call", [build.make_task, build.make_context, build.scene,
                                  lambda sc: build.make_plant(sc, "analytic")])
def test_an_unknown_kind_names_the_key(call) -> None:
    with pytest.raises(ScenarioError, match="'no-such-robot'") as e:
        call(_scenario("no-such-robot"))
    assert e.value.key == "robot.kind"


def test_build_names_no_robot_kind() -> None:
    src = Path(build.__file__).read_text()
    for kind in robots():
        assert not re.search(rf"[\"']{re.escape(kind)}[\"']", src), f"snake_mj/build.py names the robot kind {kind!r}"
    assert "robot_kind ==" not in src
