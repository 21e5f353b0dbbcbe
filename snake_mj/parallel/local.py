"""The local executor: this process, or a local process pool (private; use :mod:`snake_mj.parallel.executor`).

A worker process that dies (``os._exit``, a signal, the OOM killer) breaks the pool: the jobs
that were in flight are run again one at a time, so that only the job that kills its process is
recorded as failed (``worker process died``), and the batch goes on in a new pool. A job that
writes a run folder fills a temporary folder beside its destination, which is then renamed into
place, so that an interrupted batch leaves complete run folders only.
"""

from __future__ import annotations

import os
import shutil
import traceback
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

from snake_mj.errors import ScenarioError

Job = Callable[..., dict[str, Any]]
OnResult = Callable[[dict[str, Any]], Any] | None
"""Called on the driver with each job's row as the job finishes (in finishing order)."""


def failed_row(reason: str, tb: str = "") -> dict[str, Any]:
    row: dict[str, Any] = {"status": "failed", "reason": reason}
    if tb:
        row["traceback"] = tb
    return row


def call_job(fn: Job, item: Any, folder: Path | None) -> tuple[dict[str, Any], bool]:
    """``fn(item)`` or ``fn(item, folder)`` and whether it raised (then a failed row with its reason)."""
    try:
        return (fn(item) if folder is None else fn(item, folder)), False
    except Exception as e:  # a failing job is a row with its reason
        return failed_row(f"{type(e).__name__}: {e}", traceback.format_exc()), True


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
        return call_job(fn, item, None)[0]
    final = Path(dest)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp_beside(final)
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    row, raised = call_job(fn, item, tmp)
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


def check_workers(workers: int | None) -> None:
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise ScenarioError(f"--workers {workers}", "must be a whole number >= 1")


class LocalExecutor:
    """``workers`` local processes (this process when 1); see the module docstring.

    Args:
        workers: processes in the pool (default 1).
    """

    kind = "local"

    def __init__(self, workers: int | None = 1) -> None:
        check_workers(workers)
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
                    results[i] = failed_row(f"worker process died (BrokenProcessPool: {e})")
            report(results[i])
            dest = jobs[i][2]
            if dest is not None:  # what the dead processes left half-written
                for stale in Path(dest).parent.glob(f".tmp-{Path(dest).name}-*"):
                    shutil.rmtree(stale, ignore_errors=True)
    return [r if r is not None else failed_row("no result") for r in results]


__all__ = ["Job", "LocalExecutor", "OnResult", "call_job", "check_workers", "failed_row", "write_folder"]
