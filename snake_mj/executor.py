"""The one place that runs many independent jobs: this process, a local process pool, or Ray.

Studies, the leaderboard and sweeps submit their runs here; a job that raises, or whose worker
process dies, becomes a result with its reason (``status = "failed"``), never a lost batch.

Jobs are module-level functions returning a JSON-ready dict; results come back in submission
order, and each one is also passed, as soon as its job finishes, to the caller's ``on_result``
(on the driver; the commands' progress, :mod:`snake_mj.progress`). A job that writes a run
folder is given ``dests`` (one final folder per item): it is then called as ``fn(item, folder)``
with an empty temporary folder to fill, and the executor puts that folder in place atomically
(written under ``.tmp-<name>-<pid>`` beside the destination, then renamed), so that an
interrupted batch leaves complete run folders only.

- :class:`LocalExecutor` (``--executor local``, the default): ``workers`` processes of a
  :class:`concurrent.futures.ProcessPoolExecutor` (this process when 1). Each process writes its
  own folders. A worker process that dies (``os._exit``, a signal, the OOM killer) breaks the pool:
  the jobs that were in flight are run again one at a time, so that only the job that kills its
  process is recorded as failed (``worker process died``), and the batch goes on in a new pool.
- :class:`RayExecutor` (``--executor ray``, the optional extra ``pip install -e '.[ray]'``; the only
  import of ``ray``): one Ray task per job (1 CPU, no Ray-level retries: the callers retry failed
  runs once themselves). ``address=None`` starts a local Ray with ``num_cpus=workers``;
  ``"auto"`` or ``"HOST:PORT"`` joins an existing cluster (``workers`` then caps the jobs in flight,
  by default the cluster's CPUs). A worker fills its folder in its own temporary directory and
  returns ``{relative path: bytes}`` with its row; the driver writes the run folders. A user's own
  controller module (``controller.kind = "pkg.mod:Class"`` or ``"path/to/file.py:Class"``) reaches
  the workers through the job's runtime environment (``py_modules``); the kind string itself, and
  so the scenario and its run id, stay those of the driver. snake_mj and its dependencies must be
  installed on every node (the sweep checks the workers' code revision against the driver's).
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import re
import shutil
import socket
import sys
import tempfile
import traceback
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

from snake_mj.errors import ScenarioError

EXECUTORS = ("local", "ray")
"""The names ``--executor`` accepts."""

RAY_INSTALL = "pip install -e '.[ray]'"
"""How to get the optional Ray extra (named in the error when ray is missing)."""

_ADDRESS = re.compile(r"^(auto|(ray://)?[A-Za-z0-9_.\-\[\]:]+:\d{1,5})$")

Job = Callable[..., dict[str, Any]]
OnResult = Callable[[dict[str, Any]], Any] | None
"""Called on the driver with each job's row as the job finishes (in finishing order)."""


def _failed(reason: str, tb: str = "") -> dict[str, Any]:
    row: dict[str, Any] = {"status": "failed", "reason": reason}
    if tb:
        row["traceback"] = tb
    return row


def _call(fn: Job, item: Any, folder: Path | None) -> tuple[dict[str, Any], bool]:
    """``fn(item)`` or ``fn(item, folder)`` and whether it raised (then a failed row with its reason)."""
    try:
        return (fn(item) if folder is None else fn(item, folder)), False
    except Exception as e:  # a failing job is a row with its reason
        return _failed(f"{type(e).__name__}: {e}", traceback.format_exc()), True


def _tmp_beside(dest: Path) -> Path:
    """The temporary name of ``dest`` while it is being written (same folder, so the rename is atomic)."""
    return dest.parent / f".tmp-{dest.name}-{os.getpid()}"


def _put_in_place(tmp: Path, dest: Path) -> None:
    """Rename the filled ``tmp`` to ``dest``, replacing an earlier (failed) attempt."""
    if dest.exists():
        shutil.rmtree(dest)
    os.replace(tmp, dest)


def _local_job(args: tuple[Job, Any, str | None]) -> dict[str, Any]:
    """One job in a local process; with a destination, its folder is written and renamed here."""
    fn, item, dest = args
    if dest is None:
        return _call(fn, item, None)[0]
    final = Path(dest)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp_beside(final)
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    row, raised = _call(fn, item, tmp)
    if raised:  # no folder
        shutil.rmtree(tmp, ignore_errors=True)
    else:
        _put_in_place(tmp, final)
    return row


