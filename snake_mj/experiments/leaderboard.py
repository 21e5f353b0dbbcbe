"""``snake-mj leaderboard``: every controller on the versioned benchmark tasks, over seeds, scored.

A task (``snake_mj/scenarios/tasks/<name>.toml``) is a base scenario, the overrides that define it
(friction, perturbations; see :mod:`snake_mj.perturb`), a success rule and the score's scales
(:mod:`snake_mj.experiments.score`). A released task never changes: a change is a new version (``-v2``).
A controller enters by its kind with its own defaults (the book's chapter gains: Tables 2.3, 2.4,
3.2, 4.2, 5.2, 5.3-5.4, 6.2, 6.4), or as a user's ``module:Class`` / ``file.py:Class``. Each
(task, controller, engine, seed) is one ordinary run folder under ``OUT/runs/`` (without per-run
figures unless asked: ``snake-mj figures RUN_DIR`` renders them later); the board is
``leaderboard.md``, ``leaderboard.json`` and ``leaderboard.png``. The same seeds give the same board.

A task's success rule is stated for runs of 60 s (:data:`snake_mj.experiments.score.REFERENCE_DURATION_S`, the
board's default ``--duration``, at which the released boards were computed); a board of another
duration judges each run by that rule as it applies to its duration (:func:`snake_mj.experiments.score.rule_at`:
the distance rule as a mean speed; the settling window the run's own), recorded per task
(``tasks[].success_at_duration``) and per run (``runs[].rule``, with ``settle_from_s``).

The gains are the book's by default; ``gains`` takes the tuned ones, both side by side, or a file's
(:mod:`snake_mj.scenarios.gains`), and ``seed_start`` moves the seeds (``snake-mj tune`` tunes on seeds from
1000 on, disjoint from the board's 0…S−1).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from snake_mj.errors import ScenarioError
from snake_mj.experiments.score import mean_ci95, rule_at, score, success
from snake_mj.experiments.tasks import BenchTask, load_task, task_names
from snake_mj.parallel.executor import check_settings, make_executor
from snake_mj.parallel.progress import Progress

BOARD_VERSION = 2
"""Version of the leaderboard's format and scoring (bumped with any change to either): 2 judges
a run by its task's rule scaled to the run's duration (the same verdicts at 60 s as version 1),
records the rule applied, and records the gains and the first seed."""

BOOK_CONTROLLERS: dict[str, tuple[tuple[str, str], ...]] = {
    "planar": (("C1", "baseline"), ("C2 SMC", "smc"), ("C3 ASMC", "asmc"), ("C4 TDC", "tdc"), ("C5 ARTDC", "artdc"),
               ("C6 flat", "flat"), ("C7 flat ARC", "flat-arc")),
    "channel": (("C8", "channel-baseline"), ("C9 flat ARC", "channel-flat-arc")),
}
"""The book's controllers entered by default, by the robot kind they drive."""

METRIC_KEYS = ("distance_m", "mean_vt_mps", "rms_head_angle_error_rad", "mean_vt_error_mps", "rms_vhc_norm_rad",
               "mean_torque_norm_nm", "torque_saturation_fraction", "controller_us_per_step")


class BoardJob(NamedTuple):
    """One (task, controller, engine, seed) run of a board or of a tuning trial (:mod:`snake_mj.experiments.tune`)."""

    task: BenchTask
    label: str
    kind: str
    engine: str
    seed: int
    duration_s: float
    out_dir: str
    gains: tuple[str, ...] = ()
    """``controller.KEY=VALUE`` overrides applied after the task's (:mod:`snake_mj.scenarios.gains`)."""
    figures: bool = False
    """Also write the run's figures (off in bulk runs: most of a short run's cost)."""


def run_job(job: BoardJob, folder: Path) -> dict[str, Any]:
    """One (task, controller, engine, seed) run written into ``folder`` (put in place as ``out_dir``)."""
    task, label, kind, engine, seed, duration, out_dir, gains, figures = job
    from snake_mj import api
    from snake_mj.outputs.metrics import settling_window
    from snake_mj.scenarios import load

    row: dict[str, Any] = {"task": task.name, "controller": label, "kind": kind, "engine": engine, "seed": seed,
                           "dir": out_dir}
    sc = load(task.base, list(task.overrides) + [f"controller.kind={kind!r}", f"seed={seed}",
                                                 f"duration_s={duration!r}", *gains])
    res = api.simulate(sc, engine)
    m = api.write_run(res, folder, rrd=False, figures=figures).metrics
    t = res.timeseries.get("t", np.zeros(0))
    window = settling_window(t, res.config.t_settle_s)  # the window of the run's heading metric
    rule = {**rule_at(task.success, duration), "settle_from_s": float(t[window][0]) if window.any() else None}
    ok, why = success(m, rule)
    s, terms = score(m, rule, task.scales, sc["reference"]["speed_mps"])
    row.update(status=m["status"], reason=m.get("reason") or "", success=ok, why=why, score=s, terms=terms,
               rule=rule, metrics={k: m.get(k) for k in METRIC_KEYS})
    return row


