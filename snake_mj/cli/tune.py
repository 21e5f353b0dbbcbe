"""``snake-mj tune``: its parser and handler (the study itself is :mod:`snake_mj.experiments.tune`,
what it writes :mod:`snake_mj.experiments.tune_output`)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from snake_mj.cli.common import add_executor
from snake_mj.errors import ScenarioError
from snake_mj.experiments.search_space import DEFAULT_FACTOR
from snake_mj.experiments.tune import DEFAULT_DURATION_S, SEED_BASE, TuneSettings, run


def add_parser(sub: Any) -> None:
    """The ``tune`` subcommand."""
    p = sub.add_parser("tune", help="tune a controller's gains on a task with Optuna (TPE, pruning, resumable "
                       "SQLite study): tune.json, figures, the best gains as a TOML overrides file")
    p.add_argument("task", help="a benchmark task (snake-mj list --tasks)")
    p.add_argument("--controller", required=True, metavar="KIND", help="controller kind or module:Class")
    p.add_argument("--engine", choices=("analytic", "mujoco"), required=True)
    p.add_argument("--trials", type=int, default=40, help="finished trials the study should have (default 40)")
    p.add_argument("--seeds", type=int, default=2, help=f"tuning seeds {SEED_BASE}..{SEED_BASE}+S-1 (default 2)")
    p.add_argument("--duration", type=float, default=DEFAULT_DURATION_S,
                   help=f"simulated seconds per tuning run (default {DEFAULT_DURATION_S:g})")
    p.add_argument("--seed", type=int, default=0, help="the TPE sampler's seed (default 0)")
    p.add_argument("--storage", help="SQLAlchemy URL of the study (default sqlite:///OUT/study.db)")
    p.add_argument("--study", help="study name (default TASK-CONTROLLER-ENGINE)")
    p.add_argument("--space", action="append", metavar="KEY=LO:HI[:log|:linear]",
                   help="replace or add a key's bounds (repeatable)")
    p.add_argument("--factor", type=float, default=DEFAULT_FACTOR,
                   help=f"default bounds: the book's value ×/÷ this (default {DEFAULT_FACTOR:g})")
    add_executor(p)
    p.add_argument("--out", help="output folder (default runs/tune-TASK-CONTROLLER-ENGINE/; rerun to resume)")
    p.add_argument("--write-tuned", action="store_true",
                   help="also copy the best gains to snake_mj/scenarios/tuned/TASK/CONTROLLER-ENGINE.toml")
    p.add_argument("--figures", action="store_true", help="also write every tuning run's figures")
    p.add_argument("--quiet", action="store_true", help="no line per trial")
    p.set_defaults(func=cmd_tune)


def cmd_tune(args: Any) -> int:
    """``snake-mj tune`` (exit 0; bad input raises ScenarioError: exit 2)."""
    from snake_mj.experiments.search_space import parse

    if not (args.duration > 0 and math.isfinite(args.duration)):
        raise ScenarioError(f"--duration {args.duration}", "must be a positive number of seconds")
    s = TuneSettings(args.task, args.controller, args.engine, trials=args.trials, seeds=args.seeds,
                     duration_s=float(args.duration), seed=args.seed, storage=args.storage, study=args.study,
                     space=parse(args.space or []), factor=args.factor, executor=args.executor, workers=args.workers,
                     address=args.address, out=Path(args.out) if args.out else None, write_tuned=args.write_tuned,
                     figures=args.figures, quiet=args.quiet)
    res = run(s, (lambda line: None) if args.quiet else print)
    best, book = res["best"], res["book_value"]
    c = res["counts"]
    print(f"{res['task']} {res['controller']} {res['engine']}: {c['COMPLETE']} complete, {c['PRUNED']} pruned, "
          f"{c['FAIL']} failed (retried); best trial {best['number'] if best else '-'}: "
          f"{best['value'] if best else float('nan'):.4f}" + (f" (book gains {book:.4f})" if book is not None else ""))
    if best:
        print("tuned / book: " + ", ".join(f"{k} ×{x:.3g}" for k, x in best["ratio_to_book"].items()))
    print(f"output: {res['out']}; tuned gains: {res.get('tuned_file_shipped') or res.get('tuned_file')}")
    return 0


__all__ = ["add_parser", "cmd_tune"]
