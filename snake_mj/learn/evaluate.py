"""A policy scored as the board scores a law: the ``policy`` controller (:mod:`controllers.policy`)
in the one control loop, on the task's scenario for ``duration_s``, by the task's success rule
and score (:func:`snake_mj.experiments.leaderboard.run_job`), and the book's laws on the same seeds
for the learning curve's reference line."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

from snake_mj.experiments.leaderboard import BOOK_CONTROLLERS, BoardJob, run_job
from snake_mj.experiments.tasks import load_task
from snake_mj.scenarios.gains import toml_value
from snake_mj.stats import mean_of_present


def policy_runs(policy: Path, task: str, engine: str, seeds: tuple[int, ...], duration_s: float = 60.0,
                out: Path | None = None) -> list[dict[str, Any]]:
    """One board row per seed of ``policy`` on (task, engine) (its score, terms and metrics)."""
    t = load_task(task)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(out) if out else Path(tmp)
        for s in seeds:
            d = base / f"seed{s}"
            job = BoardJob(t, "policy", "policy", engine, s, float(duration_s), str(d),
                           (f"controller.path={toml_value(str(Path(policy).resolve()))}",))
            rows.append(run_job(job, d))
    return rows


def book_reference(task: str, engine: str, seeds: tuple[int, ...], duration_s: float = 60.0) -> dict[str, Any]:
    """The book's laws on ``seeds``: each one's mean score, and the best (the curve's line)."""
    t = load_task(task)
    means = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, kind in BOOK_CONTROLLERS.get(t.robot_kind, ()):
            scores = [run_job(BoardJob(t, label, kind, engine, s, float(duration_s), f"{tmp}/{kind}-{s}"),
                              Path(tmp) / f"{kind}-{s}")["score"] for s in seeds]
            means[label] = sum(scores) / len(scores)
    best = max(means, key=means.get) if means else None
    return {"seeds": list(seeds), "duration_s": duration_s, "mean_score": means, "best": best,
            "best_score": means.get(best) if best else None}


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Mean score, success rate and mean terms of some policy runs."""
    n = max(len(rows), 1)
    terms = [r["terms"] for r in rows if r.get("terms")]
    return {"mean_score": sum(r["score"] for r in rows) / n, "success_rate": sum(bool(r["success"]) for r in rows) / n,
            "why": sorted({r["why"] for r in rows if r.get("why")}),
            "terms": {k: sum(t[k] for t in terms) / len(terms) for k in (terms[0] if terms else {})},
            "progress_speed_mps": mean_of_present([r["metrics"].get("progress_speed_mps") for r in rows]),
            "mean_torque_norm_nm": mean_of_present([r["metrics"].get("mean_torque_norm_nm") for r in rows])}


__all__ = ["book_reference", "policy_runs", "summary"]
