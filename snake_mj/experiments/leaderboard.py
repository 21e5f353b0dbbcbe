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
from snake_mj.experiments import board_reuse
from snake_mj.experiments.board_stats import iqm, mark_ties, performance_profile, probability_of_improvement, wilson
from snake_mj.experiments.board_text import (
    across_lines,
    failure_counts,
    learned_lines,
    reused_note,
    task_lines,
    transfer_lines,
    tuned_lines,
)
from snake_mj.experiments.score import mean_ci95, rule_at, score, success
from snake_mj.experiments.tasks import BenchTask, load_task, task_names
from snake_mj.parallel.executor import check_settings, make_executor
from snake_mj.parallel.progress import Progress
from snake_mj.scenarios.gains import LEARNED
from snake_mj.stats import mean_of_present

BOARD_VERSION = 3
"""Version of the leaderboard's format and scoring (bumped with any change to either): 3 ranks by
the IQM of the seeds' scores with rliable's stratified bootstrap intervals, marks ties, gives
success rates with Wilson intervals, each row's mean score terms and the probability of
improvement over the next row (the tasks' scores by their own version: 2 for the tasks of
2026-12-23); 2 judged a run by its task's rule scaled to the run's duration."""

BOOK_CONTROLLERS: dict[str, tuple[tuple[str, str], ...]] = {
    "planar": (("C1", "baseline"), ("C2 SMC", "smc"), ("C3 ASMC", "asmc"), ("C4 TDC", "tdc"), ("C5 ARTDC", "artdc"),
               ("C6 flat", "flat"), ("C7 flat ARC", "flat-arc")),
    "channel": (("C8", "channel-baseline"), ("C9 flat ARC", "channel-flat-arc")),
}
"""The book's controllers entered by default, by the robot kind they drive."""

METRIC_KEYS = ("distance_m", "progress_m", "progress_speed_mps", "mean_vt_mps", "rms_head_angle_error_rad",
               "mean_vt_error_mps", "rms_vhc_norm_rad", "min_vhc_norm_rad", "mean_torque_norm_nm",
               "torque_saturation_fraction", "controller_us_per_step")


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


def job_scenario(job: BoardJob) -> Any:
    """The resolved scenario of one board run: the task's, with the controller, seed, duration and gains."""
    from snake_mj.scenarios import load

    return load(job.task.base, list(job.task.overrides) + [f"controller.kind={job.kind!r}", f"seed={job.seed}",
                                                           f"duration_s={job.duration_s!r}", *job.gains])


def job_key(job: BoardJob, sc: Any = None) -> str:
    """The key a run of the package's own controllers is filed under (:mod:`snake_mj.experiments.board_reuse`)."""
    return board_reuse.job_key(job.task.as_dict(), rule_at(job.task.success, job.duration_s),
                               job_scenario(job) if sc is None else sc, job.engine, job.figures, BOARD_VERSION)


def run_job(job: BoardJob, folder: Path) -> dict[str, Any]:
    """One (task, controller, engine, seed) run written into ``folder`` (put in place as ``out_dir``);
    a run of the package's own controllers files its row there for a later board to reuse."""
    task, label, kind, engine, seed, duration, out_dir, gains, figures = job
    from snake_mj import api
    from snake_mj.outputs.metrics import settling_window

    row: dict[str, Any] = {"task": task.name, "controller": label, "kind": kind, "engine": engine, "seed": seed,
                           "dir": out_dir}
    sc = job_scenario(job)
    res = api.simulate(sc, engine)
    m = api.write_run(res, folder, rrd=False, figures=figures).metrics
    t = res.timeseries.get("t", np.zeros(0))
    window = settling_window(t, res.config.t_settle_s)  # the window of the run's heading metric
    rule = {**rule_at(task.success, duration), "settle_from_s": float(t[window][0]) if window.any() else None}
    ok, why = success(m, rule)
    s, terms = score(m, rule, task.scales, sc["reference"]["speed_mps"])
    row.update(status=m["status"], reason=m.get("reason") or "", success=ok, why=why, score=s, terms=terms,
               rule=rule, metrics={k: m.get(k) for k in METRIC_KEYS})
    if board_reuse.reusable(kind):
        board_reuse.store(folder, job_key(job, sc), row)
    return row


