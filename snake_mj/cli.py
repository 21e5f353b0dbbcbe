"""``snake-mj`` command line. Exit status: 0 success, 2 bad input, 3 diverged or failed run."""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path
from typing import Any

import snake_mj
from snake_mj.errors import ControlPeriodError, ParameterError, RenderUnavailable, ScenarioError
from snake_mj.scenarios import ENGINES

EXIT_OK, EXIT_INPUT, EXIT_DIVERGED = 0, 2, 3

QUIET_HELP = "no progress bar (runs done, failures, ETA; shown only when stderr is a terminal)"


class InputError(Exception):
    """Bad command-line input (exit 2)."""


def _fail(msg: str, code: int) -> int:
    print(f"snake-mj: {msg}", file=sys.stderr)
    return code


def cmd_list(args: argparse.Namespace) -> int:
    from controllers import PLANNED
    from snake_mj.scenarios import catalog_names, load

    if getattr(args, "tasks", False):
        from snake_mj.leaderboard import RETIRED, load_task, task_names

        for name in task_names(include_retired=True):
            t = load_task(name)
            retired = f"  RETIRED: {RETIRED[name][0]}" if name in RETIRED else ""
            print(f"{t.name}  robot={t.robot_kind}  base={t.base}  set={list(t.overrides)}{retired}\n"
                  f"    {t.description}\n    success: {t.success}; score scales: {t.scales}")
        return EXIT_OK

    width = max(len(n) for n in catalog_names())
    for name in catalog_names():
        sc = load(name)
        kind = sc.controller_kind
        avail = "unavailable (not implemented yet)" if kind in PLANNED else "available"
        print(f"{name:<{width}}  engines={','.join(sc.engines):<16} controller={kind:<18} {avail}  "
              f"{sc.description}")
    return EXIT_OK


def _progress(total_steps: int, quiet: bool):
    if quiet or not sys.stderr.isatty():
        return None, None
    from tqdm import tqdm

    bar = tqdm(total=total_steps, unit="step", unit_scale=True, file=sys.stderr, dynamic_ncols=True)
    last = [0]

    def update(k: int) -> None:
        bar.update(k - last[0])
        last[0] = k

    return update, bar


def _print_metrics(m: dict[str, Any], out: Path) -> None:
    from snake_mj.metrics import MAIN_KEYS

    for k in m.get("main_metrics") or MAIN_KEYS:
        v = m.get(k)
        if v is None:
            v = "null"
        elif isinstance(v, list):
            v = "[" + ", ".join(f"{x:.4g}" for x in v) + "]"
        elif isinstance(v, float):
            v = f"{v:.4g}"
        print(f"  {k:<28} {v}")
    print(f"  {'status':<28} {m['status']}")
    print(f"output: {out}")


def _duration(args: argparse.Namespace) -> float | None:
    """``--duration`` checked (a positive finite number of seconds) or None when not given."""
    d = args.duration
    if d is not None and not (d > 0 and math.isfinite(d)):
        raise InputError(f"--duration {d}: must be a positive number of seconds")
    return d


def cmd_run(args: argparse.Namespace) -> int:
    from snake_mj import api
    from snake_mj.scenarios import load

    overrides = list(args.set or [])
    if args.seed is not None:
        overrides.append(f"seed={args.seed}")
    if _duration(args) is not None:
        overrides.append(f"duration_s={args.duration!r}")
    if args.gains != "book" or args.task:
        from snake_mj.gains import choice

        if args.task and args.gains != "tuned":
            raise InputError(f"--task {args.task}: only with --gains tuned (it names whose tuned gains to use)")
        # the gains before the --set items, so that an explicit --set still wins
        overrides = choice(args.gains, args.task, load(args.scenario, overrides).controller_kind, args.engine)[1] \
            + overrides
    sc = load(args.scenario, overrides)
    if args.video:  # fail before simulating, not after
        from snake_mj.render import check_backend

        check_backend()
    out = Path(args.out) if args.out else api.default_out_dir(sc, args.engine)
    from snake_mj.build import run_config

    cfg = run_config(sc)
    steps = int(round(cfg.duration_s / cfg.control_dt_s))
    update, bar = _progress(steps, args.quiet)
    try:
        res = api.simulate(sc, args.engine, progress=update)
    finally:
        if bar is not None:
            bar.close()
    ro = api.write_run(res, out, rrd=not args.no_rrd, video=args.video, scenario=sc)
    if not args.quiet:
        print(f"{sc.name} on {args.engine}: {res.steps} control steps in {res.wall_time_s:.1f} s")
        _print_metrics(ro.metrics, out)
    if res.status != "completed":  # diverged or failed: the reason, outputs kept
        return _fail(f"{res.status}: {res.reason} (partial outputs saved in {out})", EXIT_DIVERGED)
    return EXIT_OK


