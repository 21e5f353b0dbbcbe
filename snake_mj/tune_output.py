"""What ``snake-mj tune`` writes and its command line: ``tune.json``, the best gains as a gains file,
the ``tune`` subcommand, and a campaign's summary table (``python -m snake_mj.tune_output
OUT/tune-*``). No Optuna import: :mod:`snake_mj.tune` drives the study."""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from snake_mj.errors import ScenarioError
from snake_mj.search_space import DEFAULT_FACTOR
from snake_mj.tune import (
    DEFAULT_DURATION_S,
    PRUNE_PERCENTILE,
    PRUNE_STARTUP,
    SEED_BASE,
    TUNE_VERSION,
    TuneSettings,
    run,
)


def _trial_record(t) -> dict[str, Any]:
    """One Optuna trial (a FrozenTrial) as ``tune.json`` lists it."""
    ua = t.user_attrs
    return {"number": t.number, "state": t.state.name, "value": t.value, "params": t.params,
            "derived": ua.get("derived", {}), "book": bool(ua.get("book")), "seeds": ua.get("seeds", {}),
            "intermediate": {str(k): v for k, v in t.intermediate_values.items()}, "failure": ua.get("failure", ""),
            "retry_of": t.system_attrs.get("failed_trial"), "wall_s": ua.get("wall_s")}


def write_json(study, prob: Any, out: Path, url: str, name: str, wall: float, runs: int,
               batch: int) -> dict[str, Any]:
    """Write ``OUT/tune.json`` from the study's trials and return it (see :mod:`snake_mj.tune`)."""
    from snake_mj.provenance import provenance

    trials = [_trial_record(t) for t in study.get_trials(deepcopy=False)]
    done = [t for t in trials if t["state"] == "COMPLETE" and t["value"] is not None]
    best = max(done, key=lambda t: (t["value"], -t["number"])) if done else None
    book = next((t for t in done if t["book"]), None)
    if best is not None:  # tuned / book per key: which gains moved, and how far
        best = {**best, "ratio_to_book": {k: v / prob.book[k] for k, v in best["params"].items()
                                          if isinstance(prob.book.get(k), (int, float)) and prob.book[k]}}
    s = prob.s
    result = {
        "version": TUNE_VERSION, "task": prob.task.name, "controller": prob.label, "kind": prob.kind,
        "engine": s.engine,
        "study": name, "storage": redact(url), "objective": "mean task score over the tuning seeds (snake_mj/score.py)",
        "tuning_seeds": prob.seeds, "board_seeds_default": "0..S-1 (disjoint)", "duration_s": s.duration_s,
        "sampler": f"TPE (multivariate, constant liar), seed {s.seed} with the number of finished trials",
        "pruner": f"below the {PRUNE_PERCENTILE:g}th percentile, or 0 where a finished trial scored > 0, after "
                  f"{PRUNE_STARTUP} finished trials",
        "space": {k: d.as_dict() for k, d in prob.space.items()},
        "budget": {"trials": s.trials, "seeds": s.seeds, "duration_s": s.duration_s,
                   "simulated_s_max": s.trials * s.seeds * s.duration_s, "runs_this_call": runs,
                   "wall_time_s_this_call": wall, "batch": batch},
        "counts": {st: sum(t["state"] == st for t in trials) for st in ("COMPLETE", "PRUNED", "FAIL", "RUNNING",
                                                                           "WAITING")},
        "book_value": book["value"] if book else None, "best": best, "trials": trials, "provenance": provenance(),
    }
    (out / "tune.json").write_text(json.dumps(result, indent=2, ensure_ascii=False, default=str))
    return result


def redact(url: str) -> str:
    """The storage URL without a password."""
    head, sep, tail = url.partition("@")
    if not sep or "://" not in head:
        return url
    scheme, _, cred = head.partition("://")
    return f"{scheme}://{cred.split(':')[0]}:***@{tail}" if ":" in cred else url


def write_gains(prob: Any, best: dict[str, Any], result: dict[str, Any], path: Path) -> Path:
    from snake_mj.gains import write

    pv, b, s = result["provenance"], result["budget"], prob.s
    commit = pv.get("git_commit") or f"source sha256 {pv.get('source_sha256')}"
    book = result["book_value"]
    header = [f"Tuned gains of {prob.label} ({prob.kind}) on {prob.task.name}, {s.engine} engine: snake-mj tune "
              "(snake_mj/tune.py).",
              f"Budget: {b['trials']} trials x {b['seeds']} seeds ({prob.seeds[0]}..{prob.seeds[-1]}) x "
              f"{b['duration_s']:g} s, TPE seed {s.seed}; the board evaluates on seeds 0.. (held out).",
              f"Best: trial {best['number']}, mean score {best['value']:.4f} on the tuning seeds"
              + (f" (book gains: {book:.4f})." if book is not None else "."),
              f"Made by commit {commit}{' with local changes' if pv.get('git_dirty') else ''}, "
              f"{time.strftime('%Y-%m-%d', time.gmtime())}."]
    return write(path, prob.kind, {**best["params"], **best["derived"]}, header)


def add_parser(sub: Any, add_executor: Callable[[Any], None]) -> None:
    """The ``tune`` subcommand (``add_executor``: the CLI's ``--executor/--workers/--address``)."""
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
    from snake_mj.search_space import parse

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


def summary(dirs: list[Path]) -> str:
    """A markdown table of studies (their ``tune.json``): book and best score on the tuning seeds,
    trial counts, and the best gains against the book's."""
    lines = ["| task | controller | engine | book | tuned | complete / pruned | gains moved (tuned / book) |",
             "|---|---|---|---|---|---|---|"]
    for d in dirs:
        p = Path(d) / "tune.json"
        if not p.is_file():
            continue
        r = json.loads(p.read_text())
        best, c = r.get("best"), r["counts"]
        f = (lambda v: "–" if v is None else f"{v:.3f}")  # noqa: E731
        ratios = (best or {}).get("ratio_to_book", {})
        moved = ", ".join(f"{k} ×{x:.3g}" for k, x in ratios.items() if abs(x - 1) > 0.05)  # moved by over 5 %
        lines.append(f"| {r['task']} | {r['controller']} | {r['engine']} | {f(r.get('book_value'))} | "
                     f"{f(best['value'] if best else None)} | {c['COMPLETE']} / {c['PRUNED']} | {moved or '–'} |")
    return "\n".join(lines) + "\n"


__all__ = ["add_parser", "cmd_tune", "redact", "summary", "write_gains", "write_json"]


if __name__ == "__main__":
    import sys

    print(summary([Path(a) for a in sys.argv[1:]]), end="")