def resolve_controllers(names: list[str] | None, robot_kind: str) -> list[tuple[str, str]]:
    """(label, kind) of the controllers to enter on a task of ``robot_kind`` (``book``: the book's)."""
    from snake_mj.build import controller_class

    if not names:
        return list(BOOK_CONTROLLERS.get(robot_kind, ()))
    labels = {kind: label for label, kind in sum(BOOK_CONTROLLERS.values(), ())}
    out = []
    for n in names:
        if n == "book":
            out.extend(BOOK_CONTROLLERS.get(robot_kind, ()))
            continue
        cls = controller_class(n)  # an unknown kind is an error naming it
        if robot_kind in cls.robot_kinds:
            out.append((labels.get(n, n), n))
    return out


def run(tasks: list[str] | None = None, controllers: list[str] | None = None, seeds: int = 10,
        engines: tuple[str, ...] = ("analytic", "mujoco"), duration_s: float = 60.0, out: Path | None = None,
        workers: int | None = 1, executor: str = "local", address: str | None = None, gains: str = "book",
        seed_start: int = 0, figures: bool = False, quiet: bool = False, learned: str = "own",
        reuse: tuple[Path, ...] = ()) -> dict[str, Any]:
    """Run the board; write ``leaderboard.json``, ``leaderboard.md`` and ``leaderboard.png``; return the json.

    Args:
        tasks: task names (default: all released tasks).
        controllers: controller kinds or ``module:Class`` / ``file.py:Class``, ``book`` for the
            book's controllers of each task's robot (default: the book's and the shipped policies).
        seeds: seeds ``seed_start..seed_start+seeds-1`` per (task, controller, engine).
        engines: the engines.
        duration_s: simulated seconds per run.
        out: output folder (default ``runs/leaderboard-<UTC stamp>``).
        workers: worker processes (local) or Ray CPUs / jobs in flight (``--jobs`` / ``--workers``).
        executor: ``"local"`` or ``"ray"`` (:mod:`snake_mj.parallel.executor`).
        address: Ray cluster to join (``"auto"`` or ``HOST:PORT``); None starts a local Ray.
        gains: ``"book"``, ``"tuned"``, ``"hand"``, ``"both"`` (two rows per controller, labelled),
            ``"all"`` (those and a hand-tune's row where one is documented) or a gains
            file (:mod:`snake_mj.scenarios.gains`; the board then enters the controller it names by default).
        seed_start: the first seed.
        figures: write every run's figures too.
        learned: the shipped learned policies' rows (``snake_mj/scenarios/policies``, by
            default PPO and SAC where they exist, or those named among ``controllers`` as
            ``ppo``/``sac``): ``"own"``, each engine's row from the policy trained on that engine;
            ``"transfer"``, on each engine the policies trained on every engine, labelled by the
            engine they were trained on (the sim-to-sim gap); ``"none"``.
        quiet: no progress bar (shown on a terminal only: :mod:`snake_mj.parallel.progress`).
        reuse: earlier boards' folders whose runs of the package's own controllers are taken where
            they are the same run of the same code (:mod:`snake_mj.experiments.board_reuse`); the
            board's own ``out`` is always searched, so a board run again into its folder runs only
            what changed (a user's controller is always run).

    Raises:
        ScenarioError: an unknown task or controller, no controller for the tasks, bad seeds,
            executor or duration, a missing tuned file or a bad gains file (all before any run).
    """
    from snake_mj.scenarios.gains import CHOICES, choice, file_kind, file_stem, specs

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
    learned_names = [c for c in (controllers or []) if c in LEARNED]
    controllers = [c for c in controllers if c not in LEARNED] if controllers else controllers
    if learned not in ("own", "transfer", "none"):
        raise ScenarioError("--learned", f"{learned!r}: 'own', 'transfer' or 'none'")
    jobs, entered = [], set()
    for t in chosen:
        for label, kind, e, over in _learned_rows(t.name, engines, learned_names or (
                list(LEARNED) if not controllers else []), learned):
            entered.add("policy")
            stem = label.lower().replace(" ", "-").replace("[", "").replace("]", "")
            for s in range(seed_start, seed_start + seeds):
                d = out / "runs" / t.name / f"{stem}-{e}-seed{s}"
                jobs.append(BoardJob(t, label, kind, e, s, float(duration_s), str(d), over, figures))
        if controllers == []:
            continue
        for label, kind in resolve_controllers(controllers, t.robot_kind):
            entered.add(kind)
            for e in engines:
                for spec in specs(gains, t.name, kind, e):
                    tag, over = choice(spec, t.name, kind, e)
                    tag = tag or ("book" if gains in ("both", "all") else "")
                    name, stem = (f"{label} [{tag}]", f"{file_stem(kind)}-{tag}") if tag else (label, file_stem(kind))
                    for s in range(seed_start, seed_start + seeds):
                        d = out / "runs" / t.name / f"{stem}-{e}-seed{s}"
                        jobs.append(BoardJob(t, name, kind, e, s, float(duration_s), str(d), tuple(over), figures))
    if (controllers or learned_names) and not entered:
        raise ScenarioError("--controllers", f"{controllers or learned_names} drive none of the tasks' robots (or no "
                            "policy is shipped for them)")
    missing = [str(d) for d in reuse if not (Path(d) / "leaderboard.json").is_file()]
    if missing:
        raise ScenarioError("--reuse", f"{missing}: not a board's folder (no leaderboard.json)")
    t0 = time.perf_counter()
    results, todo = _reused(jobs, [out, *map(Path, reuse)])
    desc = f"leaderboard ({len(jobs) - len(todo)} reused)" if len(todo) < len(jobs) else "leaderboard"
    with make_executor(executor, workers, address, entered) as ex, Progress(len(todo), desc, quiet) as tick:
        ran = ex.map(run_job, [jobs[i] for i in todo], [jobs[i].out_dir for i in todo], on_result=tick)
    for i, r in zip(todo, ran, strict=True):
        results[i] = r
    for job, r in zip(jobs, results, strict=True):  # a job that raised: its row with the reason
        if "task" not in r:
            r.update(task=job.task.name, controller=job.label, kind=job.kind, engine=job.engine, seed=job.seed,
                     dir=job.out_dir, success=False, score=0.0, why=r.get("reason", ""),
                     rule=at_duration[job.task.name], metrics={})
    board = aggregate(results)
    from snake_mj.outputs.provenance import record
    from snake_mj.scenarios import load

    v_ref = {t.name: load(t.base, list(t.overrides))["reference"]["speed_mps"] for t in chosen}
    result = {"version": BOARD_VERSION, "learned": learned,
              "tasks": [t.as_dict() | {"success_at_duration": at_duration[t.name], "v_ref_mps": v_ref[t.name]}
                        for t in chosen],
              "across_tasks": across_tasks(results), "engines": list(engines),
              "seeds": seeds, "seed_start": seed_start, "gains": gains, "duration_s": duration_s,
              "wall_time_s": time.perf_counter() - t0, "reused_runs": len(jobs) - len(todo),
              "provenance": record(), "out": str(out), "rows": board, "runs": results}
    out.mkdir(parents=True, exist_ok=True)
    (out / "leaderboard.json").write_text(json.dumps(result, indent=2, ensure_ascii=False, default=str))
    (out / "leaderboard.md").write_text(markdown(result))
    from snake_mj.outputs.figures import leaderboard_figure, profile_figure

    leaderboard_figure(board, out / "leaderboard.png")
    if result["across_tasks"]:
        profile_figure(result["across_tasks"], out / "performance_profile.png")
    return result