def write_folder(dest: Path, files: dict[str, bytes]) -> None:
    """Write a run folder from ``{relative path: bytes}`` on the driver, atomically."""
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp_beside(dest)
    shutil.rmtree(tmp, ignore_errors=True)
    for rel, data in files.items():
        if Path(rel).is_absolute() or ".." in Path(rel).parts:  # never outside the run folder
            raise ValueError(f"{rel!r}: not a path inside the run folder")
        p = tmp / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
    tmp.mkdir(parents=True, exist_ok=True)  # an empty run
    _put_in_place(tmp, dest)


def _check_workers(workers: int | None) -> None:
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise ScenarioError(f"--workers {workers}", "must be a whole number >= 1")


class LocalExecutor:
    """``workers`` local processes (this process when 1); see the module docstring.

    Args:
        workers: processes in the pool (default 1).
    """

    kind = "local"

    def __init__(self, workers: int | None = 1) -> None:
        _check_workers(workers)
        self.workers = workers or 1

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        """Nothing to release (a pool lives for one :meth:`map`)."""

    def map(self, fn: Job, items: Iterable[Any], dests: Sequence[str | Path] | None = None,
            on_result: OnResult = None) -> list[dict[str, Any]]:
        """Run ``fn`` on every item; see the module docstring.

        Args:
            fn: a module-level job, ``fn(item)`` or, with ``dests``, ``fn(item, folder)``.
            items: the jobs' arguments (picklable).
            dests: the final run folder of each item, or None when the jobs write nothing.
            on_result: called with each row as its job finishes.

        Returns:
            One row per item, in order.
        """
        items = list(items)
        ds = [str(d) for d in dests] if dests is not None else [None] * len(items)
        if len(ds) != len(items):
            raise ValueError(f"{len(ds)} destinations for {len(items)} jobs")
        jobs = [(fn, it, d) for it, d in zip(items, ds, strict=True)]
        report = on_result or (lambda row: None)
        if self.workers <= 1:  # in this process (a job that kills it ends the batch; finished folders stay)
            rows = []
            for j in jobs:
                rows.append(_local_job(j))
                report(rows[-1])
            return rows
        return _pool_map(jobs, self.workers, report)


def _pool_map(jobs: list[tuple[Job, Any, str | None]], workers: int,
              report: Callable[[dict[str, Any]], Any]) -> list[dict[str, Any]]:
    """The jobs on a process pool, at most ``workers`` in flight; a pool broken by a dying
    process is replaced, and the jobs in flight at that moment are run again alone, so that the
    one that kills its process is found and recorded as failed. ``report`` gets each row as it comes."""
    results: list[dict[str, Any] | None] = [None] * len(jobs)
    queue = list(range(len(jobs)))
    while queue:
        suspects: list[int] = []
        pool = ProcessPoolExecutor(max_workers=min(workers, len(queue)))
        try:
            flying: dict[Future, int] = {}
            while queue or flying:
                while queue and len(flying) < workers:
                    i = queue.pop(0)
                    flying[pool.submit(_local_job, jobs[i])] = i
                done, _ = wait(flying, return_when=FIRST_COMPLETED)
                broken = False
                for f in done:
                    i = flying.pop(f)
                    try:
                        results[i] = f.result()
                        report(results[i])
                    except BrokenProcessPool:
                        suspects.append(i)
                        broken = True
                if broken:  # every job still in flight is lost with the pool
                    suspects += [flying.pop(f) for f in list(flying)]
                    break
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
        for i in sorted(suspects):  # alone, each in its own process: only the killer fails
            with ProcessPoolExecutor(max_workers=1) as solo:
                try:
                    results[i] = solo.submit(_local_job, jobs[i]).result()
                except BrokenProcessPool as e:
                    results[i] = _failed(f"worker process died (BrokenProcessPool: {e})")
            report(results[i])
            dest = jobs[i][2]
            if dest is not None:  # what the dead processes left half-written
                for stale in Path(dest).parent.glob(f".tmp-{Path(dest).name}-*"):
                    shutil.rmtree(stale, ignore_errors=True)
    return [r if r is not None else _failed("no result") for r in results]


# ------------------------------------------------------------------------------------------ Ray
def _import_ray():
    try:
        import ray
    except ImportError as e:
        raise ScenarioError("--executor ray", f"Ray is not installed ({e}); install the extra: {RAY_INSTALL}") from None
    return ray


