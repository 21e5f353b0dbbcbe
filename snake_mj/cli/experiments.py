"""The ``snake-mj`` commands that compose runs: ``study``, ``leaderboard``, ``sweep``, ``crosscheck``,
``bench`` (the studies themselves are :mod:`snake_mj.experiments`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from snake_mj.cli.common import EXIT_DIVERGED, EXIT_OK, QUIET_HELP, InputError, add_executor, checked_duration, fail
from snake_mj.scenarios import ENGINES


def cmd_study(args: argparse.Namespace) -> int:
    from snake_mj.experiments.study import load_study, run_study

    study = load_study(args.name)
    checked_duration(args)
    if args.jobs < 1:
        raise InputError(f"--jobs {args.jobs}: must be >= 1")
    engines = None if args.engine == "both" else (args.engine,)
    if engines and engines[0] not in study.engines:
        raise InputError(f"--engine {args.engine}: study {study.name!r} is about {list(study.engines)}")
    out = Path(args.out) if args.out else None
    res = run_study(study, engines, args.duration, out, jobs=args.jobs, rrd=not args.no_rrd, quiet=args.quiet,
                    resume=args.resume)
    print((Path(res["out"]) / "claims.md").read_text())
    print(f"output: {res['out']}")
    bad = [r for r in res["runs"] if r["status"] in ("failed", "diverged")]
    if bad:
        return fail("; ".join(f"{r['label']} on {r['engine']}: {r['status']}: {r['reason']}" for r in bad),
                     EXIT_DIVERGED)
    return EXIT_OK


def cmd_leaderboard(args: argparse.Namespace) -> int:
    from snake_mj.experiments import leaderboard

    seeds = 2 if args.quick else (10 if args.seeds is None else args.seeds)
    duration = checked_duration(args) or (10.0 if args.quick else 60.0)
    engines = ENGINES if args.engine == "both" else (args.engine,)
    res = leaderboard.run(args.tasks, args.controllers, seeds, engines, duration, Path(args.out) if args.out else None,
                          workers=args.workers, executor=args.executor, address=args.address, gains=args.gains,
                          seed_start=args.seed_start, figures=args.figures, quiet=args.quiet, learned=args.learned,
                          reuse=tuple(Path(d) for d in args.reuse or ()))
    print((Path(res["out"]) / "leaderboard.md").read_text())
    print(f"output: {res['out']}")
    return EXIT_OK


def _add_figures_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument("--figures", action="store_true", help="also write every run's figures (off: most of a short "
                   "run's cost; `snake-mj figures RUN_DIR` renders them later)")


def cmd_sweep(args: argparse.Namespace) -> int:
    from snake_mj.experiments import sweep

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


def add_study(sub: Any) -> None:
    from snake_mj.experiments.study import study_names

    p = sub.add_parser("study", help="a book chapter's scenarios on both engines, overlaid figures, the "
                       "chapter's claims decided (claims.md, claims.json)")
    p.add_argument("name", help=f"study name ({', '.join(study_names())}) or path to a study TOML file")
    p.add_argument("--engine", choices=("analytic", "mujoco", "both"), default="both")
    p.add_argument("--duration", type=float, help="simulated seconds per run (default: each scenario's, 300 s)")
    p.add_argument("--out", help="output folder (default runs/study-<name>-<UTC stamp>/)")
    p.add_argument("--jobs", type=int, default=1, help="runs in parallel processes (default 1)")
    p.add_argument("--no-rrd", action="store_true", help="do not write run.rrd for the runs")
    p.add_argument("--resume", action="store_true", help="reuse the runs already in --out (same resolved scenario): "
                   "decide the claims again without rerunning them")
    p.add_argument("--quiet", action="store_true", help=QUIET_HELP)
    p.set_defaults(func=cmd_study)


def add_leaderboard(sub: Any) -> None:
    p = sub.add_parser("leaderboard", help="every controller on the versioned benchmark tasks over seeds: "
                       "success rate, score with its 95 %% interval (leaderboard.md, .json, .png)")
    p.add_argument("--tasks", nargs="+", help="task names (default: all; see `snake-mj list --tasks`)")
    p.add_argument("--controllers", nargs="+", help="controller kinds or module:Class, book (the book's laws), or "
                   "ppo / sac (the shipped policies; default: the book's laws and the shipped policies)")
    p.add_argument("--seeds", type=int, help="seeds per (task, controller, engine) (default 10)")
    p.add_argument("--engine", choices=("analytic", "mujoco", "both"), default="both")
    p.add_argument("--duration", type=float, help="simulated seconds per run (default 60)")
    p.add_argument("--quick", action="store_true", help="2 seeds of 10 s")
    p.add_argument("--seed-start", type=int, default=0, metavar="K", help="evaluate on seeds K..K+S-1 (default 0)")
    p.add_argument("--gains", default="book", metavar="book|tuned|hand|both|all|FILE",
                   help="the book's gains (default), the shipped tuned ones, a documented hand-tune, book and tuned "
                        "side by side (both), those and the hand-tunes (all), or a TOML file")
    p.add_argument("--learned", choices=("own", "transfer", "none"), default="own",
                   help="the shipped PPO and SAC policies' rows: each engine's own (default), every engine's on "
                        "each (the transfer gap), or none")
    _add_figures_flag(p)
    add_executor(p, jobs_alias=True)
    p.add_argument("--out", help="output folder (default runs/leaderboard-<UTC stamp>/); a board run again into "
                   "it runs only what changed: the runs of the book's laws and the shipped policies it holds, of "
                   "the same code, are reused")
    p.add_argument("--reuse", nargs="+", metavar="BOARD_DIR", help="earlier boards whose runs of the book's laws and "
                   "the shipped policies are reused where they are the same run of the same code (a user's "
                   "controller is always run)")
    p.add_argument("--quiet", action="store_true", help=QUIET_HELP)
    p.set_defaults(func=cmd_leaderboard)


def add_sweep(sub: Any) -> None:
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


def cmd_crosscheck(args: argparse.Namespace) -> int:
    from snake_mj.experiments import crosscheck

    checked_duration(args)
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
        return fail("; ".join(f"{name} on {e}: {res.cases[name][f'status_{e}']}: {res.cases[name][f'reason_{e}']}"
                               for name in res.diverged for e in ("mujoco", "analytic")
                               if res.cases[name][f"status_{e}"] != "completed"), EXIT_DIVERGED)
    return EXIT_OK if res.passed else 1


def add_crosscheck(sub) -> None:
    p = sub.add_parser("crosscheck", help="same inputs on MuJoCo and on the analytic model, gaps quantified")
    p.add_argument("scenario", nargs="?", help="one scenario instead of the default case set")
    p.add_argument("--duration", type=float, help="simulated seconds per case (default: the scenario's)")
    p.add_argument("--out", help="output folder (default runs/crosscheck)")
    p.add_argument("--workers", type=int, help="parallel processes (default: CPU count)")
    p.add_argument("--quiet", action="store_true", help=QUIET_HELP)
    p.set_defaults(func=cmd_crosscheck)


def cmd_bench(args: argparse.Namespace) -> int:
    from snake_mj.experiments import bench

    out = Path(args.out or "runs/bench")
    result = bench.run(quick=args.quick, out=out, memory=args.memory, repeats=args.repeats)
    print(bench.table(result))
    print(f"output: {out / 'bench.json'}, {out / 'scaling.png'}")
    return EXIT_OK


def add_bench(sub) -> None:
    p = sub.add_parser("bench", help="cost per control step against the physics floor and the numpy path, "
                       "measured in the same run; scaling in n; peak memory")
    p.add_argument("--quick", action="store_true", help="a short set of short cases (CI)")
    p.add_argument("--memory", action="store_true", help="also 300 s and 3000 s runs on both engines (long)")
    p.add_argument("--repeats", type=int, default=None,
                   help="timed loops per case, the fastest kept (default 3, with --quick 1; memory cases once)")
    p.add_argument("--out", help="folder for bench.json, startup.json, scaling.png (default runs/bench)")
    p.set_defaults(func=cmd_bench)


__all__ = ["add_bench", "add_crosscheck", "add_leaderboard", "add_study", "add_sweep"]
