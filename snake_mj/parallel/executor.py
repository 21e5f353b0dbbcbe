"""The one place that runs many independent jobs: this process, a local process pool, or Ray.

Studies, the leaderboard and sweeps submit their runs here; a job that raises, or whose worker
process dies, becomes a result with its reason (``status = "failed"``), never a lost batch.

Jobs are module-level functions returning a JSON-ready dict; results come back in submission
order, and each one is also passed, as soon as its job finishes, to the caller's ``on_result``
(on the driver; the commands' progress, :mod:`snake_mj.parallel.progress`). A job that writes a run
folder is given ``dests`` (one final folder per item): it is then called as ``fn(item, folder)``
with an empty temporary folder to fill, and the executor puts that folder in place atomically
(written under ``.tmp-<name>-<pid>`` beside the destination, then renamed), so that an
interrupted batch leaves complete run folders only.

- :class:`LocalExecutor` (``--executor local``, the default; :mod:`snake_mj.parallel.local`):
  ``workers`` processes of a :class:`concurrent.futures.ProcessPoolExecutor` (this process when
  1). Each process writes its own folders. A worker process that dies (``os._exit``, a signal,
  the OOM killer) breaks the pool: the jobs that were in flight are run again one at a time, so
  that only the job that kills its process is recorded as failed (``worker process died``), and
  the batch goes on in a new pool.
- :class:`RayExecutor` (``--executor ray``, the optional extra ``pip install -e '.[ray]'``;
  :mod:`snake_mj.parallel.ray_executor`, the only import of ``ray``): one Ray task per job (1 CPU, no
  Ray-level retries: the callers retry failed runs once themselves). ``address=None`` starts a
  local Ray with ``num_cpus=workers``; ``"auto"`` or ``"HOST:PORT"`` joins an existing cluster
  (``workers`` then caps the jobs in flight, by default the cluster's CPUs). A worker fills its
  folder in its own temporary directory and returns ``{relative path: bytes}`` with its row; the
  driver writes the run folders. A user's own controller module (``controller.kind =
  "pkg.mod:Class"`` or ``"path/to/file.py:Class"``) reaches the workers through the job's
  runtime environment (``py_modules``); the kind string itself, and so the scenario and its run
  id, stay those of the driver. snake_mj and its dependencies must be installed on every node
  (the sweep checks the workers' code revision against the driver's).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from snake_mj.errors import ScenarioError
from snake_mj.parallel.local import LocalExecutor, OnResult, check_workers, write_folder
from snake_mj.parallel.ray_executor import RAY_INSTALL, RayExecutor, ship_controllers

EXECUTORS = ("local", "ray")
"""The names ``--executor`` accepts."""

Executor = LocalExecutor | RayExecutor


def make_executor(kind: str = "local", workers: int | None = None, address: str | None = None,
                  controllers: Iterable[str] = ()) -> Executor:
    """The executor named by ``--executor`` (use it as a context manager: Ray is shut down at the end).

    Args:
        kind: ``"local"`` or ``"ray"``.
        workers: see :class:`LocalExecutor` and :class:`RayExecutor`.
        address: Ray only: the cluster to join.
        controllers: Ray only: the controller kinds the jobs use (user modules are shipped).

    Raises:
        ScenarioError: an unknown kind, a bad worker count, ``--address`` without Ray, or Ray missing.
    """
    check_settings(kind, workers, address)
    if kind == "local":
        return LocalExecutor(workers)
    return RayExecutor(workers, address, controllers)


def check_settings(kind: str, workers: int | None, address: str | None) -> None:
    """Raise :class:`ScenarioError` for an unknown executor, a bad worker count or ``--address``
    without Ray (what :func:`make_executor` checks; sweeps and boards call it before any run, even
    when every run is skipped)."""
    if kind not in EXECUTORS:
        raise ScenarioError(f"--executor {kind}", f"expected one of {list(EXECUTORS)}")
    check_workers(workers)
    if kind == "local" and address is not None:
        raise ScenarioError(f"--address {address}", "only with --executor ray")


def run_all(fn: Callable[[Any], dict[str, Any]], items: Iterable[Any], workers: int = 1,
            on_result: OnResult = None) -> list[dict[str, Any]]:
    """``[fn(item) for item in items]`` on ``workers`` local processes when > 1; an exception
    inside ``fn`` gives ``{"status": "failed", "reason": ...}``; ``on_result`` gets each row as it comes."""
    return LocalExecutor(max(1, workers)).map(fn, items, on_result=on_result)


__all__ = ["EXECUTORS", "RAY_INSTALL", "Executor", "LocalExecutor", "RayExecutor", "check_settings", "make_executor",
           "run_all", "ship_controllers", "write_folder"]
