"""A robot kind is one spec and one registration (:mod:`snake_mj.robots.spec`): a registered
kind's scenario file loads (its defaults and value checks from its spec) and builds without an
edit elsewhere, every shipped kind builds each engine its scenarios declare, figures and the
rerun world find a kind by its scene style (old scenes by their kind), and an unknown kind is a
ScenarioError naming ``robot.kind``."""

from __future__ import annotations

import copy
import re
from pathlib import Path

import pytest

import snake_mj.build as build
import snake_mj.outputs.figures as figures
import snake_mj.outputs.rerun_log as rerun_log
import snake_mj.scenarios as scenarios
import snake_mj.scenarios.validation as validation
from snake_mj.errors import ScenarioError
from snake_mj.robots import spec as registry
from snake_mj.robots.spec import RobotSpec, register, robot_spec, robots, scene_style
from snake_mj.scenario import Scenario
from snake_mj.scenarios import COMMON, ROBOT_KINDS, defaults, load

SHIPPED = ("planar", "channel", "double-pendulum", "wmr")


def _scenario(kind: str) -> Scenario:
    """A side example's default tree relabelled as robot kind ``kind``."""
    data = copy.deepcopy(defaults("wmr", "wmr"))
    data["name"], data["robot"]["kind"] = f"{kind}-test", kind
    return Scenario(data, "test")


DUMMY_DEFAULTS = {
    "duration_s": 2.0,
    "robot": {"kind": "test-dummy", "size_m": 1.0},
    "initial": {"x_m": 0.0},
    "mujoco.iterations": 7,
}


def _dummy_checks(t: dict) -> None:
    if t["robot"]["size_m"] <= 0:
        raise ScenarioError("robot.size_m", f"bad value {t['robot']['size_m']!r}: must be > 0")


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
                     defaults=DUMMY_DEFAULTS, scene_style="dummy-style",
                     drops=("gait", "friction", "analytic", "perturb"), validate=_dummy_checks,
                     matched_assumptions=lambda sc: sc.data.__setitem__("matched", True))
    register(spec)
    try:
        yield spec, made
    finally:
        del registry.ROBOTS[spec.name]


@pytest.fixture
def dummy_file(tmp_path: Path, dummy) -> Path:
    """A scenario file of the dummy kind: only its spec knows the kind."""
    path = tmp_path / "test-dummy-test.toml"
    path.write_text('[robot]\nkind = "test-dummy"\nsize_m = 0.5\n')
    return path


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


def test_a_kinds_defaults_are_the_common_tree_with_its_changes(dummy) -> None:
    want = copy.deepcopy(COMMON)
    for table in ("gait", "friction", "analytic", "perturb"):
        del want[table]
    want["duration_s"], want["robot"], want["initial"] = 2.0, DUMMY_DEFAULTS["robot"], DUMMY_DEFAULTS["initial"]
    want["mujoco"]["iterations"] = 7  # a dotted key sets one key of a common table
    got = defaults("test-dummy")
    assert got == want and list(got) == list(want)  # the common tree's key order: the resolved TOML's
    got["robot"]["size_m"] = 2.0
    assert DUMMY_DEFAULTS["robot"]["size_m"] == 1.0, "defaults() hands out a copy of the spec's tables"
    assert "test-dummy" in scenarios.ROBOT_KINDS and scenarios.ROBOT_KINDS == tuple(robots())


def test_a_kinds_scenario_file_loads_from_its_spec(dummy_file: Path) -> None:
    sc = load(str(dummy_file))
    assert sc.robot_kind == "test-dummy" and sc["robot"]["size_m"] == 0.5 and sc["mujoco"]["iterations"] == 7
    assert "gait" not in sc.data
    with pytest.raises(ScenarioError) as e:
        load(str(dummy_file), ["robot.size_m=-1.0"])  # the spec's own check
    assert e.value.key == "robot.size_m"
    with pytest.raises(ScenarioError) as e:
        load(str(dummy_file), ["gait.alpha_rad=0.3"])  # a table the kind drops
    assert e.value.key == "gait"
    with pytest.raises(ScenarioError) as e:
        load(str(dummy_file), ["log_dt_s=0.0015"])  # the common checks still run
    assert e.value.key == "log_dt_s"


def test_build_finds_a_registered_kind(dummy_file: Path, dummy) -> None:
    spec, made = dummy
    sc = load(str(dummy_file))
    assert build.make_task(sc) == ("task", "test-dummy-test")
    assert build.make_plant(sc, "analytic") == ("analytic", "test-dummy-test")
    assert build.make_context(sc) == ("context", "test-dummy-test")
    assert build.robot_params(sc) == ("params", "test-dummy-test")
    assert build.render_models(sc) == ("render", "test-dummy-test")
    assert build.scene(sc) == {"kind": "test-dummy", "style": "dummy-style", "scenario": "test-dummy-test",
                               "dummy": True}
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
                           scene=spec.scene, render_model=spec.render_model, defaults=spec.defaults,
                           scene_style=spec.scene_style))
    assert registry.ROBOTS["test-dummy"] is spec


@pytest.mark.parametrize("call", [build.make_task, build.make_context, build.scene,
                                  lambda sc: build.make_plant(sc, "analytic")])
def test_an_unknown_kind_names_the_key(call) -> None:
    with pytest.raises(ScenarioError, match="'no-such-robot'") as e:
        call(_scenario("no-such-robot"))
    assert e.value.key == "robot.kind"


def test_an_unknown_kind_in_a_scenario_file_names_the_key(tmp_path: Path) -> None:
    path = tmp_path / "x.toml"
    path.write_text('[robot]\nkind = "no-such-robot"\n')
    for call in (lambda: defaults("no-such-robot"), lambda: load(str(path))):
        with pytest.raises(ScenarioError, match="'no-such-robot'") as e:
            call()
        assert e.value.key == "robot.kind"


@pytest.mark.parametrize("kind", SHIPPED)
def test_every_kind_is_drawn_by_its_style(kind: str) -> None:
    style = robot_spec(kind).scene_style
    assert style in figures.SCENE_FIGURES and style in rerun_log.WORLDS
    new = build.scene(Scenario(defaults(kind), "test"))
    assert new["style"] == style
    old = {k: v for k, v in new.items() if k != "style"}  # a scene written before scenes carried a style
    assert scene_style(old) == style


def test_a_scene_naming_neither_style_nor_kind_is_the_snakes() -> None:
    assert scene_style({}) == "snake" == robot_spec(scenarios.DEFAULT_KIND).scene_style
    assert scene_style({"kind": "wmr", "style": "snake"}) == "snake"  # the style wins


@pytest.mark.parametrize("module", [build, figures, rerun_log, scenarios, validation])
def test_no_module_outside_the_specs_names_a_robot_kind(module) -> None:
    src = Path(module.__file__).read_text()
    if module is scenarios:  # the kind of a scenario that names none
        src = src.replace('DEFAULT_KIND = "planar"', "")
    for kind in robots():
        assert not re.search(rf"[\"']{re.escape(kind)}[\"']", src), f"{module.__name__} names the robot kind {kind!r}"
    assert "robot_kind ==" not in src and '["kind"] ==' not in src
