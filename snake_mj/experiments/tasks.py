"""The versioned benchmark tasks: one TOML file each under ``snake_mj/scenarios/tasks/``.

A task is a base scenario, the overrides that define it (friction, perturbations; see
:mod:`snake_mj.perturb`), a success rule and the score's scales (:mod:`snake_mj.experiments.score`).
A released task never changes: a change is a new version (``-v2``), and the old one is retired
explicitly (:data:`RETIRED`), still runnable with the pins of its release. The leaderboard
(:mod:`snake_mj.experiments.leaderboard`), the tuner and the learning environments
(:mod:`snake_mj.envs`) read the tasks from here.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from snake_mj.errors import ScenarioError
from snake_mj.scenarios import catalog_dir

_TASK_KEYS = {"name", "description", "robot_kind", "base", "set", "success", "score"}


_SUCCESS_KEYS = {"min_distance_m", "min_progress_m", "max_rms_head_angle_error_rad", "inside_channel"}


_SCORE_KEYS = {"version", "head_scale_rad", "torque_scale_nm", "torque_price_per_nm"}

_REQUIRED: dict[int, tuple[tuple[str, ...], tuple[str, ...]]] = {
    1: (("min_distance_m", "max_rms_head_angle_error_rad"), ("head_scale_rad", "torque_scale_nm")),
    2: (("min_progress_m", "max_rms_head_angle_error_rad"), ("head_scale_rad", "torque_price_per_nm")),
}
"""Per score version (:mod:`snake_mj.experiments.score`): the ``[success]`` and ``[score]`` keys it needs."""


@dataclass(frozen=True)
class BenchTask:
    """One versioned benchmark task (see the module docstring)."""

    name: str
    description: str
    robot_kind: str
    base: str
    overrides: tuple[str, ...]
    success: dict[str, Any]
    scales: dict[str, float]

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "description": self.description, "robot_kind": self.robot_kind, "base": self.base,
                "set": list(self.overrides), "success": self.success, "score": self.scales}


def tasks_dir() -> Path:
    return catalog_dir() / "tasks"


_V1_SCORE = ("its score (version 1) gave a snake that does not move 0.6 of 1 with its heading held, ranked by "
             "torque more than by progress and let effort rank a slower law above a faster one; its success read "
             "displacement, not progress along θ_ref (issue 33)")

RETIRED: dict[str, tuple[str, tuple[str, ...]]] = {
    "planar-track-v1": (f"superseded by planar-track-v2 (the same runs): {_V1_SCORE}", ()),
    "planar-uncertain-v1": (f"superseded by planar-uncertain-v2 (the same runs): {_V1_SCORE}", ()),
    "channel-v2": (f"superseded by channel-v3 (the same runs): {_V1_SCORE}", ()),
    "channel-v1": (
        "superseded by channel-v2: released with the joint form of the channel damping (a misreading of the "
        "book's eq. 6.22) and a MuJoCo plant whose friction cone could not realize the book's wall law",
        ("channel.damping='joint'", "mujoco.wall_friction='native'", "physics_dt_s=0.001")),
}
"""Retired tasks: why, and the defaults of their release as overrides. A retired task's file never
changes; it still runs (``--tasks NAME``) with those pins, so it gives what it gave at release, but
it is not on the board by default."""


def task_names(include_retired: bool = False) -> list[str]:
    """The released tasks, sorted (without the retired ones unless asked)."""
    names = sorted(p.stem for p in tasks_dir().glob("*.toml"))
    return names if include_retired else [n for n in names if n not in RETIRED]


def load_task(name: str) -> BenchTask:
    """A released task by name (strict keys; errors name the key)."""
    path = tasks_dir() / f"{name}.toml"
    if not path.exists():
        raise ScenarioError("--tasks", f"{name!r}: no such task (tasks: {task_names(include_retired=True)})")
    d = tomllib.loads(path.read_text())
    for k, allowed, where in ((d, _TASK_KEYS, ""), (d.get("success", {}), _SUCCESS_KEYS, "success."),
                              (d.get("score", {}), _SCORE_KEYS, "score.")):
        for key in k:
            if key not in allowed:
                raise ScenarioError(f"{name}: {where}{key}", f"unknown key (keys: {sorted(allowed)})")
    if d.get("name") != name:
        raise ScenarioError(f"{name}: name", f"{d.get('name')!r} differs from the file name")
    _check_numbers(name, d.get("success", {}), d.get("score", {}))
    pins = RETIRED[name][1] if name in RETIRED else ()
    return BenchTask(name, d["description"], d["robot_kind"], d["base"], tuple(d.get("set", ())) + pins,
                     dict(d["success"]), dict(d["score"]))


def _check_numbers(name: str, rule: dict[str, Any], scales: dict[str, Any]) -> None:
    """The keys a task's score version needs are there, and each number is positive and finite."""
    version = scales.get("version", 1)
    if version not in _REQUIRED:
        raise ScenarioError(f"{name}: score.version", f"{version!r}: not a score version ({sorted(_REQUIRED)})")
    need_rule, need_score = _REQUIRED[version]
    for table, where, need in ((rule, "success", need_rule), (scales, "score", need_score)):
        for key in need:
            if key not in table:
                raise ScenarioError(f"{name}: {where}.{key}", f"missing (score version {version} needs {list(need)})")
        for key, v in table.items():
            if key in ("version", "inside_channel"):
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v >= 0):
                raise ScenarioError(f"{name}: {where}.{key}", f"{v!r}: must be a finite number >= 0")
            if key.endswith("_scale_rad") or key.endswith("_scale_nm"):
                if v == 0:
                    raise ScenarioError(f"{name}: {where}.{key}", f"{v!r}: a scale must be > 0")


__all__ = ["RETIRED", "BenchTask", "load_task", "task_names", "tasks_dir"]
