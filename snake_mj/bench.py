"""``snake-mj bench``: the cost of a control step against baselines measured in the same run.

Each case runs in its own (spawned) process, so that its peak resident memory is its own. Per
case (a scenario on one engine at one link count n):

- ``per_step_us``: wall time of the closed loop (the one control loop, logging on, no rrd) per
  control step, after a short warm-up run (numba compiled, caches filled);
- MuJoCo: ``floor_per_step_us``, the physics alone: the same model, the same ``mj_step`` calls
  with the same per-step pair friction and stiffness writes, driven by the run's recorded
  torques; ``ratio_to_floor`` = per_step_us / floor_per_step_us; ``solver_iterations``, the
  constraint solver's mean iterations per physics step in that replay;
- analytic: ``ratio_to_numpy`` = the same case with ``kernels = "numpy"`` (the reference path)
  per step over per_step_us (the speed-up of the compiled kernels);
- ``real_time_factor`` (simulated / wall time), ``peak_rss_mb`` and ``controller_us_per_step``
  (the controller's own time, the run's metric);
- controller cases: ``ratio_to_baseline`` (per step against C1, C8 in the channel, same engine)
  and, on MuJoCo, ``excess_ratio_to_baseline`` (the same for the cost above each run's floor).

The recording of torques and pair parameters for the floor costs the closed loop about 2 µs a
step (it is included in per_step_us: the ratio is conservative). ``--quick`` (CI) runs a small
set of short cases; ``--memory`` adds 300 s and 3000 s runs of ``ch2-baseline`` on both engines.
Rates are machine dependent; only ratios within one run compare across machines.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import resource
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Case:
    """One benchmark case."""

    name: str
    scenario: str
    engine: str
    n: int = 10
    duration_s: float = 10.0
    overrides: tuple[str, ...] = ()
    numpy_duration_s: float = 2.0
    """Duration of the numpy reference run (analytic engine; it is slow)."""
    group: str = "main"


def _cases(quick: bool, memory: bool) -> list[Case]:
    d = 2.0 if quick else 10.0
    nd = 0.5 if quick else 2.0
    out = [Case(f"{s}-{e}", s, e, 10, d, numpy_duration_s=nd)
           for s in ("gait", "ch2-baseline", "ch6-channel") for e in ("mujoco", "analytic")]
    out.append(Case("ch2-baseline-analytic-coulomb", "ch2-baseline", "analytic", 10, d,
                    ("analytic.friction_law=coulomb",), numpy_duration_s=0.2 if quick else 0.5))
    for s in ("ch2-smc", "ch2-asmc", "ch3-tdc", "ch4-artdc", "ch5-flat", "ch5-flat-arc", "ch6-channel-arc"):
        for e in ("mujoco", "analytic"):  # each controller's cost against C1's (C8's in the channel)
            dur = min(d, 2.0) if s == "ch6-channel-arc" else d  # C9 diverges after about 2.3 s (README, ch. 6)
            out.append(Case(f"{s}-{e}", s, e, 10, dur, numpy_duration_s=nd, group="controllers"))
    sizes = (5, 10, 20) if quick else (5, 10, 20, 50, 100)
    for s in ("gait", "ch2-baseline"):
        for e in ("mujoco", "analytic"):
            for n in sizes:
                out.append(Case(f"scaling-{s}-{e}-n{n}", s, e, n, 0.5 if quick else 2.0, (f"robot.n={n}",),
                                numpy_duration_s=0.1 if quick else 0.3, group="scaling"))
    if memory:
        for e in ("mujoco", "analytic"):
            for dur in (300.0, 3000.0):
                out.append(Case(f"memory-ch2-baseline-{e}-{dur:g}s", "ch2-baseline", e, 10, dur,
                                numpy_duration_s=0.0, group="memory"))
    return out


class _Recording:
    """Wraps a MuJoCo plant's step to record, per control step, the torque and the pair
    parameters the physics steps used (for the floor replay): they are read after the step,
    since the plant writes them before its physics steps (set_ground_friction, _before_step)
    and not after. One wrapper and one compiled copy (measured in the loop: 6.7 → ~2 µs a step)."""

    def __init__(self, plant: Any, steps: int) -> None:
        from snake_mj._jit import record_step

        m = plant.model
        self.tau = np.zeros((steps, plant.n - 1))
        self.friction = np.zeros((steps,) + m.pair_friction.shape)
        self.solref = np.zeros((steps,) + m.pair_solref.shape)
        self.k = 0
        inner_step = plant.step
        rec = self
        pf, ps = m.pair_friction, m.pair_solref  # views of the model's arrays, looked up once
        F, S, T = self.friction, self.solref, self.tau

        def step(tau: np.ndarray) -> np.ndarray:
            out = inner_step(tau)
            k = rec.k
            if k < steps:
                record_step(k, out, pf, ps, T, F, S)
                rec.k = k + 1
            return out

        plant.step = step


def _floor(sc: Any, engine: str, rec: _Recording) -> tuple[float, float]:
    """Seconds per control step of the physics alone, replaying ``rec`` on a fresh plant, and the
    constraint solver's mean iteration count per physics step (a second, untimed replay: what
    makes one run's physics costlier than another's on the same model)."""
    import mujoco

    from snake_mj import build

    steps = rec.k
    F, S, tau = rec.friction[:steps], rec.solref[:steps], rec.tau[:steps]
    # write the pair parameters only in the steps where the plant changed them (as it does)
    new_f = [k == 0 or not np.array_equal(F[k], F[k - 1]) for k in range(steps)]
    new_s = [k == 0 or not np.array_equal(S[k], S[k - 1]) for k in range(steps)]

    def replay(step) -> float:  # seconds per control step, ``step`` called for every mj_step
        plant = build.make_plant(sc, engine)
        plant.reset(build.initial_state(sc))
        m, d = plant.model, plant.data
        act, n_sub = plant.act, plant.n_sub
        pf, ps = m.pair_friction, m.pair_solref
        t0 = time.perf_counter()
        for k in range(steps):
            if new_f[k]:
                pf[:] = F[k]
            if new_s[k]:
                ps[:] = S[k]
            d.ctrl[act] = tau[k]
            for _ in range(n_sub):
                step(m, d)
        return (time.perf_counter() - t0) / max(steps, 1)

    niter = [0, 0]  # iterations, physics steps

    def counted(m, d) -> None:
        mujoco.mj_step(m, d)
        niter[0] += int(d.solver_niter[0])
        niter[1] += 1

    floor = replay(mujoco.mj_step)
    replay(counted)
    return floor, niter[0] / max(niter[1], 1)


def _loop(sc: Any, engine: str, record: bool) -> tuple[Any, _Recording | None]:
    from snake_mj import build
    from snake_mj.runner import run_loop

    plant = build.make_plant(sc, engine)
    cfg = build.run_config(sc)
    rec = _Recording(plant, int(round(cfg.duration_s / cfg.control_dt_s))) if record else None
    res = run_loop(plant, build.make_controller(sc), build.make_task(sc), cfg, info=build.run_info(sc, engine))
    return res, rec


def run_case(case: Case) -> dict[str, Any]:
    """Measure one case (meant to run in a fresh process; see the module docstring)."""
    import warnings

    from snake_mj.scenarios import load

    warnings.simplefilter("ignore")
    row: dict[str, Any] = {"name": case.name, "group": case.group, "engine": case.engine, "n": case.n,
                           "scenario": case.scenario, "overrides": list(case.overrides)}
    try:
        base = list(case.overrides)
        _loop(load(case.scenario, base + ["duration_s=0.05"]), case.engine, False)  # warm-up: JIT, caches
        sc = load(case.scenario, base + [f"duration_s={case.duration_s!r}"])
        row["controller"] = sc.controller_kind
        # the memory cases measure the run alone (the floor's per-step recording grows with the run)
        res, rec = _loop(sc, case.engine, case.engine == "mujoco" and case.group != "memory")
        per = res.wall_time_s / max(res.steps, 1)
        row.update(status=res.status, steps=res.steps, per_step_us=per * 1e6,
                   controller_us_per_step=1e6 * float(res.totals.get("controller_s", 0.0)) / max(res.steps - 1, 1),
                   real_time_factor=res.steps * res.config.control_dt_s / res.wall_time_s,
                   floor_per_step_us=None, ratio_to_floor=None, solver_iterations=None, numpy_per_step_us=None,
                   ratio_to_numpy=None)
        if rec is not None:
            floor, niter = _floor(sc, case.engine, rec)
            row.update(floor_per_step_us=floor * 1e6, ratio_to_floor=per / floor, solver_iterations=niter)
        elif case.engine == "analytic" and case.numpy_duration_s > 0:
            scn = load(case.scenario, base + [f"duration_s={case.numpy_duration_s!r}", "kernels=numpy"])
            rn, _ = _loop(scn, case.engine, False)
            pn = rn.wall_time_s / max(rn.steps, 1)
            row.update(numpy_per_step_us=pn * 1e6, ratio_to_numpy=pn / per)
    except Exception as e:  # a failing case is a row with its reason, never a lost table
        row.update(status="failed", error=f"{type(e).__name__}: {e}")
    row["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return row


def _in_fresh_process(fn, arg):
    with ProcessPoolExecutor(max_workers=1, mp_context=mp.get_context("spawn")) as pool:
        return pool.submit(fn, arg).result()


def startup_times() -> dict[str, float]:
    """Seconds to the first control steps of ``ch2-baseline`` and ``ch6-channel`` (analytic, numba)
    from a fresh process: with an empty numba cache, compiling every kernel on its first call
    (``cold_compile_s``), then with the cache filled (``cached_start_s``); and, into another
    empty cache, after :func:`snake_mj.precompile.warm` has compiled the same kernels in two
    processes (``parallel_compile_s``: what ``snake-mj compile`` saves a first run)."""
    import subprocess
    import sys
    import tempfile

    runs = ("from snake_mj.scenarios import load; from snake_mj.api import simulate; "
            "simulate(load('ch2-baseline', ['duration_s=0.002']), 'analytic'); "
            "simulate(load('ch6-channel', ['duration_s=0.002']), 'analytic'); print(time.perf_counter() - t0)")
    lazy = "import time; t0 = time.perf_counter(); " + runs
    parallel = ("import time; t0 = time.perf_counter(); from snake_mj.precompile import warm; "
                "warm(['ch2-baseline', 'ch6-channel'], ['analytic'], workers=2); " + runs)
    out = {}
    for labels, code in ((("cold_compile_s", "cached_start_s"), lazy), (("parallel_compile_s",), parallel)):
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            for label in labels:
                r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
                out[label] = float(r.stdout.strip().splitlines()[-1]) if r.returncode == 0 else float("nan")
    return out


def run(quick: bool = False, out: Path | None = None, memory: bool = False) -> dict[str, Any]:
    """Measure every case; write ``bench.json`` (one row per case), ``startup.json`` and the scaling
    figure into ``out``. Returns {"rows": [...], "startup": {...}}."""
    rows = [_in_fresh_process(run_case, c) for c in _cases(quick, memory)]
    add_ratio_to_baseline(rows)
    startup = startup_times()
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "bench.json").write_text(json.dumps(rows, indent=2))
        (out / "startup.json").write_text(json.dumps(startup, indent=2))
        from snake_mj.provenance import record

        # bench.json is a list of rows; its commit, date, CPU and command go beside it
        (out / "provenance.json").write_text(json.dumps(record(), indent=2))
        from snake_mj.figures import scaling_figure

        scaling_figure([r for r in rows if r["group"] == "scaling" and r.get("per_step_us")], out / "scaling.png")
    return {"rows": rows, "startup": startup}


BASELINES = {"ch2-baseline": "planar", "ch6-channel": "channel"}
"""The reference controller's case per robot kind: C1 on flat ground, C8 in the channel."""


