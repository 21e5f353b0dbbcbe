"""``snake-mj crosscheck``: the same inputs on both engines, with the analytic model set to
MuJoCo's assumptions, and the gap between them quantified.

Matched assumptions per case: the same controller, initial state and friction coefficients; the
analytic ground law is the Coulomb friction ellipse with μ = κ c (MuJoCo's elliptic cone), its
contact points match the MJCF contact geometry (the link CM for ``contact="point"``, ±(l − r) for
``contact="capsule"``, whose two plane contacts sit at the segment ends); in the channel both
engines have the same damping and the same wall law: MuJoCo applies the configured law itself
(``mujoco.wall_friction = "applied"``), or, with MuJoCo's own friction cone (``"native"``), the
analytic law is ``"ratchet"`` (Coulomb with the book's slip-direction coefficient), which is what
the cone implements (:func:`snake_mj.build.matched_assumptions`).

A case whose run diverges or fails on either engine is a row of its own: ``status_mujoco`` /
``status_analytic`` with their ``reason_*``, the gap numbers null, not passed; the command exits 3
(as ``run`` does for a diverged run).
"""

from __future__ import annotations

import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from snake_mj.parallel.precompile import Job
from snake_mj.scenarios import ENGINES, load


@dataclass(frozen=True)
class Case:
    """One cross-check case: a scenario plus overrides (applied to both engines)."""

    name: str
    scenario: str
    overrides: tuple[str, ...] = ()
    threshold: float | None = 0.05
    """Required max_cm_gap_ratio (None: reported only)."""
    head_threshold: float | None = 0.05
    duration_s: float | None = None
    """Simulated seconds of this case (None: the scenario's, or the command's ``--duration``)."""


DEFAULT_CASES: tuple[Case, ...] = (
    Case("gait-mu-0.1-0.6", "gait"),
    Case("gait-mu-0.05-0.3", "gait", ("friction.ct=0.25", "friction.cn=1.5")),
    Case("gait-mu-0.2-0.4", "gait", ("friction.ct=1.0", "friction.cn=2.0")),
    Case("gait-n5", "gait", ("robot.n=5",)),
    Case("gait-n15", "gait", ("robot.n=15",)),
    Case("gait-capsule", "gait", ("robot.contact=capsule",), threshold=None, head_threshold=None),
    Case("channel-gait", "gait", ("robot.kind=channel", "friction.wall=ratchet"), threshold=None,
         head_threshold=None),
    # the book's in-channel controller in closed loop, the book's wall law and damping on both engines
    Case("channel-c8", "ch6-channel", (), duration_s=20.0),
)


def warm_jobs(cases: tuple[Case, ...] = DEFAULT_CASES) -> list[Job]:
    """The cross-check's warm-up jobs for ``snake-mj compile`` (:func:`snake_mj.parallel.precompile.plan`
    keeps those whose blocks no catalogue scenario compiles: the gait in the channel): one block job
    per case and engine, at the matched assumptions its runs have."""
    return [Job(c.scenario, e, "block", c.overrides, matched=True) for c in cases for e in ENGINES]


def _simulate(args: tuple[str, tuple[str, ...], str, float | None]) -> dict[str, Any]:
    """One engine's run of a case: its time series, wall time, status and reason."""
    from snake_mj.api import simulate
    from snake_mj.build import matched_assumptions

    scenario, overrides, engine, duration = args
    sc = matched_assumptions(load(scenario, overrides))
    res = simulate(sc, engine, duration)
    return {**res.timeseries, "_wall": np.array(res.wall_time_s), "_status": res.status, "_reason": res.reason}


NULL_GAPS = ("distance_mujoco_m", "distance_analytic_m", "max_cm_gap_m", "final_cm_gap_m", "max_cm_gap_ratio",
             "rms_head_angle_gap_rad", "rms_joint_angle_gap_rad", "mean_forward_speed_mujoco_mps",
             "mean_forward_speed_analytic_mps", "forward_speed_ratio", "max_angle_gap_rad")
"""The keys of :func:`gaps` (null in the row of a case that did not complete on both engines)."""


def gaps(ts_m: dict[str, np.ndarray], ts_a: dict[str, np.ndarray]) -> dict[str, float]:
    """The cross-check numbers of one case (MuJoCo m vs analytic a on the same time grid)."""
    k = min(len(ts_m["t"]), len(ts_a["t"]))
    pm, pa = ts_m["p"][:k], ts_a["p"][:k]
    gap = np.linalg.norm(pm - pa, axis=1)
    dist_m = float(np.linalg.norm(pm[-1] - pm[0]))
    dist_a = float(np.linalg.norm(pa[-1] - pa[0]))
    wrap = lambda a: np.remainder(a + np.pi, 2 * np.pi) - np.pi  # noqa: E731  (whole turns are no gap)
    head = wrap(ts_m["theta"][:k, -1] - ts_a["theta"][:k, -1])
    phi = -np.diff(ts_m["theta"][:k], axis=1) + np.diff(ts_a["theta"][:k], axis=1)
    t = ts_m["t"][:k]
    half = t >= t[-1] / 2
    if "vt" in ts_m and "vt" in ts_a:  # the snake's forward speed (the side examples have none)
        vm, va = float(np.mean(ts_m["vt"][:k][half])), float(np.mean(ts_a["vt"][:k][half]))
    else:
        vm = va = None
    return {
        "distance_mujoco_m": dist_m,
        "distance_analytic_m": dist_a,
        "max_cm_gap_m": float(gap.max()),
        "final_cm_gap_m": float(gap[-1]),
        "max_cm_gap_ratio": float(gap.max() / dist_m) if dist_m > 0 else float("inf"),
        "rms_head_angle_gap_rad": float(np.sqrt(np.mean(head**2))),
        "rms_joint_angle_gap_rad": float(np.sqrt(np.mean(phi**2))) if phi.size else None,
        "mean_forward_speed_mujoco_mps": vm,
        "mean_forward_speed_analytic_mps": va,
        "forward_speed_ratio": None if vm is None else va / vm if vm != 0 else float("inf"),
        "max_angle_gap_rad": float(np.max(np.abs(wrap(ts_m["theta"][:k] - ts_a["theta"][:k])))),
    }