def _ray_job(fn: Job, item: Any, with_folder: bool, aliases: dict[str, str]) -> tuple[dict[str, Any], dict | None]:
    """One job in a Ray worker: the user's controller files registered at their shipped copies,
    the folder filled in a local temporary directory and returned as ``{relative path: bytes}``."""
    if aliases:
        from controllers import register_file

        for target, module in aliases.items():
            spec = importlib.util.find_spec(module)
            if spec is not None and spec.origin:
                register_file(target, spec.origin)
    if not with_folder:
        return _call(fn, item, None)[0], None
    with tempfile.TemporaryDirectory(prefix="snake-mj-run-") as d:
        row, raised = _call(fn, item, Path(d))
        if raised:  # no folder
            return row, None
        files = {p.relative_to(d).as_posix(): p.read_bytes() for p in sorted(Path(d).rglob("*")) if p.is_file()}
    return row, files


def _installed(path: Path) -> bool:
    return any(part in ("site-packages", "dist-packages") for part in path.parts)


def ship_controllers(kinds: Iterable[str], staging: Path) -> tuple[list[str], dict[str, str]]:
    """What a Ray runtime environment must carry for the user controllers among ``kinds``.

    A ``path/to/file.py:Class`` file is copied to ``staging`` under a unique module name and
    shipped as that module (the worker maps the kind's path to its copy); a ``pkg.mod:Class``
    whose top-level package or module is not installed (found through the current folder or
    ``sys.path`` only) is shipped as it is. snake_mj, the book's controllers and installed
    packages are not shipped.

    Args:
        kinds: controller kinds (registry names are ignored).
        staging: a folder for the copies of controller files.

    Returns:
        ``py_modules`` entries and ``{file target as written in the kind: module name}``.
    """
    modules: list[str] = []
    aliases: dict[str, str] = {}
    for kind in sorted(set(kinds)):
        target, _, cls = kind.rpartition(":")
        if not target or not cls:
            continue
        if target.endswith(".py"):
            src = Path(target)
            if not src.is_file():
                continue  # the run fails with the loader's own message
            name = "snake_mj_user_" + hashlib.sha256(str(src.resolve()).encode()).hexdigest()[:16]
            staging.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, staging / f"{name}.py")
            modules.append(str(staging / f"{name}.py"))
            aliases[target] = name
            continue
        top = target.split(".")[0]
        if top in ("snake_mj", "controllers"):
            continue
        if "" not in sys.path and str(Path.cwd()) not in sys.path:
            sys.path.insert(0, str(Path.cwd()))  # as the loader does (`python -m`)
        try:
            spec = importlib.util.find_spec(top)
        except (ImportError, ValueError):
            spec = None
        if spec is None:
            continue  # the run fails with the loader's own message
        if spec.submodule_search_locations:
            locs = list(spec.submodule_search_locations)
            where = Path(locs[0]) if len(locs) == 1 else None
        else:
            where = Path(spec.origin) if spec.origin and spec.origin.endswith(".py") else None
        if where is not None and not _installed(where) and str(where) not in modules:
            modules.append(str(where))
    return modules, aliases


def _check_reachable(address: str | None, timeout_s: float = 5.0) -> None:
    """Fail at once, naming ``--address``, when nothing listens at HOST:PORT (Ray itself retries for minutes)."""
    if address is None or address == "auto":
        return
    host, _, port = address.removeprefix("ray://").rpartition(":")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s).close()
    except OSError as e:
        raise ScenarioError(f"--address {address}", f"no Ray cluster reachable there ({e})") from None


_DEATHS = ("WorkerCrashedError", "NodeDiedError", "OutOfMemoryError", "LocalRayletDiedError", "ActorDiedError")


def _died(e: BaseException) -> dict[str, Any]:
    """The failed row of a Ray task that returned no row (its worker died, its runtime env failed, ...)."""
    first = str(e).strip().splitlines()[0] if str(e).strip() else ""
    what = "worker died" if type(e).__name__ in _DEATHS else "Ray task failed"
    return _failed(f"{what}: {type(e).__name__}: {first}"[:500])


