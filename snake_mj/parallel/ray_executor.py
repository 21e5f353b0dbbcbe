"""The Ray executor: one Ray task per job, on a local Ray or a cluster (private; use
:mod:`snake_mj.parallel.executor`). The only import of ``ray``, made when an executor is built.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import os
import re
import shutil
import socket
import sys
import tempfile
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

from snake_mj.errors import ScenarioError
from snake_mj.parallel.local import Job, OnResult, call_job, check_workers, failed_row, write_folder

try:
    import fcntl  # the run folders' locks (POSIX)
except ImportError:  # pragma: no cover - Windows: plain temporary folders, no orphan removal
    fcntl = None

RAY_INSTALL = "pip install -e '.[ray]'"
"""How to get the optional Ray extra (named in the error when ray is missing)."""

_ADDRESS = re.compile(r"^(auto|(ray://)?[A-Za-z0-9_.\-\[\]:]+:\d{1,5})$")


def _import_ray():
    try:
        import ray
    except ImportError as e:
        raise ScenarioError("--executor ray", f"Ray is not installed ({e}); install the extra: {RAY_INSTALL}") from None
    return ray


RUN_FOLDER_PREFIX = "snake-mj-run-"
"""A Ray job's temporary run folder, ``{prefix}{random}`` in the worker's temporary directory, beside
its lock file ``{prefix}{random}.lock``, which the worker holds locked for the whole job."""


@contextlib.contextmanager
def _run_folder() -> Iterator[Path]:
    """A temporary run folder that :func:`_remove_orphans` can tell from a live one: its lock file is
    made and locked first, the folder (the lock's name without ``.lock``) after, so that no
    moment exists where a cleaner sees the folder and can take its lock while the job runs. The
    kernel drops the lock when the process dies however it dies (a kill, the OOM killer); the
    folder and its lock go when the job ends."""
    if fcntl is None:  # pragma: no cover
        with tempfile.TemporaryDirectory(prefix=RUN_FOLDER_PREFIX) as d:
            yield Path(d)
        return
    fd, lock = tempfile.mkstemp(prefix=RUN_FOLDER_PREFIX, suffix=".lock")
    folder = Path(lock[: -len(".lock")])
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        folder.mkdir()
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)
        with contextlib.suppress(OSError):
            os.unlink(lock)
        os.close(fd)


def _remove_orphans(tmp: Path) -> list[Path]:
    """Remove the run folders in ``tmp`` whose job is gone: a worker killed mid-job never leaves its
    :func:`_run_folder` (an OOM kill or Ctrl-C's forced cancel would leave one per job). A folder
    is the job's as long as a process holds its lock file: a folder whose lock any process holds,
    whose lock is gone, or that is another user's is kept, as is any folder not named so. Never
    raises: housekeeping does not fail a job. Returns the folders removed."""
    removed: list[Path] = []
    if fcntl is None:  # pragma: no cover
        return removed
    try:
        locks = list(tmp.glob(f"{RUN_FOLDER_PREFIX}*.lock"))
    except OSError:
        return removed
    for lock in locks:
        folder = lock.with_name(lock.name[: -len(".lock")])
        try:
            if lock.stat().st_uid != os.getuid():
                continue
            fd = os.open(lock, os.O_RDWR)
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # held: its job runs
        except OSError:
            os.close(fd)
            continue
        try:
            shutil.rmtree(folder, ignore_errors=True)
            if not folder.exists():
                os.unlink(lock)
                removed.append(folder)
        except OSError:
            pass
        finally:
            os.close(fd)
    return removed


def _ray_job(fn: Job, item: Any, with_folder: bool, aliases: dict[str, str]) -> tuple[dict[str, Any], dict | None]:
    """One job in a Ray worker: the user's controller files registered at their shipped copies,
    the folder filled in a local temporary directory and returned as ``{relative path: bytes}``
    (the folders of killed workers' jobs removed first: :func:`_remove_orphans`)."""
    if aliases:
        from controllers import register_file

        for target, module in aliases.items():
            spec = importlib.util.find_spec(module)
            if spec is not None and spec.origin:
                register_file(target, spec.origin)
    if not with_folder:
        return call_job(fn, item, None)[0], None
    _remove_orphans(Path(tempfile.gettempdir()))
    with _run_folder() as d:
        row, raised = call_job(fn, item, d)
        if raised:  # no folder
            return row, None
        files = {p.relative_to(d).as_posix(): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}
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
    return failed_row(f"{what}: {type(e).__name__}: {first}"[:500])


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
        check_workers(workers)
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
        """Shut down (or leave) the Ray this executor started or joined; remove its staging folder and
        the run folders that killed workers on this machine left (:func:`_remove_orphans`: those of
        the last jobs, which no later job removed, and after Ctrl-C those of the cancelled ones)."""
        shutil.rmtree(self._staging, ignore_errors=True)
        if self._started and self._ray.is_initialized():
            self._ray.shutdown()
        self._started = False
        _remove_orphans(Path(tempfile.gettempdir()))  # after the shutdown: a local Ray's workers are gone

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
        return [r if r is not None else failed_row("no result") for r in results]


__all__ = ["RAY_INSTALL", "RayExecutor", "ship_controllers"]