PROFILE_TAUS = tuple(round(0.02 * i, 2) for i in range(51))
"""The score thresholds τ of the performance profiles (0 to 1 in steps of 0.02)."""


def across_tasks(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per engine and set of tasks a group of controllers entered (the planar laws on the planar
    tasks, the channel laws in the channel): each controller's IQM over its seeds × tasks scores
    with the bootstrap stratified by task, ranked with ties marked, P(above next), and rliable's
    performance profile (the fraction of runs scoring above τ, with its 95 % band). Only groups of
    two or more tasks, and controllers with the same seeds on every task of their group."""
    by: dict[tuple[str, str], dict[str, dict[int, float]]] = {}
    for r in results:
        by.setdefault((r["engine"], r["controller"]), {}).setdefault(r["task"], {})[r["seed"]] = float(r["score"])
    groups: dict[tuple[str, tuple[str, ...]], dict[str, np.ndarray]] = {}
    for (engine, ctrl), per_task in by.items():
        names = tuple(sorted(per_task))
        seeds = sorted(next(iter(per_task.values())))
        if len(names) < 2 or any(sorted(v) != seeds for v in per_task.values()):
            continue
        groups.setdefault((engine, names), {})[ctrl] = np.array([[per_task[t][s] for t in names] for s in seeds])
    out = []
    for (engine, names), mats in sorted(groups.items()):
        tag = f"{engine}/{'+'.join(names)}"
        rows = []
        for ctrl, x in mats.items():
            point, lo, hi = iqm(x, f"{tag}/{ctrl}")
            rows.append({"controller": ctrl, "iqm": point, "iqm_lo": lo, "iqm_hi": hi})
        rows.sort(key=lambda r: (-r["iqm"], r["controller"]))
        mark_ties(rows)
        for a, b in zip(rows, rows[1:], strict=False):
            a["p_above_next"] = list(probability_of_improvement(mats[a["controller"]], mats[b["controller"]],
                                                                f"{tag}/{a['controller']}>{b['controller']}"))
        taus = np.array(PROFILE_TAUS)
        curves, bands = performance_profile(mats, taus, tag)
        out.append({"engine": engine, "tasks": list(names), "n_runs": int(next(iter(mats.values())).size),
                    "rows": rows, "taus": list(PROFILE_TAUS),
                    "profile": {c: [float(v) for v in curves[c]] for c in mats},
                    "profile_band": {c: [[float(v) for v in bands[c][0]], [float(v) for v in bands[c][1]]]
                                     for c in mats}})
    return out


def _reused(jobs: list[BoardJob], boards: list[Path]) -> tuple[list[dict[str, Any]], list[int]]:
    """The rows of the jobs whose run the given boards hold (put in place), and the indices of the
    jobs to run (:mod:`snake_mj.experiments.board_reuse`)."""
    results: list[dict[str, Any]] = [{} for _ in jobs]
    found = board_reuse.index(boards)
    hits: list[tuple[int, Path]] = []
    todo: list[int] = []
    for i, j in enumerate(jobs):
        src = found.get(job_key(j)) if found and board_reuse.reusable(j.kind) else None
        if src is None:
            todo.append(i)
        else:
            hits.append((i, src))
    for (i, _), row in zip(hits, board_reuse.take([(src, Path(jobs[i].out_dir), jobs[i].label) for i, src in hits]),
                           strict=True):
        results[i] = row
    return results, todo


def _learned_rows(task: str, engines: tuple[str, ...], names: list[str], mode: str
                  ) -> list[tuple[str, str, str, tuple[str, ...]]]:
    """(label, kind, engine, overrides) of the learned policies' rows of one task."""
    from snake_mj.scenarios.gains import policy_path, toml_value

    rows = []
    if mode == "none":
        return rows
    for name in names:
        for e in engines:
            for trained in (engines if mode == "transfer" else (e,)):
                path = policy_path(task, name, trained)
                if not path.is_file():
                    continue
                label = LEARNED[name] + (f" [trained on {trained}]" if mode == "transfer" else "")
                rows.append((label, "policy", e, (f"controller.path={toml_value(str(path))}",)))
    return rows


def aggregate(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (controller, task, engine), ranked within each (task, engine) by the IQM of its
    seeds' scores (:mod:`snake_mj.experiments.board_stats`): the IQM with its stratified bootstrap
    95 % interval (``iqm``, ``iqm_lo``, ``iqm_hi``), the success rate with its Wilson interval, the
    mean score, the mean of each score term over the successful seeds (``terms``), the mean metrics
    over the completed seeds, the distinct reasons of the failed seeds, the ``rank`` and
    ``tied_with_above`` (its interval overlaps the one above), and the probability that its seeds
    score above the next row's (``p_above_next`` with its interval)."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in results:
        groups.setdefault((r["controller"], r["task"], r["engine"]), []).append(r)
    rows = []
    for (ctrl, task, engine), rs in groups.items():
        scores = [float(r["score"]) for r in rs]
        point, lo, hi = iqm(scores, f"{task}/{ctrl}/{engine}")
        mean, ci = mean_ci95(scores)
        k = sum(bool(r.get("success")) for r in rs)
        won = [r for r in rs if r.get("success") and r.get("terms")]
        done = [r["metrics"] for r in rs if r.get("status") == "completed"]
        metrics = {key: mean_of_present([m.get(key) for m in done]) for key in METRIC_KEYS}
        counts = failure_counts(rs)
        rows.append({"controller": ctrl, "task": task, "engine": engine, "n_seeds": len(rs), "successes": k,
                     "success_rate": k / len(rs), "success_wilson": list(wilson(k, len(rs))),
                     "iqm": point, "iqm_lo": lo, "iqm_hi": hi, "score_mean": mean, "score_ci95": ci,
                     "terms": {name: mean_of_present([r["terms"].get(name) for r in won]) for name in
                               dict.fromkeys(n for r in won for n in r["terms"])},
                     "metrics": metrics, "failures": sorted(counts), "failure_counts": counts, "scores": scores})
    rows.sort(key=lambda r: (r["task"], r["engine"], -r["iqm"], -r["success_rate"], r["controller"]))
    for (task, engine) in dict.fromkeys((r["task"], r["engine"]) for r in rows):
        panel = [r for r in rows if r["task"] == task and r["engine"] == engine]
        mark_ties(panel)
        for a, b in zip(panel, panel[1:], strict=False):
            a["p_above_next"] = list(probability_of_improvement(a["scores"], b["scores"],
                                                                f"{task}/{engine}/{a['controller']}>{b['controller']}"))
    return rows


def markdown(result: dict[str, Any]) -> str:
    """``leaderboard.md``: the settings, across tasks, then per task its formula and per engine the
    ranked rows with their terms (:mod:`snake_mj.experiments.board_text`)."""
    prov = result["provenance"]
    lines = [f"# snake_mj leaderboard (format v{result['version']})", "",
             f"{result['seeds']} seed(s) (from {result.get('seed_start', 0)}) × {result['duration_s']:g} s per run; "
             f"gains: {result.get('gains', 'book')}; engines: {', '.join(result['engines'])}; "
             f"commit {prov.get('git_commit') or prov.get('source_sha256', '?')}; "
             f"wall time {result['wall_time_s']:.0f} s{reused_note(result)}. "
             "Rank by the IQM of the seeds' scores; `=` marks a row whose "
             "95 % interval (rliable's stratified bootstrap, seeded) overlaps the one above: a tie.", ""]
    if result.get("across_tasks"):
        lines += ["## Across tasks", "", *across_lines(result["across_tasks"])]
    if result.get("gains") in ("both", "all"):
        lines += ["## Tuned against the book's gains", "", *tuned_lines(result)]
    if result.get("learned") == "transfer":
        lines += ["## Transfer between the engines", "", *transfer_lines(result)]
    elif learned_lines(result):
        lines += ["## The learned policies against the book's best law", "", *learned_lines(result)]
    for t in result["tasks"]:
        lines += [f"## {t['name']}", "", t["description"], "", *task_lines(result, t)]
    return "\n".join(lines) + "\n"


__all__ = ["BOARD_VERSION", "BOOK_CONTROLLERS", "BenchTask", "BoardJob", "across_tasks", "aggregate", "load_task",
           "markdown", "run", "task_names"]