def cmd_study(args: argparse.Namespace) -> int:
    from snake_mj.study import load_study, run_study

    study = load_study(args.name)
    _duration(args)
    if args.jobs < 1:
        raise InputError(f"--jobs {args.jobs}: must be >= 1")
    engines = None if args.engine == "both" else (args.engine,)
    if engines and engines[0] not in study.engines:
        raise InputError(f"--engine {args.engine}: study {study.name!r} is about {list(study.engines)}")
    out = Path(args.out) if args.out else None
    res = run_study(study, engines, args.duration, out, jobs=args.jobs, rrd=not args.no_rrd, quiet=args.quiet)
    print((Path(res["out"]) / "claims.md").read_text())
    print(f"output: {res['out']}")
    bad = [r for r in res["runs"] if r["status"] in ("failed", "diverged")]
    if bad:
        return _fail("; ".join(f"{r['label']} on {r['engine']}: {r['status']}: {r['reason']}" for r in bad),
                     EXIT_DIVERGED)
    return EXIT_OK


def cmd_leaderboard(args: argparse.Namespace) -> int:
    from snake_mj import leaderboard

    seeds = 2 if args.quick else (10 if args.seeds is None else args.seeds)
    duration = _duration(args) or (10.0 if args.quick else 60.0)
    engines = ENGINES if args.engine == "both" else (args.engine,)
    res = leaderboard.run(args.tasks, args.controllers, seeds, engines, duration, Path(args.out) if args.out else None,
                          workers=args.workers, executor=args.executor, address=args.address, gains=args.gains,
                          seed_start=args.seed_start, figures=args.figures, quiet=args.quiet)
    print((Path(res["out"]) / "leaderboard.md").read_text())
    print(f"output: {res['out']}")
    return EXIT_OK


def _add_executor(p: argparse.ArgumentParser, jobs_alias: bool = False) -> None:
    """``--executor``, ``--workers`` (``--jobs`` too on the leaderboard) and ``--address``."""
    from snake_mj.executor import EXECUTORS

    p.add_argument("--executor", choices=EXECUTORS, default="local",
                   help="local: a process pool (default); ray: Ray tasks (pip install -e '.[ray]')")
    names = ("--workers", "--jobs") if jobs_alias else ("--workers",)
    p.add_argument(*names, dest="workers", type=int, metavar="K",
                   help="runs in parallel: local processes (default 1), or the CPUs of the local Ray started "
                        "(default: all), or the most runs in flight on a joined cluster (default: its CPUs)")
    p.add_argument("--address", help="with --executor ray: 'auto' or HOST:PORT joins an existing Ray cluster "
                   "(default: start a local one with --workers CPUs)")


def _add_figures_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument("--figures", action="store_true", help="also write every run's figures (off: most of a short "
                   "run's cost; `snake-mj figures RUN_DIR` renders them later)")


def cmd_sweep(args: argparse.Namespace) -> int:
    from snake_mj import sweep

    _duration(args)
    if args.random and args.samples < 1:
        raise InputError(f"--samples {args.samples}: at least one sample")
    engines = ENGINES if args.engine == "both" else (args.engine,)
    t = sweep.run(args.scenario, sweep.parse_grid(args.grid or []), sweep.parse_random(args.random or []),
                  args.samples, args.seeds, engines, args.duration, Path(args.out) if args.out else None,
                  args.workers, args.executor, args.address, figures=args.figures, quiet=args.quiet)
    bad = [r for r in t["rows"] if r["status"] == "failed"]
    print(f"{len(t['rows'])} runs: {t['ran']} run now, {t['skipped']} skipped (already complete), "
          f"{t['retried']} retried once, {len(bad)} failed; table sweep.csv / sweep.json")
    return EXIT_OK