def add_ratio_to_baseline(rows: list[dict[str, Any]]) -> None:
    """``ratio_to_baseline``: a controller case's cost per step over C1's (ch2-baseline) on flat
    ground or C8's (ch6-channel) in the channel, on the same engine, both measured in this run;
    on MuJoCo also ``excess_ratio_to_baseline``, the same ratio of the costs above each case's
    physics floor (per_step_us − floor_per_step_us)."""
    is_base = lambda r: r["scenario"] in BASELINES and r["name"] == f"{r['scenario']}-{r['engine']}"  # noqa: E731
    base = {(BASELINES[r["scenario"]], r["engine"]): r for r in rows if is_base(r)}
    for r in rows:
        if r["group"] != "controllers" and not is_base(r):
            continue
        kind = "channel" if r["scenario"].startswith("ch6") else "planar"
        b = base.get((kind, r["engine"]), {})
        r["baseline"] = next(k for k, v in BASELINES.items() if v == kind)
        bp = b.get("per_step_us")
        r["ratio_to_baseline"] = r["per_step_us"] / bp if bp and r.get("per_step_us") else None
        # MuJoCo: the cost above each run's own physics floor, against the baseline's (a
        # chattering torque makes the physics itself costlier: the floor replays each run's torques)
        bf, f = b.get("floor_per_step_us"), r.get("floor_per_step_us")
        r["excess_ratio_to_baseline"] = ((r["per_step_us"] - f) / (bp - bf)
                                         if bp and bf and f and r.get("per_step_us") and bp > bf else None)


