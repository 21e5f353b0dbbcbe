"""Progress of the commands that run many runs (``leaderboard``, ``sweep``, ``study``,
``crosscheck``, ``compile``): the runs done out of the total, the failures so far and an ETA.

One helper for every command: :class:`Progress` is a callback that the executors
(``on_result`` of :meth:`snake_mj.parallel.executor.LocalExecutor.map` and
:meth:`snake_mj.parallel.executor.RayExecutor.map`) or a command's own loop call on the driver with each
finished run's row, as the runs finish. The bar (tqdm) goes to stderr, and only when that is a
terminal and the command is not ``--quiet``: piped or logged output, the tests and the API in a
script whose stderr is a file stay silent, and the counts are kept either way. A row counts as a
failure when its ``status`` is ``"failed"`` or ``"diverged"`` (the run did not complete; a
board's completed run that misses its task's rule is no failure).
"""

from __future__ import annotations

import sys
from typing import Any, TextIO

FAILURES = ("failed", "diverged")
"""The row statuses counted as failures."""


def is_terminal(stream: Any) -> bool:
    """Whether ``stream`` is a terminal (False for a stream without ``isatty`` or a closed one)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


class Progress:
    """Counts finished runs and, on a terminal, shows them as a bar: done/total, failures, ETA.

    Use it as a context manager (the bar is closed at the end) and call it with each finished
    run's row; it returns the row, so that it can also wrap an iterator of results
    (``map(progress, results)``).

    Args:
        total: the runs to come (more can be added with :meth:`add`).
        desc: the bar's label (the command's name).
        quiet: never show the bar (``--quiet``).
        stream: where the bar goes (default: ``sys.stderr`` when the object is made).
    """

    def __init__(self, total: int, desc: str, quiet: bool = False, stream: TextIO | None = None) -> None:
        self.total = int(total)
        self.done = 0
        self.failed = 0
        stream = sys.stderr if stream is None else stream
        self._bar = None
        if not quiet and self.total > 0 and is_terminal(stream):
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, desc=desc, unit="run", file=stream, dynamic_ncols=True,
                             postfix="0 failed")

    @property
    def shown(self) -> bool:
        """Whether a bar is on the terminal."""
        return self._bar is not None

    def __call__(self, row: Any) -> Any:
        """Count one finished run (its row: a dict with ``status``, or any object); returns it."""
        self.done += 1
        status = row.get("status") if isinstance(row, dict) else None
        if status in FAILURES:
            self.failed += 1
        if self._bar is not None:
            self._bar.set_postfix_str(f"{self.failed} failed", refresh=False)
            self._bar.update(1)
        return row

    def add(self, n: int) -> None:
        """``n`` more runs to come (a sweep's retries of its failed runs)."""
        self.total += int(n)
        if self._bar is not None:
            self._bar.total = self.total
            self._bar.refresh()

    def close(self) -> None:
        """Close the bar (it stays on the terminal with the final counts)."""
        if self._bar is not None:
            self._bar.close()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


__all__ = ["FAILURES", "Progress", "is_terminal"]
