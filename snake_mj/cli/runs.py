"""The ``snake-mj`` commands about single runs: ``list``, ``run``, ``compare``, ``render``, ``figures``.

Each command is a parser (``add_*``) and a handler (``cmd_*``) that parses its flags, calls the
library (:func:`snake_mj.api.run`, :mod:`snake_mj.experiments.compare`, :mod:`snake_mj.outputs`)
and prints.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from snake_mj.cli.common import EXIT_DIVERGED, EXIT_OK, InputError, checked_duration, fail


def cmd_list(args: argparse.Namespace) -> int:
    from snake_mj.scenarios import catalog_names, load

    if getattr(args, "tasks", False):
        from snake_mj.experiments.tasks import RETIRED, load_task, task_names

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


def add_list(sub: Any) -> None:
    p = sub.add_parser("list", help="list the scenario catalog (--tasks: the benchmark tasks)")
    p.add_argument("--tasks", action="store_true", help="list the versioned benchmark tasks with their definitions")
    p.set_defaults(func=cmd_list)


def _print_metrics(m: dict[str, Any], out: Path) -> None:
    from snake_mj.outputs.metrics import MAIN_KEYS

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

    run = api.run(args.scenario, args.engine, duration_s=checked_duration(args), overrides=list(args.set or []),
                  seed=args.seed, out=args.out, rrd=not args.no_rrd, video=args.video, gains=args.gains,
                  task=args.task, progress=not args.quiet)
    res = run.result
    if not args.quiet:
        print(f"{run.scenario} on {args.engine}: {res.steps} control steps in {res.wall_time_s:.1f} s")
        _print_metrics(run.metrics, run.folder)
    if run.status != "completed":  # diverged or failed: the reason, outputs kept
        return fail(f"{run.status}: {run.reason} (partial outputs saved in {run.folder})", EXIT_DIVERGED)
    return EXIT_OK


def add_run(sub: Any) -> None:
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
    p.add_argument("--gains", default="book", metavar="book|tuned|hand|FILE",
                   help="the book's gains (default), the shipped tuned ones of --task, its documented hand-tune, or a "
                        "TOML overrides file")
    p.add_argument("--task", help="with --gains tuned or hand: the task whose gains to use (a scenario is not a task)")
    p.set_defaults(func=cmd_run)


def cmd_compare(args: argparse.Namespace) -> int:
    from snake_mj.experiments.compare import compare

    res = compare([Path(d) for d in args.run_dirs], Path(args.out))
    print(res.read_text() if res.suffix == ".md" else res)
    return EXIT_OK


def add_compare(sub: Any) -> None:
    p = sub.add_parser("compare", help="overlay two or more runs: figures and a metrics table")
    p.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    p.add_argument("--out", required=True, help="output folder")
    p.set_defaults(func=cmd_compare)


def _parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise InputError(f"--size {text!r}: expected WIDTHxHEIGHT, e.g. 640x480") from None
    return w, h


def cmd_render(args: argparse.Namespace) -> int:
    from snake_mj import api
    from snake_mj.outputs import render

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


def add_render(sub) -> None:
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


def cmd_figures(args: argparse.Namespace) -> int:
    from snake_mj.outputs.runfolder import write_views

    for d in args.run_dirs:
        made = write_views(Path(d), rrd=args.rrd)
        print(f"{d}: {len(made)} files written")
    return EXIT_OK


def add_figures(sub) -> None:
    p = sub.add_parser("figures", help="render the figures (and the rrd) of run folders written without them "
                       "(sweeps, boards and tuning runs skip them)")
    p.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    p.add_argument("--rrd", action="store_true", help="also write run.rrd")
    p.set_defaults(func=cmd_figures)


__all__ = ["add_compare", "add_figures", "add_list", "add_render", "add_run"]
