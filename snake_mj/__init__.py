"""snake_mj: a MuJoCo benchmark for the control of planar snake robots.

The stable Python API (documented in the site's "Python API" page):

- :func:`snake_mj.run` runs a scenario and returns a :class:`snake_mj.Run` (its folder, metrics
  and time series), as ``snake-mj run`` does;
- the entry points of the studies that compose runs: :func:`snake_mj.experiments.compare.compare`,
  :func:`snake_mj.experiments.crosscheck.run`, :func:`snake_mj.experiments.leaderboard.run`,
  :func:`snake_mj.experiments.sweep.run`, :func:`snake_mj.experiments.study.run_study`,
  :func:`snake_mj.envs.load`, and the results pages of :func:`snake_mj.report.build`.

The package is arranged by role (the site's layout page has the picture): the core at the top
(:mod:`snake_mj.api`, :mod:`snake_mj.build`, :mod:`snake_mj.runner`, the protocol, state,
parameters and checks), the robots in :mod:`snake_mj.robots`, a run's outputs in
:mod:`snake_mj.outputs`, the executors in :mod:`snake_mj.parallel`, the studies in
:mod:`snake_mj.experiments`, the learning environments in :mod:`snake_mj.envs`, the results pages
in :mod:`snake_mj.report` and the commands in :mod:`snake_mj.cli`. The module paths of before
that arrangement still import, with a DeprecationWarning naming the new one (:mod:`snake_mj._moved`).

Importing this package does not import MuJoCo or numba (``run`` and ``Run`` are loaded on first
use); it only chooses MuJoCo's OpenGL backend (``MUJOCO_GL=egl`` unless the user set it, see
:mod:`snake_mj._gl`) so that any later import of MuJoCo renders off-screen, and names the cache
locators that make numba compile a kernel again when a module it imports changes
(:mod:`snake_mj._numba_cache`).
"""

from typing import Any

from snake_mj._gl import configure_gl as _configure_gl
from snake_mj._moved import install as _install_moved
from snake_mj._numba_cache import install as _install_numba_cache

__version__ = "0.1.0"
GL_BACKEND = _configure_gl()
_install_moved()  # the module paths of before the package was arranged by role, as warning aliases
_install_numba_cache()  # numba's cache compiles a kernel again when a module it imports changes

_LAZY = {"run": "snake_mj.api", "Run": "snake_mj.api"}
__all__ = ["GL_BACKEND", "Run", "__version__", "run"]


def __getattr__(name: str) -> Any:
    """``snake_mj.run`` and ``snake_mj.Run``, imported on first use (they pull in numpy and the builders)."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'snake_mj' has no attribute {name!r}")
