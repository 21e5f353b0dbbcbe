"""The book's controllers, one module per family, behind one protocol (the values passed each
period in :mod:`snake_mj.protocol`, the base class in :mod:`controllers.base`; both re-exported here).

Controllers use their own nominal model from :mod:`snake_mj.analytic` (a side-example robot's from
its ``model`` module, e.g. :mod:`snake_mj.robots.wmr.model`) and never import MuJoCo or a plant
(``tests/test_runner_cli.py`` checks that importing this package leaves mujoco unloaded).
:func:`resolve` turns a scenario's ``controller.kind`` into a class: a registry name, or a user's
own ``Controller`` subclass given as ``"package.module:ClassName"`` or ``"path/to/file.py:ClassName"``.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from pathlib import Path

from controllers.base import ControlContext, Controller, ControllerWarning
from controllers.baseline import BaselineController
from controllers.channel_baseline import ChannelBaselineController
from controllers.double_pendulum import DoublePendulumVHCController
from controllers.flat import ChannelFlatARCController, FlatARCController, FlatController
from controllers.gait import GaitController
from controllers.policy import PolicyController
from controllers.smc import ASMCController, SMCController
from controllers.tdc import ARTDCController, TDCController
from controllers.wmr import WMRFlatController
from snake_mj.protocol import ControlOutput, Measurement, Reference, Signal

REGISTRY: dict[str, type[Controller]] = {
    c.kind: c for c in (GaitController, BaselineController, ChannelBaselineController, SMCController, ASMCController,
                   TDCController, ARTDCController, FlatController, FlatARCController, ChannelFlatARCController,
                   DoublePendulumVHCController, WMRFlatController, PolicyController)
}
"""Implemented controllers by scenario ``controller.kind``."""

class ControllerNotFound(LookupError):
    """``controller.kind`` names no registered controller and no importable ``module:Class``."""


def is_import_path(kind: str) -> bool:
    """Whether ``kind`` is a ``module:Class`` or ``file.py:Class`` reference (not a registry name)."""
    return ":" in kind


_FILE_ALIASES: dict[str, Path] = {}


def register_file(target: str, local: str | Path) -> None:
    """Load the controller file named ``target`` in a kind (``"target:Class"``) from ``local``.

    A Ray worker gets a copy of the driver's file through its runtime environment: the kind (and
    so the scenario and its run id) keeps the driver's path, this process reads the copy.

    Args:
        target: the file part of the kind, as written (``"path/to/file.py"``).
        local: where that file is in this process.
    """
    _FILE_ALIASES[target] = Path(local)


def _load_file(path: Path):
    name = f"snake_mj_user_{abs(hash(str(path.resolve())))}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ControllerNotFound(f"{path}: cannot be loaded as a Python module")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    try:
        spec.loader.exec_module(mod)
    except Exception:
        del sys.modules[name]
        raise
    return mod


def resolve(kind: str) -> type[Controller]:
    """The controller class for a ``controller.kind``.

    Args:
        kind: a registry name (``"baseline"``), ``"package.module:ClassName"`` (imported as
            ``python -m`` would: the current folder is on the path) or ``"path/to/file.py:ClassName"``.

    Raises:
        ControllerNotFound: unknown name, module, file or class, or not a ``Controller`` subclass.
    """
    if kind in REGISTRY:
        return REGISTRY[kind]
    if not is_import_path(kind):
        raise ControllerNotFound(f"unknown controller {kind!r}; known: {sorted(REGISTRY)} "
                                 "or 'package.module:ClassName' / 'path/to/file.py:ClassName'")
    target, _, cls_name = kind.rpartition(":")
    if not target or not cls_name:
        raise ControllerNotFound(f"{kind!r}: expected 'package.module:ClassName' or 'path/to/file.py:ClassName'")
    try:
        if target.endswith(".py"):
            path = _FILE_ALIASES.get(target, Path(target))
            if not path.is_file():
                raise ControllerNotFound(f"{kind!r}: file {target!r} not found")
            mod = _load_file(path)
        else:
            if "" not in sys.path and str(Path.cwd()) not in sys.path:
                sys.path.insert(0, str(Path.cwd()))  # as `python -m` does
            mod = importlib.import_module(target)
    except ControllerNotFound:
        raise
    except Exception as e:  # ImportError, or an error raised while importing the user's module
        raise ControllerNotFound(f"{kind!r}: cannot import {target!r} ({type(e).__name__}: {e})") from None
    cls = getattr(mod, cls_name, None)
    if cls is None:
        raise ControllerNotFound(f"{kind!r}: {target!r} has no attribute {cls_name!r}")
    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        raise ControllerNotFound(f"{kind!r}: {cls_name!r} is not a subclass of controllers.Controller")
    if not hasattr(cls, "Params"):
        raise ControllerNotFound(f"{kind!r}: {cls_name!r} declares no Params dataclass")
    return cls


__all__ = ["REGISTRY", "ControlContext", "ControlOutput", "Controller", "ControllerNotFound",
           "ControllerWarning", "Measurement", "Reference", "Signal", "is_import_path", "register_file", "resolve"]