def resolve_controllers(names: list[str] | None, robot_kind: str) -> list[tuple[str, str]]:
    """(label, kind) of the controllers to enter on a task of ``robot_kind``."""
    from snake_mj.build import controller_class

    if not names:
        return list(BOOK_CONTROLLERS.get(robot_kind, ()))
    labels = {kind: label for label, kind in sum(BOOK_CONTROLLERS.values(), ())}
    out = []
    for n in names:
        cls = controller_class(n)  # an unknown kind is an error naming it
        if robot_kind in cls.robot_kinds:
            out.append((labels.get(n, n), n))
    return out


def run(tasks: list[str] | None = None, controllers: list[str] | None = None, seeds: int = 10,
        engines: tuple[str, ...] = ("analytic", "mujoco"), duration_s: float = 60.0, out: Path | None = None,
        workers: int | None = 1, executor: str = "local", address: str | None = None, gains: str = "book",
        seed_start: int = 0, figures: bool = False, quiet: bool = False) -> dict[str, Any]:
    """Run the board; write ``leaderboard.json``, ``leaderboard.md`` and ``leaderboard.png``; return the json.

    Args:
        tasks: task names (default: all released tasks).
        controllers: controller kinds or ``module:Class`` / ``file.py:Class`` (default: the book's).
        seeds: seeds ``seed_start..seed_start+seeds-1`` per (task, controller, engine).
        engines: the engines.
        duration_s: simulated seconds per run.
        out: output folder (default ``runs/leaderboard-<UTC stamp>``).
        workers: worker processes (local) or Ray CPUs / jobs in flight (``--jobs`` / ``--workers``).
        executor: ``"local"`` or ``"ray"`` (:mod:`snake_mj.parallel.executor`).
        address: Ray cluster to join (``"auto"`` or ``HOST:PORT``); None starts a local Ray.
        gains: ``"book"``, ``"tuned"``, ``"both"`` (two rows per controller, labelled) or a gains
            file (:mod:`snake_mj.scenarios.gains`; the board then enters the controller it names by default).
        seed_start: the first seed.
        figures: write every run's figures too.
        quiet: no progress bar (shown on a terminal only: :mod:`snake_mj.parallel.progress`).

    Raises:
        ScenarioError: an unknown task or controller, no controller for the tasks, bad seeds,
            executor or duration, a missing tuned file or a bad gains file (all before any run).
    """
    from snake_mj.scenarios.gains import CHOICES, choice, file_kind, file_stem

    check_settings(executor, workers, address)
    if seeds < 1:
        raise ScenarioError("--seeds", f"{seeds}: at least one seed")
    if seed_start < 0:
        raise ScenarioError("--seed-start", f"{seed_start}: seeds are >= 0")
    if gains not in CHOICES and not controllers:
        controllers = [k] if (k := file_kind(gains)) else None
    chosen = [load_task(t) for t in (tasks or task_names())]
    try:
        at_duration = {t.name: rule_at(t.success, duration_s) for t in chosen}
    except ValueError as e:
        raise ScenarioError(f"--duration {duration_s}", str(e)) from None
    out = Path(out) if out else Path("runs") / f"leaderboard-{time.strftime('%Y%m%dT%H%M%S', time.gmtime())}"
    jobs, entered = [], set()
    for t in chosen:
        for label, kind in resolve_controllers(controllers, t.robot_kind):
            entered.add(kind)
            for e in engines:
                for spec in ("book", "tuned") if gains == "both" else (gains,):
                    tag, over = choice(spec, t.name, kind, e)
                    tag = tag or ("book" if gains == "both" else "")
                    name, stem = (f"{label} [{tag}]", f"{file_stem(kind)}-{tag}") if tag else (label, file_stem(kind))
                    for s in range(seed_start, seed_start + seeds):
                        d = out / "runs" / t.name / f"{stem}-{e}-seed{s}"
                        jobs.append(BoardJob(t, name, kind, e, s, float(duration_s), str(d), tuple(over), figures))
    if controllers and not entered:
        raise ScenarioError("--controllers", f"{controllers} drive none of the tasks' robots")
    t0 = time.perf_counter()
    with make_executor(executor, workers, address, entered) as ex, Progress(len(jobs), "leaderboard", quiet) as tick:
        results = ex.map(run_job, jobs, [j.out_dir for j in jobs], on_result=tick)
    for job, r in zip(jobs, results, strict=True):  # a job that raised: its row with the reason
        if "task" not in r:
            r.update(task=job.task.name, controller=job.label, kind=job.kind, engine=job.engine, seed=job.seed,
                     dir=job.out_dir, success=False, score=0.0, why=r.get("reason", ""),
                     rule=at_duration[job.task.name], metrics={})
    board = aggregate(results)
    from snake_mj.outputs.provenance import record

    result = {"version": BOARD_VERSION, "tasks": [t.as_dict() | {"success_at_duration": at_duration[t.name]}
                                                  for t in chosen], "engines": list(engines),
              "seeds": seeds, "seed_start": seed_start, "gains": gains, "duration_s": duration_s,
              "wall_time_s": time.perf_counter() - t0,
              "provenance": record(), "out": str(out), "rows": board, "runs": results}
    out.mkdir(parents=True, exist_ok=True)
    (out / "leaderboard.json").write_text(json.dumps(result, indent=2, ensure_ascii=False, default=str))
    (out / "leaderboard.md").write_text(markdown(result))
    from snake_mj.outputs.figures import leaderboard_figure

    leaderboard_figure(board, out / "leaderboard.png")
    return result


