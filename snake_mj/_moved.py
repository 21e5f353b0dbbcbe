"""Import paths that moved when the package was arranged by role, kept as aliases for a while.

``import snake_mj.leaderboard`` (and every other old path in :data:`MOVED`) still works: a finder
on ``sys.meta_path`` imports the new module, registers it under the old name too (one module
object under both names, so state and ``isinstance`` checks are shared) and warns with a
:class:`DeprecationWarning` that names the new path. A user's code and scripts that import the
old paths keep running; the warning says where to point them. New code imports the new paths.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings

MOVED = {
    "snake_mj.bench": "snake_mj.experiments.bench",
    "snake_mj.claims": "snake_mj.experiments.claims",
    "snake_mj.compare": "snake_mj.experiments.compare",
    "snake_mj.crosscheck": "snake_mj.experiments.crosscheck",
    "snake_mj.leaderboard": "snake_mj.experiments.leaderboard",
    "snake_mj.score": "snake_mj.experiments.score",
    "snake_mj.study": "snake_mj.experiments.study",
    "snake_mj.sweep": "snake_mj.experiments.sweep",
    "snake_mj.tune": "snake_mj.experiments.tune",
    "snake_mj.tune_output": "snake_mj.experiments.tune_output",
    "snake_mj.search_space": "snake_mj.experiments.search_space",
    "snake_mj.gains": "snake_mj.scenarios.gains",
    "snake_mj.runfolder": "snake_mj.outputs.runfolder",
    "snake_mj.metrics": "snake_mj.outputs.metrics",
    "snake_mj.figures": "snake_mj.outputs.figures",
    "snake_mj.rerun_log": "snake_mj.outputs.rerun_log",
    "snake_mj.render": "snake_mj.outputs.render",
    "snake_mj.provenance": "snake_mj.outputs.provenance",
    "snake_mj.report_md": "snake_mj.report.markdown",
    "snake_mj.report_pages": "snake_mj.report.pages",
    "snake_mj.gym_env": "snake_mj.envs.gym",
    "snake_mj.executor": "snake_mj.parallel.executor",
    "snake_mj.precompile": "snake_mj.parallel.precompile",
    "snake_mj.progress": "snake_mj.parallel.progress",
    "snake_mj.contact_fit": "snake_mj.robots.snake.contact_fit",
    "snake_mj.mjcf_builder": "snake_mj.robots.snake.mjcf",
    "snake_mj.plant.analytic": "snake_mj.robots.snake.plant.analytic",
    "snake_mj.plant.mujoco_planar": "snake_mj.robots.snake.plant.mujoco_planar",
    "snake_mj.plant.mujoco_channel": "snake_mj.robots.snake.plant.mujoco_channel",
}
"""Old module path → new module path (the old private ones, ``_cli_*`` and ``_executor_*``, are gone)."""


class _Alias(importlib.abc.Loader):
    def __init__(self, new: str) -> None:
        self.new = new

    def create_module(self, spec):
        return importlib.import_module(self.new)

    def exec_module(self, module) -> None:  # the new module is executed already
        pass


class MovedFinder(importlib.abc.MetaPathFinder):
    """Finds the old paths of :data:`MOVED` (and warns once per path and process)."""

    def find_spec(self, fullname, path=None, target=None):
        new = MOVED.get(fullname)
        if new is None:
            return None
        warnings.warn(f"{fullname} moved to {new}; import it from there (the old path is an alias that will go)",
                      DeprecationWarning, stacklevel=3)
        return importlib.util.spec_from_loader(fullname, _Alias(new))


def install() -> None:
    """Put the finder on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, MovedFinder) for f in sys.meta_path):
        sys.meta_path.append(MovedFinder())


__all__ = ["MOVED", "MovedFinder", "install"]
