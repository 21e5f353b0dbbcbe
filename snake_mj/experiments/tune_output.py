"""What ``snake-mj tune`` writes: ``tune.json``, the best gains as a gains file, and a campaign's
summary table (``python -m snake_mj.experiments.tune_output OUT/tune-*``). No Optuna import and
no import of the tuner: :mod:`snake_mj.experiments.tune` drives the study and calls these; the
command's parser is :mod:`snake_mj.cli.tune`."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any


def _trial_record(t) -> dict[str, Any]:
    """One Optuna trial (a FrozenTrial) as ``tune.json`` lists it."""
    ua = t.user_attrs
    return {"number": t.number, "state": t.state.name, "value": t.value, "params": t.params,
            "derived": ua.get("derived", {}), "book": bool(ua.get("book")), "seeds": ua.get("seeds", {}),
            "intermediate": {str(k): v for k, v in t.intermediate_values.items()}, "failure": ua.get("failure", ""),
            "retry_of": t.system_attrs.get("failed_trial"), "wall_s": ua.get("wall_s")}


def write_json(study, prob: Any, out: Path, url: str, name: str, wall: float, runs: int,
               batch: int, method: dict[str, str]) -> dict[str, Any]:
    """Write ``OUT/tune.json`` from the study's trials and return it (see :mod:`snake_mj.experiments.tune`);
    ``method``: the tuner's ``version``, ``sampler`` and ``pruner`` as the file states them."""
    from snake_mj.outputs.provenance import provenance

    trials = [_trial_record(t) for t in study.get_trials(deepcopy=False)]
    done = [t for t in trials if t["state"] == "COMPLETE" and t["value"] is not None]
    best = max(done, key=lambda t: (t["value"], -t["number"])) if done else None
    book = next((t for t in done if t["book"]), None)
    if best is not None:  # tuned / book per key: which gains moved, and how far
        best = {**best, "ratio_to_book": {k: v / prob.book[k] for k, v in best["params"].items()
                                          if isinstance(prob.book.get(k), (int, float)) and prob.book[k]}}
    s = prob.s
    result = {
        "version": method["version"], "task": prob.task.name, "controller": prob.label, "kind": prob.kind,
        "engine": s.engine,
        "study": name, "storage": redact(url),
        "objective": "mean task score over the tuning seeds (snake_mj/experiments/score.py)",
        "tuning_seeds": prob.seeds, "board_seeds_default": "0..S-1 (disjoint)", "duration_s": s.duration_s,
        "sampler": method["sampler"], "pruner": method["pruner"], "enqueued": method.get("enqueued"),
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
    from snake_mj.scenarios.gains import write

    pv, b, s = result["provenance"], result["budget"], prob.s
    commit = pv.get("git_commit") or f"source sha256 {pv.get('source_sha256')}"
    book = result["book_value"]
    header = [f"Tuned gains of {prob.label} ({prob.kind}) on {prob.task.name}, {s.engine} engine: snake-mj tune "
              "(snake_mj/experiments/tune.py).",
              f"Budget: {b['trials']} trials x {b['seeds']} seeds ({prob.seeds[0]}..{prob.seeds[-1]}) x "
              f"{b['duration_s']:g} s, TPE seed {s.seed}; the board evaluates on seeds 0.. (held out).",
              f"Best: trial {best['number']}, mean score {best['value']:.4f} on the tuning seeds"
              + (f" (book gains: {book:.4f})." if book is not None else "."),
              f"Made by commit {commit}{' with local changes' if pv.get('git_dirty') else ''}, "
              f"{time.strftime('%Y-%m-%d', time.gmtime())}."]
    return write(path, prob.kind, {**best["params"], **best["derived"]}, header)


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


__all__ = ["redact", "summary", "write_gains", "write_json"]


if __name__ == "__main__":
    import sys

    print(summary([Path(a) for a in sys.argv[1:]]), end="")