def aggregate(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (controller, task, engine): mean score with its 95 % interval, success rate,
    mean metrics over the completed seeds; ranked by success rate, then score."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in results:
        groups.setdefault((r["controller"], r["task"], r["engine"]), []).append(r)
    rows = []
    for (ctrl, task, engine), rs in groups.items():
        mean, ci = mean_ci95([r["score"] for r in rs])
        done = [r["metrics"] for r in rs if r.get("status") == "completed"]
        metrics = {k: _mean([m.get(k) for m in done]) for k in METRIC_KEYS}
        fails = sorted({(r.get("why") or r.get("reason") or "").split(": distance")[0].split(": RMS")[0]
                        for r in rs if not r.get("success")} - {""})
        rows.append({"controller": ctrl, "task": task, "engine": engine, "n_seeds": len(rs),
                     "success_rate": sum(bool(r.get("success")) for r in rs) / len(rs), "score_mean": mean,
                     "score_ci95": ci, "metrics": metrics, "failures": fails[:3]})
    rows.sort(key=lambda r: (r["task"], r["engine"], -r["success_rate"], -(r["score_mean"] or 0.0)))
    return rows


def _mean(values: list[Any]) -> float | None:
    """Mean of the values that are not None (None when there are none)."""
    xs = [v for v in values if v is not None]
    return sum(xs) / len(xs) if xs else None


def _f(v: Any, fmt: str = ".3g") -> str:
    return "–" if v is None else format(v, fmt)


def markdown(result: dict[str, Any]) -> str:
    lines = [f"# snake_mj leaderboard (format v{result['version']})", "",
             f"{result['seeds']} seed(s) (from {result.get('seed_start', 0)}) × {result['duration_s']:g} s per run; "
             f"gains: {result.get('gains', 'book')}; engines: {', '.join(result['engines'])}; "
             f"commit {result['provenance'].get('git_commit') or result['provenance'].get('source_sha256', '?')}; "
             f"wall time {result['wall_time_s']:.0f} s. Score and success: `snake_mj/experiments/score.py`.", ""]
    for t in result["tasks"]:
        lines += [f"## {t['name']}", "", t["description"], ""]
        rule = t.get("success_at_duration")
        if rule:
            settle = sorted({r["rule"]["settle_from_s"] for r in result["runs"] if r.get("task") == t["name"]
                             and r.get("status") == "completed" and r.get("rule", {}).get("settle_from_s") is not None})
            lines += [f"Success in {rule['duration_s']:g} s: distance ≥ {rule['min_distance_m']:.3g} m "
                      f"({rule['released_min_distance_m']:g} m per {rule['reference_duration_s']:g} s), "
                      f"RMS θ̃_n ≤ {rule['max_rms_head_angle_error_rad']:g} rad over t ≥ "
                      f"{' / '.join(f'{x:g}' for x in settle) or '–'} s"
                      + (", every link inside the channel" if rule.get("inside_channel") else "") + ".", ""]
        for e in result["engines"]:
            rows = [r for r in result["rows"] if r["task"] == t["name"] and r["engine"] == e]
            if not rows:
                continue
            lines += [
                f"### {e}",
                "",
                "| rank | controller | success | score (95 % CI) | RMS θ̃_n [rad] | mean v_t [m/s] | "
                "mean ‖τ‖ [N m] | controller µs/step | why not |",
                "|---|---|---|---|---|---|---|---|---|",
            ]
            for i, r in enumerate(rows, 1):
                m = r["metrics"]
                ci = f" ± {r['score_ci95']:.3f}" if r["score_ci95"] is not None else ""
                why = "; ".join(r["failures"]).replace("|", "\\|")[:120]
                lines.append(f"| {i} | {r['controller']} | {r['success_rate']:.0%} | "
                             f"{_f(r['score_mean'], '.3f')}{ci} | {_f(m.get('rms_head_angle_error_rad'))} | "
                             f"{_f(m.get('mean_vt_mps'))} | {_f(m.get('mean_torque_norm_nm'))} | "
                             f"{_f(m.get('controller_us_per_step'), '.0f')} | {why} |")
            lines.append("")
    return "\n".join(lines) + "\n"


__all__ = ["BOARD_VERSION", "BOOK_CONTROLLERS", "BenchTask", "BoardJob", "aggregate", "load_task", "markdown", "run",
           "task_names"]
