"""``snake-mj sweep``: one scenario over a grid and random samples of its keys, seeds and engines;
resumable and lossless.

Every combination is one run with its own run folder ``OUT/runs/<id>/``, where ``id`` hashes the
resolved scenario, the engine, the code's revision (git commit, or a hash of the package source
outside a checkout; a checkout with local changes adds a hash of them) and the metrics schema, so
that a resumed sweep never reuses results of other code or other settings. A run folder is written
under a temporary name and renamed when complete: an interrupted sweep leaves only complete folders.
Rerunning the same sweep skips the completed and diverged runs (a divergence is a result), removes
the temporaries an interrupted one left and redoes missing or failed ones; a run that fails (or
whose worker dies) is retried once and never stops the sweep. The table of all runs is
``sweep.csv`` and ``sweep.json`` (the resolved parameters and every scalar metric), with a figure
of each main metric against each swept key. Runs go through :mod:`snake_mj.parallel.executor`
(``--executor local`` or ``ray``): a job carries the resolved scenario's text, so that a worker on
another node needs no scenario file, and a worker whose code revision differs from the driver's
fails its run with that reason instead of filing a result under the wrong id.
"""

from __future__ import annotations

import csv
import hashlib
import itertools
import json
import shutil
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from snake_mj.errors import ScenarioError
from snake_mj.outputs.provenance import code_revision as _code_revision
from snake_mj.outputs.provenance import record
from snake_mj.parallel.executor import check_settings, make_executor
from snake_mj.parallel.progress import Progress
from snake_mj.scenarios import load, parse_override

FIGURE_METRICS = ("distance_m", "rms_head_angle_error_rad", "mean_vt_error_mps", "rms_vhc_norm_rad",
                  "mean_torque_norm_nm")


def parse_grid(items: list[str]) -> dict[str, list[Any]]:
    """``key=v1,v2,...`` → {key: [values parsed as TOML]} (errors name the item)."""
    out: dict[str, list[Any]] = {}
    for item in items:
        if "=" not in item:
            raise ScenarioError(f"--grid {item}", "must look like key=v1,v2,...")
        key, raw = item.split("=", 1)
        vals = [parse_override(f"{key}={v}")[1] for v in raw.split(",") if v.strip()]
        if not vals:
            raise ScenarioError(f"--grid {item}", "needs at least one value")
        out[key.strip()] = vals
    return out


def parse_random(items: list[str]) -> dict[str, tuple[float, float]]:
    """``key=lo:hi`` → {key: (lo, hi)} (uniform; errors name the item)."""
    out = {}
    for item in items:
        try:
            key, raw = item.split("=", 1)
            lo, hi = (float(x) for x in raw.split(":"))
        except ValueError:
            raise ScenarioError(f"--random {item}", "must look like key=lo:hi") from None
        if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
            raise ScenarioError(f"--random {item}", "needs finite lo <= hi")
        out[key.strip()] = (lo, hi)
    return out


def run_id(scenario_toml: str, engine: str, revision: str) -> str:
    """The run folder name: a hash of the resolved scenario (seed included), engine and code revision."""
    return hashlib.sha256("\n".join((scenario_toml, engine, revision)).encode()).hexdigest()[:16]


def points(grid: dict[str, list[Any]], rand: dict[str, tuple[float, float]], samples: int,
           sample_seed: int = 0) -> list[dict[str, Any]]:
    """The parameter points: the grid's product, each combined with ``samples`` random draws
    (uniform, from ``default_rng(sample_seed)``; one point with no random keys)."""
    keys = list(grid)
    combos = [dict(zip(keys, c, strict=True)) for c in itertools.product(*(grid[k] for k in keys))] or [{}]
    if not rand:
        return combos
    rng = np.random.default_rng(sample_seed)
    draws = [{k: float(rng.uniform(lo, hi)) for k, (lo, hi) in rand.items()} for _ in range(samples)]
    return [{**c, **d} for c in combos for d in draws]


