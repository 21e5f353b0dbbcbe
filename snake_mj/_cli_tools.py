"""The ``snake-mj`` commands that check the engines and render outputs (private; :mod:`snake_mj.cli`
adds them to its parser): crosscheck, render, bench, compile, figures, tune, report."""

from __future__ import annotations

import argparse
from pathlib import Path

from snake_mj._cli_common import EXIT_DIVERGED, EXIT_OK, QUIET_HELP, InputError, add_executor, checked_duration, fail
from snake_mj.scenarios import ENGINES


def cmd_crosscheck(args: argparse.Namespace) -> int:
    from snake_mj import crosscheck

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

        overrides = [f"duration_s={args.duration!r}"] if checked_duration(args) is not None else []
        sc = load(args.target, overrides)
        run_dir = api.default_out_dir(sc, args.engine)
        res = api.simulate(sc, args.engine)
        api.write_run(res, run_dir, rrd=True, scenario=sc)
        if res.status != "completed":
            return fail(f"{res.status}: {res.reason} (partial outputs saved in {run_dir})", EXIT_DIVERGED)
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
    result = bench.run(quick=args.quick, out=out, memory=args.memory, repeats=args.repeats)
    print(bench.table(result))
    print(f"output: {out / 'bench.json'}, {out / 'scaling.png'}")
    return EXIT_OK


def _add_bench(sub) -> None:
    p = sub.add_parser("bench", help="cost per control step against the physics floor and the numpy path, "
                       "measured in the same run; scaling in n; peak memory")
    p.add_argument("--quick", action="store_true", help="a short set of short cases (CI)")
    p.add_argument("--memory", action="store_true", help="also 300 s and 3000 s runs on both engines (long)")
    p.add_argument("--repeats", type=int, default=None,
                   help="timed loops per case, the fastest kept (default 3, with --quick 1; memory cases once)")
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

    add_parser(sub, add_executor)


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


EXTRA_COMMANDS: list = [_add_crosscheck, _add_render, _add_bench, _add_compile, _add_figures, _add_tune,
                        _add_report]
