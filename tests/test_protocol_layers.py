"""The import layers of the protocol (issue 22, part 3): the loop, the tasks, the perturbations
and the robots' models, plants and tasks use :mod:`snake_mj.protocol` and never import the
controllers package; a side-example controller imports only its robot's model."""

from __future__ import annotations

import subprocess
import sys

import pytest

import controllers
import controllers.base
import snake_mj.protocol as protocol

WITHOUT_CONTROLLERS = ("snake_mj.protocol", "snake_mj.task", "snake_mj.perturb", "snake_mj.runner",
                       "snake_mj.robots.double_pendulum.model", "snake_mj.robots.double_pendulum.plant",
                       "snake_mj.robots.double_pendulum.task", "snake_mj.robots.wmr.model",
                       "snake_mj.robots.wmr.plant", "snake_mj.robots.wmr.task", "snake_mj.robots.spec",
                       "snake_mj.robots.snake.planar", "snake_mj.robots.snake.channel",
                       "snake_mj.robots.double_pendulum.spec", "snake_mj.robots.wmr.spec")
"""Modules that must import nothing of :mod:`controllers` (nor MuJoCo: only a robot's ``mujoco``
module and :mod:`snake_mj.plant.mujoco` load it). The robots' specs import both only inside
their builders."""


def _loaded_after(code: str) -> set[str]:
    """The module names loaded by a fresh interpreter after running ``code``."""
    r = subprocess.run([sys.executable, "-c", f"{code}\nimport sys\nprint('\\n'.join(sorted(sys.modules)))"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return set(r.stdout.split())


@pytest.mark.parametrize("module", WITHOUT_CONTROLLERS)
def test_module_imports_neither_controllers_nor_mujoco(module: str) -> None:
    loaded = _loaded_after(f"import {module}")
    assert module in loaded
    assert not {m for m in loaded if m == "controllers" or m.startswith("controllers.")}, \
        f"{module} imports the controllers package"
    assert "mujoco" not in loaded, f"{module} imports mujoco"


def test_controllers_import_only_the_robot_models() -> None:
    loaded = _loaded_after("import controllers")
    robots = {m for m in loaded if m.startswith("snake_mj.robots.")}
    assert {"snake_mj.robots.wmr.model", "snake_mj.robots.double_pendulum.model"} <= robots
    beyond = {m for m in robots if m.rsplit(".", 1)[-1] not in ("model", "wmr", "double_pendulum")}
    assert not beyond, f"importing controllers loads a robot's plant, task or MuJoCo module: {sorted(beyond)}"


@pytest.mark.parametrize("name", ["ControlOutput", "Measurement", "Reference", "Signal"])
def test_protocol_types_are_one_class_wherever_imported(name: str) -> None:
    # users' code imports them from controllers (README "Writing your own controller")
    assert getattr(controllers, name) is getattr(protocol, name)
    assert getattr(controllers.base, name) is getattr(protocol, name)
    assert getattr(protocol, name).__module__ == "snake_mj.protocol"