def _one(job: tuple[str, str, str, dict[str, Any], str, bool], folder: Path) -> dict[str, Any]:
    """One run of the sweep into ``folder`` (the executor puts it in place as ``runs/<id>``).

    The job carries the resolved scenario's TOML text (not its file: a worker on another node
    need not have it) and the driver's code revision, which the worker's must equal: a run id
    names the code that produced it. The last item asks for the run's figures (off by default:
    ``snake-mj figures`` renders them later).
    """
    rid, scenario_toml, engine, params, revision, figures = job
    from snake_mj import api
    from snake_mj.scenario import Scenario

    here = _code_revision()
    if here != revision:
        return {"id": rid, "engine": engine, "params": params, "status": "failed", "metrics": {},
                "reason": f"this worker runs code {here}, the sweep's driver {revision}: install the driver's "
                          "snake_mj (same commit) on every node"}
    sc = Scenario(tomllib.loads(scenario_toml), f"sweep:{rid}")
    res = api.simulate(sc, engine)
    m = api.write_run(res, folder, rrd=False, figures=figures).metrics
    return _row(rid, engine, params, m)


def _row(rid: str, engine: str, params: dict[str, Any], m: dict[str, Any]) -> dict[str, Any]:
    """The table row of one run from its metrics.json."""
    return {"id": rid, "engine": engine, "params": params, "status": m["status"], "reason": m.get("reason") or "",
            "metrics": {k: v for k, v in m.items() if _scalar(v)}, "main_metrics": m.get("main_metrics") or []}


def figure_metrics(rows: list[dict[str, Any]]) -> tuple[str, ...]:
    """The metrics the sweep figures plot: :data:`FIGURE_METRICS` (the snake's), or for another
    robot (the side examples) the scalar ones of its task's main metrics."""
    if any("distance_m" in r["metrics"] for r in rows):  # a snake task's runs
        return FIGURE_METRICS
    main = next((r.get("main_metrics") for r in rows if r.get("main_metrics")), [])
    return tuple(k for k in main if any(isinstance(r["metrics"].get(k), (int, float)) for r in rows))


