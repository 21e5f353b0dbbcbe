"""What the ``snake-mj`` commands share: exit codes, the input error, the common flags."""

from __future__ import annotations

import argparse
import math
import sys

EXIT_OK, EXIT_INPUT, EXIT_DIVERGED = 0, 2, 3

QUIET_HELP = "no progress bar (runs done, failures, ETA; shown only when stderr is a terminal)"


class InputError(Exception):
    """Bad command-line input (exit 2)."""


def fail(msg: str, code: int) -> int:
    print(f"snake-mj: {msg}", file=sys.stderr)
    return code


def checked_duration(args: argparse.Namespace) -> float | None:
    """``--duration`` checked (a positive finite number of seconds) or None when not given."""
    d = args.duration
    if d is not None and not (d > 0 and math.isfinite(d)):
        raise InputError(f"--duration {d}: must be a positive number of seconds")
    return d


def add_executor(p: argparse.ArgumentParser, jobs_alias: bool = False) -> None:
    """``--executor``, ``--workers`` (``--jobs`` too on the leaderboard) and ``--address``."""
    from snake_mj.parallel.executor import EXECUTORS

    p.add_argument("--executor", choices=EXECUTORS, default="local",
                   help="local: a process pool (default); ray: Ray tasks (pip install -e '.[ray]')")
    names = ("--workers", "--jobs") if jobs_alias else ("--workers",)
    p.add_argument(*names, dest="workers", type=int, metavar="K",
                   help="runs in parallel: local processes (default 1), or the CPUs of the local Ray started "
                        "(default: all), or the most runs in flight on a joined cluster (default: its CPUs)")
    p.add_argument("--address", help="with --executor ray: 'auto' or HOST:PORT joins an existing Ray cluster "
                   "(default: start a local one with --workers CPUs)")
