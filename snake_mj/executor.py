"""The one place that runs many independent jobs: a local process pool (``workers`` > 1) or this
process. Studies and the leaderboard submit their runs here; a job that raises becomes a result
with its reason (``job_failed``), never a lost batch.

Jobs are module-level functions of one picklable argument returning a JSON-ready dict; results
come back in submission order.
"""

from __future__ import annotations

import traceback
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Callable, Iterable


def _guarded(args: tuple[Callable[[Any], dict[str, Any]], Any]) -> dict[str, Any]:
    fn, item = args
    try:
        return fn(item)
    except Exception as e:  # a failing job is a row with its reason
        return {"status": "failed", "reason": f"{type(e).__name__}: {e}", "traceback": traceback.format_exc()}


def run_all(fn: Callable[[Any], dict[str, Any]], items: Iterable[Any], workers: int = 1) -> list[dict[str, Any]]:
    """``[fn(item) for item in items]``, on ``workers`` local processes when > 1; an exception
    inside ``fn`` gives ``{"status": "failed", "reason": ...}``."""
    jobs = [(fn, it) for it in items]
    if workers <= 1 or len(jobs) <= 1:
        return [_guarded(j) for j in jobs]
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        return list(pool.map(_guarded, jobs))


__all__ = ["run_all"]
