"""The book's controllers, one module per family, behind one interface (:mod:`controllers.base`).

Controllers use their own nominal model from :mod:`snake_mj.analytic` and never import MuJoCo or
a plant (``tests/test_controllers.py`` checks that importing this package leaves mujoco unloaded).
"""

from controllers.base import ControlContext, ControlOutput, Controller, ControllerWarning, Measurement
from controllers.baseline import BaselineController
from controllers.channel_baseline import ChannelBaselineController
from controllers.gait import GaitController

REGISTRY: dict[str, type[Controller]] = {
    c.kind: c for c in (GaitController, BaselineController, ChannelBaselineController)
}
"""Implemented controllers by scenario ``controller.kind``."""

PLANNED: dict[str, str] = {
    "smc": "C2 sliding-mode control (book §2.3)",
    "asmc": "C3 adaptive sliding-mode control (book §2.4)",
    "tdc": "C4 time-delayed control (book ch. 3)",
    "artdc": "C5 adaptive robust time-delayed control (book ch. 4)",
    "flat": "C6 flatness-based feedback (book §5.3-5.4)",
    "flat-arc": "C7 flatness-based adaptive robust control (book §5.5)",
    "channel-flat-arc": "C9 in-channel flatness-based adaptive robust control (book ch. 6)",
    "double-pendulum": "double pendulum VHC side example (book §1.4.2)",
    "wmr": "wheeled mobile robot flatness side example (book §5.2)",
}
"""Controller kinds the catalog names but this version does not implement yet."""

__all__ = ["PLANNED", "REGISTRY", "ControlContext", "ControlOutput", "Controller", "ControllerWarning",
           "Measurement"]