def _toml(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return json.dumps(v) if isinstance(v, str) else repr(v)


def _scalar(v: Any) -> bool:
    return v is None or isinstance(v, (int, float, str, bool))


def run(scenario: str, grid: dict[str, list[Any]], rand: dict[str, tuple[float, float]] | None = None,
        samples: int = 1, seeds: int = 1, engines: tuple[str, ...] = ("mujoco",), duration_s: float | None = None,
        out: Path | None = None, workers: int | None = 1, executor: str = "local",
        address: str | None = None, quiet: bool = False,
        figures: bool = False) -> dict[str, Any]:
    """Run (or resume) a sweep; return the table as a dict (also written to ``out``).

    Args:
        scenario: catalog name or TOML path.
        grid: ``{key: values}`` (their product).
        rand: ``{key: (lo, hi)}`` drawn uniformly ``samples`` times per grid point.
        samples: random draws per grid point.
        seeds: seeds ``0..seeds-1`` per point.
        engines: engines per point.
        duration_s: simulated seconds per run (default: the scenario's).
        out: output folder (default ``runs/sweep-<scenario>``); rerun to resume.
        workers: worker processes (local) or Ray CPUs / jobs in flight (see :mod:`snake_mj.parallel.executor`).
        executor: ``"local"`` or ``"ray"``.
        address: Ray cluster to join (``"auto"`` or ``HOST:PORT``); None starts a local Ray.
        quiet: no progress bar (shown on a terminal only: :mod:`snake_mj.parallel.progress`).
        figures: write every run's figures too.

    Raises:
        ScenarioError: bad keys or values (before any run), a bad executor setting.
    """
    rand = rand or {}
    check_settings(executor, workers, address)
    if seeds < 1:
        raise ScenarioError("--seeds", f"{seeds}: at least one seed")
    out = Path(out) if out else Path("runs") / f"sweep-{Path(scenario).stem}"
    (out / "runs").mkdir(parents=True, exist_ok=True)
    for stale in (out / "runs").glob(".tmp-*"):  # what an interrupted sweep was writing
        shutil.rmtree(stale, ignore_errors=True)
    revision = _code_revision()
    jobs, dests, kinds, skipped, rows = [], [], set(), 0, []
    for pt in points(grid, rand, samples):
        for s in range(seeds):
            overrides = [f"{k}={_toml(v)}" for k, v in pt.items()]
            overrides += [f"seed={s}"] + ([f"duration_s={duration_s!r}"] if duration_s is not None else [])
            sc = load(scenario, overrides)  # bad keys fail here, before any run
            text = sc.to_toml()
            for e in engines:
                rid = run_id(text, e, revision)
                final = out / "runs" / rid
                params = {**pt, "seed": s}
                mpath = final / "metrics.json"
                if mpath.exists():
                    m = json.loads(mpath.read_text())
                    if m.get("status") in ("completed", "diverged"):
                        skipped += 1
                        rows.append(_row(rid, e, params, m))
                        continue
                jobs.append((rid, text, e, params, revision, figures))
                dests.append(final)
                kinds.add(sc.controller_kind)
    t0 = time.perf_counter()
    results, retried, retry, start_s = [], [], [], 0.0
    if jobs:
        desc = f"sweep ({skipped} already complete)" if skipped else "sweep"
        with make_executor(executor, workers, address, kinds) as ex, Progress(len(jobs), desc, quiet) as tick:
            start_s = time.perf_counter() - t0  # starting or joining Ray; nothing for the local pool
            results = ex.map(_one, jobs, dests, on_result=tick)
            retry = [i for i, r in enumerate(results) if r.get("status") == "failed"]
            if retry:  # the bar counts the retries as runs to come (and their first failures as failures)
                tick.add(len(retry))
                retried = ex.map(_one, [jobs[i] for i in retry], [dests[i] for i in retry], on_result=tick)
    for i, r2 in zip(retry, retried, strict=True):
        results[i] = r2 if r2.get("status") != "failed" else {**r2, "retried": True}
    for j, r in zip(jobs, results, strict=True):
        if "id" not in r:  # the job itself raised or its worker died: record it with its reason
            r = {"id": j[0], "engine": j[2], "params": j[3], "status": "failed", "reason": r.get("reason", ""),
                 "metrics": {}, **({"retried": True} if r.get("retried") else {})}
        rows.append(r)
    table = {"scenario": scenario, "revision": revision, "grid": grid, "random": {k: list(v) for k, v in rand.items()},
             "samples": samples, "seeds": seeds, "engines": list(engines), "executor": executor, "skipped": skipped,
             "ran": len(jobs), "retried": len(retry), "wall_time_s": time.perf_counter() - t0,
             "executor_start_s": start_s, "provenance": record(), "rows": rows}
    _write_table(table, out)
    return table


def _write_table(table: dict[str, Any], out: Path) -> None:
    (out / "sweep.json").write_text(json.dumps(table, indent=2, default=str))
    rows = table["rows"]
    pkeys = sorted({k for r in rows for k in r["params"]})
    mkeys = sorted({k for r in rows for k in r["metrics"]} - {"scenario_file"})
    with open(out / "sweep.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["id", "engine", "status", *pkeys, *mkeys])
        for r in rows:
            w.writerow([r["id"], r["engine"], r["status"], *(r["params"].get(k) for k in pkeys),
                        *(r["metrics"].get(k) for k in mkeys)])
    from snake_mj.outputs.figures import sweep_figures

    sweep_figures(rows, [k for k in pkeys if k != "seed"], figure_metrics(rows), out / "figures")


__all__ = ["parse_grid", "parse_random", "points", "run", "run_id"]