def cmd_compare(args: argparse.Namespace) -> int:
    from snake_mj.compare import compare

    res = compare([Path(d) for d in args.run_dirs], Path(args.out))
    print(res.read_text() if res.suffix == ".md" else res)
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="snake-mj", description="MuJoCo benchmark for planar snake-robot control "
                                 "(Mukherjee, Kar, Mukherjee 2021).")
    ap.add_argument("--version", action="version", version=f"snake-mj {snake_mj.__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("list", help="list the scenario catalog (--tasks: the benchmark tasks)")
    p.add_argument("--tasks", action="store_true", help="list the versioned benchmark tasks with their definitions")
    p.set_defaults(func=cmd_list)
    p = sub.add_parser("run", help="run a scenario and write its run folder")
    p.add_argument("scenario", help="catalog name or path to a scenario TOML file")
    p.add_argument("--engine", choices=("mujoco", "analytic"), default="mujoco")
    p.add_argument("--duration", type=float, help="simulated seconds (overrides duration_s)")
    p.add_argument("--out", help="output folder (default runs/<scenario>-<engine>-<UTC stamp>/)")
    p.add_argument("--seed", type=int, help="seed of the random friction schedule")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key (TOML value)")
    p.add_argument("--no-rrd", action="store_true", help="do not write run.rrd")
    p.add_argument("--video", action="store_true", help="also render video.mp4 off-screen (EGL), at most 60 s long")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    p.add_argument("--gains", default="book", metavar="book|tuned|FILE",
                   help="the book's gains (default), the shipped tuned ones of --task, or a TOML overrides file")
    p.add_argument("--task", help="with --gains tuned: the task whose tuned gains to use (a scenario is not a task)")
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("compare", help="overlay two or more runs: figures and a metrics table")
    p.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    p.add_argument("--out", required=True, help="output folder")
    p.set_defaults(func=cmd_compare)
    from snake_mj.study import study_names

    p = sub.add_parser("study", help="a book chapter's scenarios on both engines, overlaid figures, the "
                       "chapter's claims decided (claims.md, claims.json)")
    p.add_argument("name", help=f"study name ({', '.join(study_names())}) or path to a study TOML file")
    p.add_argument("--engine", choices=("analytic", "mujoco", "both"), default="both")
    p.add_argument("--duration", type=float, help="simulated seconds per run (default: each scenario's, 300 s)")
    p.add_argument("--out", help="output folder (default runs/study-<name>-<UTC stamp>/)")
    p.add_argument("--jobs", type=int, default=1, help="runs in parallel processes (default 1)")
    p.add_argument("--no-rrd", action="store_true", help="do not write run.rrd for the runs")
    p.add_argument("--quiet", action="store_true", help=QUIET_HELP)
    p.set_defaults(func=cmd_study)
    p = sub.add_parser("leaderboard", help="every controller on the versioned benchmark tasks over seeds: "
                       "success rate, score with its 95 %% interval (leaderboard.md, .json, .png)")
    p.add_argument("--tasks", nargs="+", help="task names (default: all; see `snake-mj list --tasks`)")
    p.add_argument("--controllers", nargs="+", help="controller kinds or module:Class (default: the book's)")
    p.add_argument("--seeds", type=int, help="seeds per (task, controller, engine) (default 10)")
    p.add_argument("--engine", choices=("analytic", "mujoco", "both"), default="both")
    p.add_argument("--duration", type=float, help="simulated seconds per run (default 60)")
    p.add_argument("--quick", action="store_true", help="2 seeds of 10 s")
    p.add_argument("--seed-start", type=int, default=0, metavar="K", help="evaluate on seeds K..K+S-1 (default 0)")
    p.add_argument("--gains", default="book", metavar="book|tuned|both|FILE",
                   help="the book's gains (default), the shipped tuned ones, both side by side, or a TOML file")
    _add_figures_flag(p)
    _add_executor(p, jobs_alias=True)
    p.add_argument("--out", help="output folder (default runs/leaderboard-<UTC stamp>/)")
    p.add_argument("--quiet", action="store_true", help=QUIET_HELP)
    p.set_defaults(func=cmd_leaderboard)
    p = sub.add_parser("sweep", help="a scenario over a grid / random samples of its keys, seeds and engines; "
                       "resumable (sweep.csv, sweep.json, figures)")
    p.add_argument("scenario")
    p.add_argument("--grid", action="append", metavar="KEY=V1,V2,...", help="values of a key (TOML), repeatable")
    p.add_argument("--random", action="append", metavar="KEY=LO:HI", help="a key drawn uniformly, repeatable")
    p.add_argument("--samples", type=int, default=1, help="random draws per grid point (default 1)")
    p.add_argument("--seeds", type=int, default=1, help="seeds 0..N-1 per point (default 1)")
    p.add_argument("--engine", choices=("analytic", "mujoco", "both"), default="mujoco")
    p.add_argument("--duration", type=float, help="simulated seconds per run (default: the scenario's)")
    _add_figures_flag(p)
    _add_executor(p)
    p.add_argument("--out", help="output folder (default runs/sweep-<scenario>/; rerun to resume)")
    p.add_argument("--quiet", action="store_true", help=QUIET_HELP)
    p.set_defaults(func=cmd_sweep)
    for extra in _EXTRA_COMMANDS:
        extra(sub)
    return ap


def cmd_crosscheck(args: argparse.Namespace) -> int:
    from snake_mj import crosscheck

    _duration(args)
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers {args.workers}: must be >= 1")
    out = Path(args.out or "runs/crosscheck")
    cases = crosscheck.cases_for(args.scenario)
    res = crosscheck.run(cases, args.duration, out, workers=args.workers, quiet=args.quiet)
    cols = ("distance_mujoco_m", "distance_analytic_m", "max_cm_gap_ratio", "rms_head_angle_gap_rad",
            "forward_speed_ratio", "max_angle_gap_rad")
    width = max(len(k) for k in res.cases)
    print(f"{'case':<{width}}  " + "  ".join(f"{c:>22}" for c in cols) + "  verdict")
    for name, g in res.cases.items():
        verdict = "ok" if g["passed"] else "MISS"
        if g["threshold"] is None:
            verdict = "reported"
        if name in res.diverged:
            verdict = "; ".join(f"{e}: {g[f'status_{e}']}" for e in ("mujoco", "analytic")
                                if g[f"status_{e}"] != "completed")
        print(f"{name:<{width}}  " + "  ".join(f"{g[c]:>22.4g}" if g[c] is not None else f"{'null':>22}"
                                               for c in cols) + f"  {verdict}")
    worst = res.worst_max_cm_gap_ratio
    print(f"worst max_cm_gap_ratio {'null' if worst is None else f'{worst:.4g}'}; {res.wall_time_s:.0f} s; "
          f"output: {out}")
    if res.diverged:  # as `run`: exit 3 with the reasons
        return _fail("; ".join(f"{name} on {e}: {res.cases[name][f'status_{e}']}: {res.cases[name][f'reason_{e}']}"
                               for name in res.diverged for e in ("mujoco", "analytic")
                               if res.cases[name][f"status_{e}"] != "completed"), EXIT_DIVERGED)
    return EXIT_OK if res.passed else 1


def _add_crosscheck(sub) -> None:
    p = sub.add_parser("crosscheck", help="same inputs on MuJoCo and on the analytic model, gaps quantified")
    p.add_argument("scenario", nargs="?", help="one scenario instead of the default case set")
    p.add_argument("--duration", type=float, help="simulated seconds per case (default: the scenario's)")
    p.add_argument("--out", help="output folder (default runs/crosscheck)")
    p.add_argument("--workers", type=int, help="parallel processes (default: CPU count)")
    p.add_argument("--quiet", action="store_true", help=QUIET_HELP)
    p.set_defaults(func=cmd_crosscheck)


def _parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise InputError(f"--size {text!r}: expected WIDTHxHEIGHT, e.g. 640x480") from None
    return w, h


def cmd_render(args: argparse.Namespace) -> int:
    from snake_mj import api, render

    size = _parse_size(args.size)
    try:  # the flags checked before the backend and before a scenario is simulated
        render.check_options(args.fps, args.speed, size)
    except ValueError as e:
        raise InputError(str(e)) from None
    render.check_backend()
    target = Path(args.target)
    if (target / "metrics.json").exists():
        run_dir = target
    else:  # a scenario: run it first
        from snake_mj.scenarios import load

        overrides = [f"duration_s={args.duration!r}"] if _duration(args) is not None else []
        sc = load(args.target, overrides)
        run_dir = api.default_out_dir(sc, args.engine)
        res = api.simulate(sc, args.engine)
        api.write_run(res, run_dir, rrd=True, scenario=sc)
        if res.status != "completed":
            return _fail(f"{res.status}: {res.reason} (partial outputs saved in {run_dir})", EXIT_DIVERGED)
    ghost = Path(args.ghost) if args.ghost else None
    if ghost is not None and not (ghost / "metrics.json").exists():
        raise InputError(f"{ghost}: not a run folder (metrics.json expected)")
    out = Path(args.out) if args.out else run_dir / "video.mp4"
    try:
        v = render.render_run(run_dir, out, ghost_dir=ghost, fps=args.fps, size=size, camera=args.camera,
                              speed=args.speed)
    except ValueError as e:
        raise InputError(str(e)) from None
    print(f"{out}: {v.frames} frames {v.size[0]}x{v.size[1]} at {v.fps:g} fps "
          f"(rendered at {v.fps_rendered:.1f} frames/s)")
    return EXIT_OK


def _add_render(sub) -> None:
    p = sub.add_parser("render", help="off-screen (EGL) MP4 video of a run folder or of a scenario")
    p.add_argument("target", metavar="RUN_DIR|SCENARIO")
    p.add_argument("ghost", nargs="?", metavar="RUN_DIR2", help="overlay a second run as a translucent ghost")
    p.add_argument("--out", help="output MP4 (default RUN_DIR/video.mp4)")
    p.add_argument("--fps", type=float, default=30.0, help="frames per second of the video (default 30)")
    p.add_argument("--size", default="640x480", help="WIDTHxHEIGHT in pixels (even numbers, default 640x480)")
    p.add_argument("--camera", default="track", help="camera name (planar: track, oblique; channel: track, top)")
    p.add_argument("--speed", type=float, help="playback speed-up (default: real time, at most 60 s of video)")
    p.add_argument("--engine", choices=("mujoco", "analytic"), default="mujoco", help="for a SCENARIO")
    p.add_argument("--duration", type=float, help="for a SCENARIO: simulated seconds")
    p.set_defaults(func=cmd_render)


def cmd_bench(args: argparse.Namespace) -> int:
    from snake_mj import bench

    out = Path(args.out or "runs/bench")
    result = bench.run(quick=args.quick, out=out, memory=args.memory)
    print(bench.table(result))
    print(f"output: {out / 'bench.json'}, {out / 'scaling.png'}")
    return EXIT_OK


def _add_bench(sub) -> None:
    p = sub.add_parser("bench", help="cost per control step against the physics floor and the numpy path, "
                       "measured in the same run; scaling in n; peak memory")
    p.add_argument("--quick", action="store_true", help="a short set of short cases (CI)")
    p.add_argument("--memory", action="store_true", help="also 300 s and 3000 s runs on both engines (long)")
    p.add_argument("--out", help="folder for bench.json, startup.json, scaling.png (default runs/bench)")
    p.set_defaults(func=cmd_bench)


def cmd_compile(args: argparse.Namespace) -> int:
    import time

    from snake_mj import precompile

    engines = ENGINES if args.engine == "both" else (args.engine,)
    t0 = time.perf_counter()
    try:
        rows = precompile.warm(args.scenarios or None, engines, args.workers, quiet=args.quiet)
    except ValueError as e:  # the settings, checked in one place (precompile.warm)
        raise InputError(str(e)) from None
    failed = [r for r in rows if r["status"] != "ok"]
    if not args.quiet:
        for r in rows:
            what = r.get("error") or (", ".join(r["compiled"]) if r["compiled"] else "nothing new")
            print(f"{r['scenario']:<24} {r['engine']:<8} {r['part']:<5} {r['seconds']:6.2f} s  {r['status']}: {what}")
    print(f"snake-mj compile: {len(rows)} warm-up runs in {time.perf_counter() - t0:.1f} s, {len(failed)} failed")
    return 1 if failed else EXIT_OK


def _add_compile(sub) -> None:
    p = sub.add_parser("compile", help="compile the numba kernels of scenarios into the on-disk cache, in "
                       "parallel processes (scripts/setup.sh runs it once for the whole catalogue)")
    p.add_argument("scenarios", nargs="*", help="catalog names or TOML paths (default: the whole catalogue)")
    p.add_argument("--engine", choices=("mujoco", "analytic", "both"), default="both")
    p.add_argument("--workers", type=int, help="processes (default: the CPU count)")
    p.add_argument("--quiet", action="store_true", help="only the summary line (no progress bar)")
    p.set_defaults(func=cmd_compile)


def cmd_figures(args: argparse.Namespace) -> int:
    from snake_mj.runfolder import write_views

    for d in args.run_dirs:
        made = write_views(Path(d), rrd=args.rrd)
        print(f"{d}: {len(made)} files written")
    return EXIT_OK


def _add_figures(sub) -> None:
    p = sub.add_parser("figures", help="render the figures (and the rrd) of run folders written without them "
                       "(sweeps, boards and tuning runs skip them)")
    p.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    p.add_argument("--rrd", action="store_true", help="also write run.rrd")
    p.set_defaults(func=cmd_figures)


def _add_tune(sub) -> None:
    from snake_mj.tune_output import add_parser

    add_parser(sub, _add_executor)



def cmd_report(args: argparse.Namespace) -> int:
    from snake_mj import report

    limit = report.MAX_RRD_MB if args.max_rrd_mb is None else args.max_rrd_mb
    if not limit >= 0:
        raise InputError(f"--max-rrd-mb {args.max_rrd_mb}: must be >= 0")
    pages = report.build([Path(d) for d in args.dirs], Path(args.out), Path(args.main) if args.main else None,
                         args.note or "", limit, args.summary or "")
    for p in pages:
        print(f"{p['file']:<40} {p['title']}  (commit {p['commit']})")
    print(f"{len(pages)} pages and index.md in {args.out}")
    return EXIT_OK


def _add_report(sub) -> None:
    p = sub.add_parser("report", help="the site's results pages from result folders (claims.json, leaderboard.json, "
                       "crosscheck.json, bench.json, tune.json, sweep.json, run folders)")
    p.add_argument("dirs", nargs="+", metavar="DIR", help="result folders, or folders holding them (searched)")
    p.add_argument("--out", default="docs/results", help="the pages' folder, emptied first (default docs/results)")
    p.add_argument("--main", metavar="RUN_DIR", help="the main job's run folder (default: the first run with a video)")
    p.add_argument("--note", help="a sentence shown at the top of every page (e.g. that the runs were shortened)")
    p.add_argument("--summary", help="a sentence for the index page only (scripts/make_results.sh: its wall time)")
    p.add_argument("--max-rrd-mb", type=float, help="copy a run's run.rrd up to this size in MB (default 50)")
    p.set_defaults(func=cmd_report)


_EXTRA_COMMANDS: list = [_add_crosscheck, _add_render, _add_bench, _add_compile, _add_figures, _add_tune,
                         _add_report]


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"snake-mj: warning: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    warnings.showwarning = _show_warning
    ap = build_parser()
    args = ap.parse_args(argv)
    if args.command == "compare" and len(args.run_dirs) < 2:
        return _fail("compare needs at least two run folders", EXIT_INPUT)
    from snake_mj.provenance import set_command

    set_command(sys.argv[1:] if argv is None else list(argv))  # the results' provenance names it
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            return int(args.func(args))
    except (ScenarioError, ParameterError, ControlPeriodError, InputError, RenderUnavailable) as e:
        return _fail(str(e), EXIT_INPUT)
    except FileNotFoundError as e:
        return _fail(f"{e.filename}: no such file or folder", EXIT_INPUT)
    except KeyboardInterrupt:
        return _fail("interrupted", 130)
    finally:
        set_command(None)


if __name__ == "__main__":
    sys.exit(main())