@dataclass
class CrosscheckResult:
    cases: dict[str, dict[str, Any]] = field(default_factory=dict)
    worst_max_cm_gap_ratio: float | None = 0.0
    wall_time_s: float = 0.0
    passed: bool = True
    diverged: list[str] = field(default_factory=list)
    """Cases that diverged or failed on an engine (their rows say which and why)."""


def run(cases: tuple[Case, ...] = DEFAULT_CASES, duration_s: float | None = None, out: Path | None = None,
        workers: int | None = None, quiet: bool = False) -> CrosscheckResult:
    """Run every case on both engines (in parallel processes) and write the outputs to ``out``.

    Args:
        cases: the cases (default: ``DEFAULT_CASES``; one scenario: ``cases_for``).
        duration_s: simulated seconds per case (default: each scenario's).
        out: folder for ``crosscheck.json`` and ``figures/`` (None: nothing written).
        workers: parallel processes (default: the CPU count, at most the number of runs).
        quiet: no progress bar (shown on a terminal only: :mod:`snake_mj.parallel.progress`).

    Returns:
        The gaps per case (``gaps``, with each case's thresholds and verdict; a case that did not
            complete on an engine has its status and reason per engine and null gaps), the worst max
            CM gap over the distance, the wall time, whether every threshold held and the cases that
            diverged or failed.
    """
    from snake_mj.parallel.progress import Progress

    t0 = time.perf_counter()
    jobs = [(c.scenario, c.overrides, e, duration_s or c.duration_s) for c in cases for e in ("mujoco", "analytic")]
    workers = workers or max(1, min(len(jobs), os.cpu_count() or 1))
    with Progress(len(jobs), "crosscheck", quiet) as tick:
        if workers == 1:
            series = [tick(_simulate(j)) for j in jobs]
        else:
            # the slow analytic jobs first, so that the pool stays busy
            order = sorted(range(len(jobs)), key=lambda i: jobs[i][2] != "analytic")
            with ProcessPoolExecutor(max_workers=workers) as pool:
                done = dict(zip(order, map(tick, pool.map(_simulate, [jobs[i] for i in order])), strict=True))
            series = [done[i] for i in range(len(jobs))]
    res = CrosscheckResult()
    for i, c in enumerate(cases):
        ts_m, ts_a = series[2 * i], series[2 * i + 1]
        completed = ts_m["_status"] == ts_a["_status"] == "completed"
        g: dict[str, Any] = gaps(ts_m, ts_a) if completed else dict.fromkeys(NULL_GAPS)
        g.update(scenario=c.scenario, overrides=list(c.overrides), threshold=c.threshold,
                 head_threshold=c.head_threshold, wall_time_mujoco_s=float(ts_m["_wall"]),
                 wall_time_analytic_s=float(ts_a["_wall"]), status_mujoco=ts_m["_status"],
                 reason_mujoco=ts_m["_reason"], status_analytic=ts_a["_status"], reason_analytic=ts_a["_reason"])
        ok = completed and (c.threshold is None or g["max_cm_gap_ratio"] <= c.threshold) and (
            c.head_threshold is None or g["rms_head_angle_gap_rad"] <= c.head_threshold)
        g["passed"] = bool(ok)
        res.passed &= ok
        res.cases[c.name] = g
        if not completed:
            res.diverged.append(c.name)
        elif out is not None:
            from snake_mj.build import scene
            from snake_mj.outputs.figures import crosscheck_figures

            crosscheck_figures(c.name, ts_m, ts_a, out / "figures", scene(load(c.scenario, c.overrides)))
    ratios = [c["max_cm_gap_ratio"] for c in res.cases.values() if c["max_cm_gap_ratio"] is not None]
    res.worst_max_cm_gap_ratio = max(ratios) if ratios else None
    res.wall_time_s = time.perf_counter() - t0
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        from snake_mj.outputs.provenance import record

        doc = {"cases": res.cases, "worst_max_cm_gap_ratio": res.worst_max_cm_gap_ratio,
               "passed": res.passed, "wall_time_s": res.wall_time_s,
               "duration_s": duration_s, "provenance": record(), "diverged": res.diverged}
        (out / "crosscheck.json").write_text(json.dumps(doc, indent=2))
    return res


def cases_for(scenario: str | None) -> tuple[Case, ...]:
    """The default set, or one case for a named scenario: the default set's case of that scenario
    (with its threshold and duration) when there is one, else a case reported, not thresholded."""
    if scenario is None:
        return DEFAULT_CASES
    load(scenario)  # fail early with the scenario error
    own = tuple(c for c in DEFAULT_CASES if c.scenario == scenario and not c.overrides)
    return own or (Case(Path(scenario).stem, scenario, (), threshold=None, head_threshold=None),)
