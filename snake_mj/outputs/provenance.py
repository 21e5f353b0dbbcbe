"""Where a result came from: package and dependency versions, git commit, Python, CPU.

Recorded in every run's ``metrics.json`` (key ``provenance``) so that a leaderboard or a sweep
never mixes results of different code or machines unknowingly.
"""

from __future__ import annotations

import hashlib
import platform
import shlex
import subprocess
import sys
from datetime import UTC, datetime
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any

METRICS_SCHEMA_VERSION = 2
"""Version of the metrics.json layout (2: null for values that are not finite or do not apply,
``status`` completed/diverged/failed, ``provenance``)."""

PACKAGES = ("mujoco", "numpy", "scipy", "dm-control", "rerun-sdk", "numba")


def _version(pkg: str) -> str | None:
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return None


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


@lru_cache(maxsize=1)
def _root() -> Path:
    """The folder that holds the ``snake_mj`` and ``controllers`` packages (this file is
    ``snake_mj/outputs/provenance.py``)."""
    return Path(__file__).resolve().parents[2]


def source_revision() -> dict[str, Any]:
    """The git commit of the checkout (and whether it has local changes), else a hash of the
    package source files.

    The commit counts only when the packages' parent folder is the top of a git work tree: an
    installed copy (site-packages of a virtual environment that lies inside some other
    repository) is described by its source hash, not by that repository's commit."""
    root = _root()
    try:
        top = subprocess.run(["git", "-C", str(root), "rev-parse", "--show-toplevel"], capture_output=True,
                             text=True, timeout=5, check=True).stdout.strip()
        if Path(top).resolve() != root:
            raise FileNotFoundError(f"{root} is inside the git work tree {top}, not its top")
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                                timeout=5, check=True).stdout.strip()
        dirty = bool(subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                                    capture_output=True, text=True, timeout=5).stdout.strip())
        return {"git_commit": commit, "git_dirty": dirty, "source_sha256": None}
    except (OSError, subprocess.SubprocessError):
        return {"git_commit": None, "git_dirty": None, "source_sha256": source_hash()}


def source_hash(patterns: tuple[str, ...] = ("*.py",)) -> str:
    """sha256 of the package source files (``snake_mj`` and ``controllers``) matching ``patterns``."""
    root = _root()
    h = hashlib.sha256()
    for pkg in ("snake_mj", "controllers"):
        for pat in patterns:
            for p in sorted((root / pkg).rglob(pat)):
                h.update(p.read_bytes())
    return h.hexdigest()


@lru_cache(maxsize=1)
def code_revision() -> str:
    """The code revision of this process, computed once: the git commit (a checkout with local
    changes adds a hash of the package's code and scenario data), else the source hash, with the
    metrics schema. A result filed under a revision is reused only by a process of the same one
    (a sweep's run ids, a board's reused runs)."""
    rev = source_revision()
    code = rev.get("git_commit") or rev.get("source_sha256") or "unknown"
    if rev.get("git_dirty"):
        code += "+" + source_hash(("*.py", "*.toml"))[:16]
    return f"{code}/schema{METRICS_SCHEMA_VERSION}"


@lru_cache(maxsize=1)
def provenance() -> dict[str, Any]:
    """The provenance record of this process (cached)."""
    import snake_mj

    return {
        "snake_mj": snake_mj.__version__,
        **source_revision(),
        "python": platform.python_version(),
        "packages": {p: _version(p) for p in PACKAGES},
        "cpu": _cpu_model(),
        "platform": platform.platform(),
        "metrics_schema": METRICS_SCHEMA_VERSION,
    }


_COMMAND: list[str] = []


def set_command(argv: list[str] | None) -> None:
    """Record the ``snake-mj`` command line being run (:func:`snake_mj.cli.main` sets it for the
    command's duration; None clears it)."""
    _COMMAND[:] = [] if argv is None else ["snake-mj", *argv]


def command_line() -> str:
    """The command that is producing outputs: the ``snake-mj`` command line while the CLI runs one,
    else the process's own ``sys.argv`` (a script, ``python -c``, a test run)."""
    return shlex.join(_COMMAND or [Path(sys.executable).name, *sys.argv])


def record() -> dict[str, Any]:
    """:func:`provenance` with the date (UTC) and the command: what a study, board, sweep,
    cross-check or bench writes beside its results (``provenance`` in its json), so that a results
    page can name the commit, date, CPU and command of its numbers (:mod:`snake_mj.report`)."""
    return {**provenance(), "date": datetime.now(UTC).isoformat(timespec="seconds"),
            "command": command_line()}


__all__ = ["METRICS_SCHEMA_VERSION", "code_revision", "command_line", "provenance", "record", "set_command",
           "source_hash", "source_revision"]
