"""Sweep throughput on the local pool and on a local Ray, 1 and 2 workers, and what a run costs.

Usage: ``.venv/bin/python scripts/bench_executors.py [--runs 20] [--rounds 3] [--out runs/bench-executors]``;
``--long`` instead measures the per-run costs of one 300 s run per engine (``long.json``).

The same sweep (``gait``, analytic, 2 s, ``--seeds N``: N distinct run folders) runs on each
executor in turn, ``rounds`` times interleaved (local 1, local 2, Ray 1, Ray 2, local 1, ...), each
time into an empty folder, so that ratios come from one session on the same (shared) machine.
Reported per configuration (best and median of the rounds): runs per minute of the map itself
(Ray's start-up, ``executor_start_s``, given apart), and the per-run costs a cluster's throughput
depends on: a run's simulate / write time in one process, the bytes a Ray worker returns per run,
the driver's time to write one run folder from those bytes, a Ray task's round trip (no-op tasks
through the same executor), and the driver's planning time per run (loading and resolving the
scenario, hashing the id: a resumed sweep where every run is skipped). Writes ``bench.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from snake_mj import api
from snake_mj.experiments import sweep  # noqa: E402
from snake_mj.parallel import executor
from snake_mj.scenarios import load  # noqa: E402

SCENARIO, ENGINE, DURATION = "gait", "analytic", 2.0
CONFIGS = (("local", 1), ("local", 2), ("ray", 1), ("ray", 2))


def _noop(x: int) -> dict:
    return {"x": x}


def one_run_cost(tmp: Path) -> dict:
    """Simulate and write one run in this process (after a warm-up run)."""
    out = {}
    for i in range(2):
        sc = load(SCENARIO, [f"seed={i}", f"duration_s={DURATION!r}"])
        t0 = time.perf_counter()
        res = api.simulate(sc, ENGINE)
        t1 = time.perf_counter()
        api.write_run(res, tmp / f"run{i}", rrd=False)
        t2 = time.perf_counter()
        out = {"simulate_s": t1 - t0, "write_run_s": t2 - t1}
    return out


def folder_costs(run_dir: Path, tmp: Path, n: int = 20) -> dict:
    """Bytes of one run folder (what a Ray worker returns) and the driver's time to write it."""
    files = {p.relative_to(run_dir).as_posix(): p.read_bytes() for p in run_dir.rglob("*") if p.is_file()}
    t0 = time.perf_counter()
    for i in range(n):
        executor.write_folder(tmp / f"w{i}", files)
    return {"bytes_per_run": sum(len(b) for b in files.values()), "files_per_run": len(files),
            "npz_bytes": len(files["timeseries.npz"]), "driver_write_s": (time.perf_counter() - t0) / n}


def long_runs(tmp: Path) -> dict:
    """One 300 s ``ch2-baseline`` run per engine: simulate, write, the folder's bytes and the driver's write."""
    out = {}
    for engine in ("analytic", "mujoco"):
        sc = load("ch2-baseline", ["seed=0"])
        t0 = time.perf_counter()
        res = api.simulate(sc, engine)
        t1 = time.perf_counter()
        api.write_run(res, tmp / engine, rrd=False)
        t2 = time.perf_counter()
        out[engine] = {"simulate_s": t1 - t0, "write_run_s": t2 - t1,
                       **folder_costs(tmp / engine, tmp / f"w-{engine}", 3)}
        print(json.dumps({engine: out[engine]}), flush=True)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", default="runs/bench-executors")
    ap.add_argument("--long", action="store_true", help="only the per-run costs of 300 s runs (long.json)")
    args = ap.parse_args()
    out = Path(args.out)
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    if args.long:
        (out / "long.json").write_text(json.dumps(long_runs(out / "long"), indent=2))
        return 0
    result: dict = {"scenario": SCENARIO, "engine": ENGINE, "duration_s": DURATION, "runs": args.runs,
                    "cpus": os.cpu_count(), "cpu": platform.processor() or platform.machine(),
                    "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "sweeps": []}
    result["one_run"] = one_run_cost(out / "single")
    for r in range(args.rounds):
        for kind, w in CONFIGS:
            d = out / f"{kind}{w}-round{r}"
            t = sweep.run(SCENARIO, {}, seeds=args.runs, engines=(ENGINE,), duration_s=DURATION, out=d, workers=w,
                          executor=kind)
            assert t["ran"] == args.runs and all(row["status"] == "completed" for row in t["rows"]), t["rows"][:1]
            map_s = t["wall_time_s"] - t["executor_start_s"]
            rec = {"executor": kind, "workers": w, "round": r, "wall_time_s": t["wall_time_s"],
                   "executor_start_s": t["executor_start_s"], "map_s": map_s, "runs_per_min": 60 * args.runs / map_s}
            result["sweeps"].append(rec)
            print(json.dumps(rec), flush=True)
    last = out / f"ray2-round{args.rounds - 1}"
    t0 = time.perf_counter()  # a resume with every run skipped: the driver's planning per run
    t = sweep.run(SCENARIO, {}, seeds=args.runs, engines=(ENGINE,), duration_s=DURATION, out=last, workers=2,
                  executor="ray")
    assert t["skipped"] == args.runs
    result["driver_plan_s_per_run"] = (time.perf_counter() - t0 - _table_s(last)) / args.runs
    run_dir = next((last / "runs").iterdir())
    result["folder"] = folder_costs(run_dir, out / "writes")
    with executor.RayExecutor(2) as ex:
        ex.map(_noop, range(20))  # workers up
        t0 = time.perf_counter()
        ex.map(_noop, range(400))
        result["ray_task_round_trip_s"] = (time.perf_counter() - t0) / 400
    summary = {}
    for kind, w in CONFIGS:
        xs = [s["runs_per_min"] for s in result["sweeps"] if (s["executor"], s["workers"]) == (kind, w)]
        st = [s["executor_start_s"] for s in result["sweeps"] if (s["executor"], s["workers"]) == (kind, w)]
        summary[f"{kind}{w}"] = {"runs_per_min_best": max(xs), "runs_per_min_median": statistics.median(xs),
                                 "all": xs, "executor_start_s_median": statistics.median(st)}
    result["summary"] = summary
    from snake_mj.outputs.provenance import record

    result["provenance"] = record()
    (out / "bench.json").write_text(json.dumps(result, indent=2))
    print(json.dumps({k: v for k, v in result.items() if k != "sweeps"}, indent=2))
    return 0


def _table_s(folder: Path) -> float:
    """Time to rewrite the sweep's table and figures (subtracted from the resume's time)."""
    table = json.loads((folder / "sweep.json").read_text())
    t0 = time.perf_counter()
    sweep._write_table(table, folder)
    return time.perf_counter() - t0


if __name__ == "__main__":
    sys.exit(main())
