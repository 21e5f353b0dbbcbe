"""A board's runs taken from earlier boards of the same code (``snake-mj leaderboard --reuse``).

A user working on a law runs the board again and again, and every run of the book's controllers and
of the shipped policies comes out the same each time (the same seeds give the same board: the runs
are deterministic). So each run a board makes files its row (``board_row.json``, beside the run's
metrics) under a key, and a board takes a run from its own ``--out`` or from the boards named by
``--reuse`` instead of running it again when the keys are equal. The key (:func:`job_key`) hashes
everything the row depends on: the task's definition (base scenario, overrides, success rule,
score scales), the rule at the run's duration, the resolved scenario (seed, duration, controller
kind, gains overrides, the policy's path), the engine, whether figures were written, the board's
version, the code revision (:func:`snake_mj.outputs.provenance.code_revision`: the git commit, plus
a hash of the package's code and scenario data where the checkout has local changes), the
versions of Python and of the packages the runs use (MuJoCo, numpy, numba, …), the CPU and the
platform (where floating-point results could differ), and the bytes of the policy file a learned
row runs. A user's controller (``module:Class``, ``file.py:Class``) is
always run again: its code lies outside the package, where the revision does not see it.

A reused run is the earlier run folder, hard-linked (copied across file systems) into this board's
place for it, and its row with this board's label and folder; the row says where it came from
(``reused_from``). The timings in a reused row (``controller_us_per_step``) are the earlier run's.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Iterable
from pathlib import Path
from typing import Any

ROW_FILE = "board_row.json"
"""The file of a run folder that holds its board row and key."""


def reusable(kind: str) -> bool:
    """Whether a controller kind's runs may be reused: the package's own kinds (the book's laws,
    the shipped policies), not a user's ``module:Class`` or ``file.py:Class``."""
    return ":" not in kind


def job_key(task: dict[str, Any], rule: dict[str, Any], scenario: Any, engine: str, figures: bool,
            version: int) -> str:
    """The key of one board run (see the module docstring).

    Args:
        task: the task's definition (:meth:`snake_mj.experiments.tasks.BenchTask.as_dict`).
        rule: its success rule at the run's duration.
        scenario: the resolved scenario (:class:`snake_mj.scenario.Scenario`).
        engine: the engine.
        figures: whether the run writes its figures.
        version: the board's version (:data:`snake_mj.experiments.leaderboard.BOARD_VERSION`).
    """
    from snake_mj.outputs.provenance import code_revision, provenance

    policy = scenario["controller"].get("path") if scenario["controller"].get("kind") == "policy" else None
    machine = {k: v for k, v in provenance().items() if k in ("python", "packages", "cpu", "platform")}
    blob = json.dumps({"task": task, "rule": rule, "scenario": scenario.to_toml(), "engine": engine,
                       "figures": bool(figures), "version": version, "code": code_revision(), "machine": machine,
                       "policy": _file_hash(Path(policy)) if policy else None}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()


def _file_hash(path: Path) -> str | None:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None  # the run itself fails with the missing file's name


def store(folder: Path, key: str, row: dict[str, Any]) -> None:
    """File a finished run's row under its key in its run folder."""
    (Path(folder) / ROW_FILE).write_text(json.dumps({"key": key, "row": row}, ensure_ascii=False, default=str))


def index(boards: Iterable[Path]) -> dict[str, Path]:
    """Key → run folder over the runs of the given board folders (``BOARD/runs/<task>/<run>/``);
    a folder that is missing or holds no filed rows adds nothing, the first board to hold a key wins."""
    found: dict[str, Path] = {}
    for board in boards:
        for f in sorted(Path(board).glob(f"runs/*/*/{ROW_FILE}")):
            try:
                key = json.loads(f.read_text())["key"]
            except (OSError, ValueError, KeyError, TypeError):
                continue  # a damaged file: that run is made again
            found.setdefault(key, f.parent)
    return found


def take(found: list[tuple[Path, Path, str]]) -> list[dict[str, Any]]:
    """The rows of the runs filed in the ``(src, dest, label)`` folders, each run put in place at
    ``dest`` (linked there unless it is ``src``) with the board's ``label`` and folder.

    Every source is read and linked beside its destination before any destination is replaced, so
    that a board whose labels moved (one run's place holding another's earlier run) loses none."""
    rows, staged = [], []
    for src, dest, label in found:
        src, dest = Path(src), Path(dest)
        rows.append(json.loads((src / ROW_FILE).read_text())["row"]
                    | {"controller": label, "dir": str(dest), "reused_from": str(src)})
        if src.resolve() != dest.resolve():
            dest.parent.mkdir(parents=True, exist_ok=True)
            tmp = dest.parent / f".tmp-{dest.name}-{os.getpid()}"
            shutil.rmtree(tmp, ignore_errors=True)
            shutil.copytree(src, tmp, copy_function=_link)
            staged.append((tmp, dest))
    for tmp, dest in staged:
        if dest.exists():
            shutil.rmtree(dest)
        os.replace(tmp, dest)
    return rows


def _link(src: str, dst: str) -> None:
    try:
        os.link(src, dst)
    except OSError:  # another file system, or links refused
        shutil.copy2(src, dst)


__all__ = ["ROW_FILE", "index", "job_key", "reusable", "store", "take"]
