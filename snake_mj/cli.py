"""``snake-mj`` command line. Exit status: 0 success, 2 bad input, 3 diverged or failed run."""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Any

import snake_mj
from snake_mj._cli_common import (
    EXIT_DIVERGED,
    EXIT_INPUT,
    EXIT_OK,
    QUIET_HELP,
    InputError,
    add_executor,
    checked_duration,
    fail,
)
from snake_mj._cli_tools import EXTRA_COMMANDS
from snake_mj.errors import ControlPeriodError, ParameterError, RenderUnavailable, ScenarioError
from snake_mj.scenarios import ENGINES


def cmd_list(args: argparse.Namespace) -> int:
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
        print(f"{name:<{width}}  engines={','.join(sc.engines):<16} controller={kind:<18} available  "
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


def cmd_run(args: argparse.Namespace) -> int:
    from snake_mj import api
    from snake_mj.scenarios import load

    overrides = list(args.set or [])
    if args.seed is not None:
        overrides.append(f"seed={args.seed}")
    if checked_duration(args) is not None:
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
        return fail(f"{res.status}: {res.reason} (partial outputs saved in {out})", EXIT_DIVERGED)
    return EXIT_OK


def cmd_study(args: argparse.Namespace) -> int:
    from snake_mj.study import load_study, run_study

    study = load_study(args.name)
    checked_duration(args)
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
        return fail("; ".join(f"{r['label']} on {r['engine']}: {r['status']}: {r['reason']}" for r in bad),
                     EXIT_DIVERGED)
    return EXIT_OK


def cmd_leaderboard(args: argparse.Namespace) -> int:
    from snake_mj import leaderboard

    seeds = 2 if args.quick else (10 if args.seeds is None else args.seeds)
    duration = checked_duration(args) or (10.0 if args.quick else 60.0)
    engines = ENGINES if args.engine == "both" else (args.engine,)
    res = leaderboard.run(args.tasks, args.controllers, seeds, engines, duration, Path(args.out) if args.out else None,
                          workers=args.workers, executor=args.executor, address=args.address, gains=args.gains,
                          seed_start=args.seed_start, figures=args.figures, quiet=args.quiet)
    print((Path(res["out"]) / "leaderboard.md").read_text())
    print(f"output: {res['out']}")
    return EXIT_OK


def _add_figures_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument("--figures", action="store_true", help="also write every run's figures (off: most of a short "
                   "run's cost; `snake-mj figures RUN_DIR` renders them later)")


def cmd_sweep(args: argparse.Namespace) -> int:
    from snake_mj import sweep

    checked_duration(args)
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
    add_executor(p, jobs_alias=True)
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
    add_executor(p)
    p.add_argument("--out", help="output folder (default runs/sweep-<scenario>/; rerun to resume)")
    p.add_argument("--quiet", action="store_true", help=QUIET_HELP)
    p.set_defaults(func=cmd_sweep)
    for extra in EXTRA_COMMANDS:
        extra(sub)
    return ap


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"snake-mj: warning: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    warnings.showwarning = _show_warning
    ap = build_parser()
    args = ap.parse_args(argv)
    if args.command == "compare" and len(args.run_dirs) < 2:
        return fail("compare needs at least two run folders", EXIT_INPUT)
    from snake_mj.provenance import set_command

    set_command(sys.argv[1:] if argv is None else list(argv))  # the results' provenance names it
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            return int(args.func(args))
    except (ScenarioError, ParameterError, ControlPeriodError, InputError, RenderUnavailable) as e:
        return fail(str(e), EXIT_INPUT)
    except FileNotFoundError as e:
        return fail(f"{e.filename}: no such file or folder", EXIT_INPUT)
    except KeyboardInterrupt:
        return fail("interrupted", 130)
    finally:
        set_command(None)


if __name__ == "__main__":
    sys.exit(main())