class RayExecutor:
    """Jobs as Ray tasks on a local Ray or a cluster; see the module docstring.

    Args:
        workers: CPUs of the local Ray it starts (default: this machine's), or the most jobs in
            flight on a cluster it joins (default: the cluster's CPUs).
        address: None (start a local Ray, even where another runs), ``"auto"`` or ``"HOST:PORT"``
            (join a cluster; also ``ray://HOST:PORT`` for Ray Client).
        controllers: the controller kinds the jobs will use; user modules among them are shipped
            in the job's runtime environment (:func:`ship_controllers`). A Ray already initialized
            in this process is used as it is (and left running) when nothing needs shipping.

    Raises:
        ScenarioError: ray missing, a bad ``--workers`` / ``--address``, no cluster there, or user
            modules to ship into a Ray this process initialized before.
    """

    kind = "ray"

    def __init__(self, workers: int | None = None, address: str | None = None, controllers: Iterable[str] = ()) -> None:
        _check_workers(workers)
        if address is not None and not _ADDRESS.match(address):
            raise ScenarioError(f"--address {address}", "expected 'auto' or HOST:PORT (e.g. 10.0.0.5:6379)")
        ray = self._ray = _import_ray()
        self._started = False
        self._staging = Path(tempfile.mkdtemp(prefix="snake-mj-ship-"))
        try:
            modules, self._aliases = ship_controllers(controllers, self._staging)
            env = {"py_modules": modules} if modules else None
            if ray.is_initialized():
                if modules:
                    raise ScenarioError("--executor ray", f"user controller modules {modules} can only be shipped "
                                        "to the workers when the executor starts or joins Ray itself (ray.init was "
                                        "called before in this process)")
            else:
                _check_reachable(address)
                try:
                    if address is None:
                        ray.init(address="local", num_cpus=workers or os.cpu_count() or 1, include_dashboard=False,
                                 runtime_env=env, logging_level="WARNING", log_to_driver=False)
                    else:
                        ray.init(address=address, runtime_env=env, logging_level="WARNING", log_to_driver=False)
                except (ConnectionError, RuntimeError, ValueError) as e:
                    where = (f"--address {address}", "cannot join a Ray cluster there") if address else \
                        ("--executor ray", "cannot start a local Ray")
                    raise ScenarioError(where[0], f"{where[1]} ({type(e).__name__}: {e})") from None
                self._started = True
            self.workers = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        except BaseException:
            self.close()
            raise
        self._task = ray.remote(num_cpus=1, max_retries=0)(_ray_job)

    def __enter__(self) -> RayExecutor:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        """Shut down (or leave) the Ray this executor started or joined; remove its staging folder."""
        shutil.rmtree(self._staging, ignore_errors=True)
        if self._started and self._ray.is_initialized():
            self._ray.shutdown()
        self._started = False

    def map(self, fn: Job, items: Iterable[Any], dests: Sequence[str | Path] | None = None,
            on_result: OnResult = None) -> list[dict[str, Any]]:
        """Run ``fn`` on every item as a Ray task; the driver writes the run folders as results come.

        Args:
            fn: a module-level job, ``fn(item)`` or, with ``dests``, ``fn(item, folder)``.
            items: the jobs' arguments (picklable).
            dests: the final run folder of each item (written here, on the driver), or None.
            on_result: called with each row as its job finishes (after its folder is written).

        Returns:
            One row per item, in order; a task whose worker died is a failed row with the reason.
        """
        ray = self._ray
        items = list(items)
        if dests is not None and len(dests) != len(items):
            raise ValueError(f"{len(dests)} destinations for {len(items)} jobs")
        results: list[dict[str, Any] | None] = [None] * len(items)
        window = 2 * self.workers  # keeps every worker busy while the driver writes; bounds what Ctrl-C loses
        queue = list(range(len(items)))
        flying: dict[Any, int] = {}
        try:
            while queue or flying:
                while queue and len(flying) < window:
                    i = queue.pop(0)
                    flying[self._task.remote(fn, items[i], dests is not None, self._aliases)] = i
                done, _ = ray.wait(list(flying), num_returns=1)
                for ref in done:
                    i = flying.pop(ref)
                    try:
                        row, files = ray.get(ref)
                    except ray.exceptions.RayError as e:  # the worker died, the runtime env failed, ...
                        row, files = _died(e), None
                    if dests is not None and files is not None:
                        write_folder(Path(dests[i]), files)
                    results[i] = row
                    if on_result is not None:
                        on_result(row)
        except BaseException:  # Ctrl-C: completed folders are written; cancel the rest
            for ref in flying:
                try:
                    ray.cancel(ref, force=True)
                except Exception:
                    pass
            raise
        return [r if r is not None else _failed("no result") for r in results]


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
    _check_workers(workers)
    if kind == "local" and address is not None:
        raise ScenarioError(f"--address {address}", "only with --executor ray")


def run_all(fn: Callable[[Any], dict[str, Any]], items: Iterable[Any], workers: int = 1,
            on_result: OnResult = None) -> list[dict[str, Any]]:
    """``[fn(item) for item in items]`` on ``workers`` local processes when > 1; an exception
    inside ``fn`` gives ``{"status": "failed", "reason": ...}``; ``on_result`` gets each row as it comes."""
    return LocalExecutor(max(1, workers)).map(fn, items, on_result=on_result)


__all__ = [
    "EXECUTORS", "RAY_INSTALL", "Executor", "LocalExecutor", "RayExecutor", "check_settings", "make_executor",
    "run_all", "ship_controllers", "write_folder",
]