def scaling_ratios(rows: list[dict[str, Any]]) -> dict[str, dict[int, float]]:
    """cost(n)/cost(10) per (scenario, engine) of the scaling rows."""
    out: dict[str, dict[int, float]] = {}
    for r in rows:
        if r["group"] != "scaling" or not r.get("per_step_us"):
            continue
        out.setdefault(f"{r['scenario']}-{r['engine']}", {})[r["n"]] = r["per_step_us"]
    return {k: {n: v / d[10] for n, v in sorted(d.items())} for k, d in out.items() if 10 in d}


def table(result: dict[str, Any]) -> str:
    rows = result["rows"]
    width = max(len(r["name"]) for r in rows)
    cols = ("per_step_us", "floor_per_step_us", "ratio_to_floor", "solver_iterations", "ratio_to_numpy",
            "ratio_to_baseline", "excess_ratio_to_baseline", "controller_us_per_step", "real_time_factor", "peak_rss_mb")
    fmt = lambda v: f"{v:>12.4g}" if isinstance(v, (int, float)) else f"{'–':>12}"  # noqa: E731
    lines = [f"{'case':<{width}}  " + "  ".join(f"{c[:12]:>12}" for c in cols) + "  status"]
    for r in rows:
        lines.append(f"{r['name']:<{width}}  " + "  ".join(fmt(r.get(c)) for c in cols) + f"  {r.get('status')}"
                     + (f" ({r['error']})" if r.get("error") else ""))
    for k, d in scaling_ratios(rows).items():
        lines.append(f"scaling {k}: cost(n)/cost(10) = " + ", ".join(f"n={n}: {v:.3g}" for n, v in d.items()))
    s = result["startup"]
    lines.append(f"numba start-up: {s['cold_compile_s']:.1f} s with an empty cache, {s['cached_start_s']:.2f} s cached, "
                 f"{s['parallel_compile_s']:.1f} s with an empty cache compiled in two processes "
                 "(snake-mj compile)")
    return "\n".join(lines)


__all__ = ["BASELINES", "Case", "add_ratio_to_baseline", "run", "run_case", "scaling_ratios", "startup_times", "table"]
