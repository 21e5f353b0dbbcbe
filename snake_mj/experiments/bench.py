"""``snake-mj bench``: the cost of a control step against baselines measured in the same run.

Each case runs in its own (spawned) process, so that its peak resident memory is its own. Per
case (a scenario on one engine at one link count n):

- ``per_step_us``: wall time of the closed loop (the one control loop, logging on, no rrd) per
  control step, the fastest of the case's ``repeats`` timed loops (``per_step_us_all``: each;
  the floor likewise, each floor replay timed right after its loop), after the warm-up
  (:func:`_warm`: precompile's jobs and an untimed rehearsal of the same run), so that no timed
  loop compiles: with an empty numba cache the first case of a run, and the first MuJoCo channel
  case, would otherwise time kernels' compilation;
- ``compile_s``: the seconds of precompile's jobs in that warm-up (compiling the case's kernels
  into an empty cache, or loading them from a filled one) and ``compiled_kernels`` the kernels
  numba compiled in them (none with a filled cache); ``rehearsal_s`` the seconds of the
  rehearsal and ``rehearsal_compiled`` the kernels it compiled (those precompile's two control
  steps do not reach); ``compiled_while_timed`` the kernels compiled inside a timed loop (none:
  a non-empty list means the warm-up missed one, and the case's timings include its compile);
- ``floor_per_step_us``, the physics alone, driven by the torques of the same run recorded in an
  untimed run before the timed ones (the run is deterministic; the timed loops carry no
  recording): on MuJoCo the same model, the same ``mj_step`` calls with the same pair friction,
  pair stiffness and applied-force writes before each physics step (the channel's wall law and
  link damping are applied forces), ``solver_iterations`` the constraint solver's mean iterations
  per physics step in that replay; on the analytic engine the plant's own compiled ``step``
  called alone, with the frictions the task set; ``ratio_to_floor`` = per_step_us /
  floor_per_step_us;
- analytic: ``ratio_to_numpy`` = the same case with ``kernels = "numpy"`` (the reference path)
  per step over per_step_us (the speed-up of the compiled kernels);
- ``real_time_factor`` (simulated / wall time), ``peak_rss_mb``, ``controller_us_per_step`` (the
  controller's own time per period, the run's metric, from the untimed recording run, which runs
  every period in Python), ``law_us_per_step`` (the law alone as a compiled block runs it, timed
  over the recording run's logged states, the fastest of the repeats like the loop; None where the
  controller has no block law) and ``block_fraction`` (the share of the timed run's periods that
  ran in the loop's compiled blocks, :mod:`snake_mj.blocks`);
- controller cases: ``ratio_to_baseline`` (per step against C1, C8 in the channel, same engine)
  and, on MuJoCo, ``excess_ratio_to_baseline`` (the same for the cost above each run's floor).

The floor replay has its own Python loop (a few array writes a step on MuJoCo): the ratio to it is
slightly low, never high. ``--quick`` (CI) runs a small
set of short cases; ``--memory`` adds 300 s and 3000 s runs of ``ch2-baseline`` on both engines, for
their peak memory, after the timed cases and :data:`MEMORY_WORKERS` at a time (``concurrent_cases``).
Rates are machine dependent; only ratios within one run compare across machines.
"""

from __future__ import annotations

import dataclasses
import json
import multiprocessing as mp
import os
import resource
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from snake_mj.experiments.bench_floor import AnalyticRecording, Recording, analytic_floor, mujoco_floor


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
    repeats: int = 1
    """Timed closed loops (and floor replays) of the case; its cost is the fastest of them."""
    group: str = "main"


REPEATS = 3
"""Timed loops per case in the full set. On this project's shared 2-core machine one timing per case
moved a controller's ratio to its baseline by up to 2x between two bench runs of the same code
(C7 on MuJoCo 2.26 and 0.94, with the solver iterations equal to all digits); the fastest of
three is the least disturbed, as timeit takes the minimum."""


def _cases(quick: bool, memory: bool, repeats: int | None = None) -> list[Case]:
    d = 2.0 if quick else 10.0
    nd = 0.5 if quick else 2.0
    out = [Case(f"{s}-{e}", s, e, 10, d, numpy_duration_s=nd)
           for s in ("gait", "ch2-baseline", "ch6-channel") for e in ("mujoco", "analytic")]
    out.append(Case("ch2-baseline-analytic-coulomb", "ch2-baseline", "analytic", 10, d,
                    ("analytic.friction_law=coulomb",), numpy_duration_s=0.2 if quick else 0.5))
    for s in ("ch2-smc", "ch2-asmc", "ch3-tdc", "ch4-artdc", "ch5-flat", "ch5-flat-arc", "ch6-channel-arc"):
        for e in ("mujoco", "analytic"):  # each controller's cost against C1's (C8's in the channel)
            out.append(Case(f"{s}-{e}", s, e, 10, d, numpy_duration_s=nd, group="controllers"))
    sizes = (5, 10, 20) if quick else (5, 10, 20, 50, 100)
    for s in ("gait", "ch2-baseline"):
        for e in ("mujoco", "analytic"):
            for n in sizes:
                out.append(Case(f"scaling-{s}-{e}-n{n}", s, e, n, 0.5 if quick else 2.0, (f"robot.n={n}",),
                                numpy_duration_s=0.1 if quick else 0.3, group="scaling"))
    r = repeats if repeats is not None else 1 if quick else REPEATS
    out = [dataclasses.replace(c, repeats=r) for c in out]
    if memory:  # minutes-long runs for the peak memory: timed once
        for e in ("mujoco", "analytic"):
            for dur in (300.0, 3000.0):
                out.append(Case(f"memory-ch2-baseline-{e}-{dur:g}s", "ch2-baseline", e, 10, dur,
                                numpy_duration_s=0.0, group="memory"))
    return out


def _loop(sc: Any, engine: str, record: bool) -> tuple[Any, Any]:
    from snake_mj import build
    from snake_mj.runner import run_loop

    run = build.assemble(sc, engine)
    cfg = run.config
    steps = int(round(cfg.duration_s / cfg.control_dt_s))
    rec = None
    if record:
        rec = (Recording if engine == "mujoco" else AnalyticRecording)(run.plant, steps)
    res = run_loop(run)
    return res, rec


def _records(case: Case) -> bool:
    """Whether the case records its run for the floor replay (the memory cases measure the run
    alone, since the per-step recording grows with the run)."""
    return case.group != "memory"


REHEARSAL_MAX_S = 10.0
"""The longest untimed rehearsal of a case's closed loop (only the memory cases are longer)."""


def _warm(case: Case) -> dict[str, Any]:
    """Compile (or load from numba's cache) every kernel the case's timed loops call, before any
    of them: :func:`snake_mj.parallel.precompile.run_job`'s two warm-up jobs (the plant's kernels, then the
    controller's and the loop's) with the case's overrides, then an untimed rehearsal of the
    case's own closed loop, recorded as the timed one is (its duration, at most
    :data:`REHEARSAL_MAX_S`). Two control steps do not reach every kernel: the floor's recorder
    is called by the bench alone, and a kernel called only from a state reached later (the MuJoCo
    channel's wall contact forces, :func:`snake_mj.robots.snake.plant._kernels.link_normals`, compile on the first wall
    contact, of each array layout) is compiled by the rehearsal, which takes the timed run's path
    (the same deterministic run). Returns the row's ``compile_s`` and ``compiled_kernels`` (the
    jobs'), ``rehearsal_s`` and ``rehearsal_compiled`` (the kernels the jobs did not reach).
    Raises RuntimeError when a warm-up job fails (the case's own error, e.g. a bad override)."""
    from numba.core import event

    from snake_mj.parallel.precompile import PARTS, Job, run_job
    from snake_mj.scenarios import load

    t0 = time.perf_counter()
    compiled: set[str] = set()
    for part in PARTS:
        r = run_job(Job(case.scenario, case.engine, part, case.overrides))
        if r["status"] != "ok":
            raise RuntimeError(f"warm-up ({part} kernels): {r['error']}")
        compiled.update(r["compiled"])
    out: dict[str, Any] = {"compile_s": time.perf_counter() - t0, "compiled_kernels": sorted(compiled)}
    rehearsal = load(case.scenario, list(case.overrides) + [f"duration_s={min(case.duration_s, REHEARSAL_MAX_S)!r}"])
    t0 = time.perf_counter()
    with event.install_recorder("numba:compile") as rec:
        res, _ = _loop(rehearsal, case.engine, _records(case))
        law_once = _law_timer(rehearsal, case.engine, res if _records(case) else None)
        if law_once is not None:  # its kernel compiles here, not in a timed repeat
            law_once()
    return out | {"rehearsal_s": time.perf_counter() - t0, "rehearsal_compiled": _kernels(rec)}


def _kernels(recorder: Any) -> list[str]:
    """The kernels a numba compile-event recorder saw compiled (as
    :func:`snake_mj.parallel.precompile.run_job` names them)."""
    return sorted({ev.data["dispatcher"].py_func.__qualname__ for _, ev in recorder.buffer if ev.is_start})


def _row_head(case: Case) -> dict[str, Any]:
    """The case's identity, the first columns of its row."""
    return {"name": case.name, "group": case.group, "engine": case.engine, "n": case.n, "scenario": case.scenario,
            "overrides": list(case.overrides)}


def run_case(case: Case) -> dict[str, Any]:
    """Measure one case (meant to run in a fresh process; see the module docstring)."""
    import warnings

    from numba.core import event

    from snake_mj.scenarios import load

    warnings.simplefilter("ignore")
    row = _row_head(case)
    try:
        row.update(_warm(case))
        base = list(case.overrides)
        sc = load(case.scenario, base + [f"duration_s={case.duration_s!r}"])
        row["controller"] = sc.controller_kind
        with event.install_recorder("numba:compile") as compiles:
            _timed(case, sc, row)
        row["compiled_while_timed"] = _kernels(compiles)
    except Exception as e:  # a failing case is a row with its reason, never a lost table
        row.update(status="failed", error=f"{type(e).__name__}: {e}")
    row["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return row


def _timed(case: Case, sc: Any, row: dict[str, Any]) -> None:
    """The case's timed loops (the closed loop, then its floor replay or its numpy reference run),
    their numbers into ``row``."""
    from snake_mj import runner
    from snake_mj.scenarios import load

    base = list(case.overrides)
    # the floor's recording from one untimed run (the same deterministic run as the timed ones, so
    # that the timed loops carry no recording wrapper), then the timed repeats, each a loop and then
    # its floor's replay: the fastest of each is the least disturbed timing, and taking loop and floor
    # in turn puts both fastest in the same stretch of the machine's load (timed one after the other,
    # a case's ratio moved by up to ±0.4 between runs on this shared 2-core VM). Only the fastest
    # loop so far is kept, so that the peak memory is at most two runs'.
    recorded, rec = _loop(sc, case.engine, True) if _records(case) else (None, None)
    floor_once, iterations = _floor(sc, case.engine, rec)
    law_once = _law_timer(sc, case.engine, recorded)
    pers: list[float] = []
    floors: list[float] = []
    laws: list[float] = []
    for _ in range(max(case.repeats, 1)):
        result, _ = _loop(sc, case.engine, False)
        pers.append(result.wall_time_s / max(result.steps, 1))
        if pers[-1] == min(pers):
            res = result
        del result
        if floor_once is not None:
            floors.append(floor_once())
        if law_once is not None:
            laws.append(law_once())
    per = min(pers)
    row.update(status=res.status, steps=res.steps, per_step_us=per * 1e6, repeats=len(pers),
               per_step_us_all=[p * 1e6 for p in pers],
               # the controller's own step on every period: the recording run's, which runs them all in
               # Python (its wrapper of the plant's step leaves the plant no compiled block)
               controller_us_per_step=runner.controller_us_per_step((recorded or res).totals, res.steps),
               # the law alone as a block runs it (compiled, preallocated), on the recorded run's states
               law_us_per_step=min(laws) * 1e6 if laws else None,
               block_fraction=float(res.totals.get("block_steps", 0)) / max(res.steps, 1),
               real_time_factor=res.steps * res.config.control_dt_s / res.wall_time_s,
               floor_per_step_us=None, ratio_to_floor=None, solver_iterations=None, numpy_per_step_us=None,
               ratio_to_numpy=None)
    if floors:
        floor = min(floors)
        row.update(floor_per_step_us=floor * 1e6, floor_per_step_us_all=[f * 1e6 for f in floors],
                   ratio_to_floor=per / floor, solver_iterations=iterations() if iterations else None)
    if case.engine == "analytic" and case.numpy_duration_s > 0:
        scn = load(case.scenario, base + [f"duration_s={case.numpy_duration_s!r}", "kernels=numpy"])
        rn, _ = _loop(scn, case.engine, False)
        pn = rn.wall_time_s / max(rn.steps, 1)
        row.update(numpy_per_step_us=pn * 1e6, ratio_to_numpy=pn / per)


def _law_timer(sc: Any, engine: str, recorded: Any) -> Callable[[], float] | None:
    """One timing per call of the case's block law alone (:func:`snake_mj.blocks.law_seconds`:
    seconds per period) on the logged states of the recorded run, on a controller of a fresh
    assembly; None when the case has no recording or its controller no block law."""
    if recorded is None or recorded.status != "completed":
        return None
    import numpy as np

    from snake_mj import blocks, build

    ts = recorded.timeseries
    states = np.concatenate([np.asarray(ts[k], dtype=float) for k in ("theta", "p", "theta_dot", "p_dot")], axis=1)
    run = build.assemble(sc, engine)
    run.controller.reset()
    if run.controller.compiled_law() is None:
        return None
    times, ref, n_in = np.asarray(ts["t"], dtype=float), run.task.reference(0.0), run.plant.n_inputs

    def once() -> float:  # from the reset state each time: a law's state (C5's η) grows over the states
        run.controller.reset()
        return blocks.law_seconds(run.controller, times, states, ref, n_in)

    return once


def _floor(sc: Any, engine: str, rec: Any) -> tuple[Callable[[], float] | None, Callable[[], float] | None]:
    """The case's floor: one timed replay per call, and the MuJoCo solver's mean iteration count
    (None where the case has no floor)."""
    if isinstance(rec, Recording):
        return mujoco_floor(sc, engine, rec)
    if isinstance(rec, AnalyticRecording):
        return analytic_floor(sc, rec), None
    return None, None


def _in_fresh_process(fn: Callable[[Case], dict[str, Any]], case: Case) -> dict[str, Any]:
    """``fn(case)`` in a fresh (spawned) process of its own; a process that dies (killed, out of
    memory) or a row that cannot come back is the case's failed row, never a lost table."""
    try:
        with ProcessPoolExecutor(max_workers=1, mp_context=mp.get_context("spawn")) as pool:
            return pool.submit(fn, case).result()
    except Exception as e:  # run_case catches its own errors: this is the process or the transport
        return {**_row_head(case), "status": "failed", "error": f"{type(e).__name__}: {e}"}


MEMORY_WORKERS = 2
"""The memory cases run this many at a time, each in a fresh process of its own. What they measure
is each process's peak resident memory, which a neighbouring process does not change, and one
alone (3000 s of ``ch2-baseline`` on MuJoCo) runs for minutes, which the bench spent with a core
idle. Their single timing has a neighbour, so no ratio or page reads it."""


def _in_fresh_processes(fn: Callable[[Case], dict[str, Any]], cases: list[Case], workers: int
                        ) -> list[dict[str, Any]]:
    """``fn(case)`` for every case, ``workers`` at a time, each in a fresh process of its own
    (:func:`_in_fresh_process`), the longest first; the rows in the order of ``cases``, each with
    ``concurrent_cases``, how many ran at a time."""
    together = max(1, min(workers, len(cases)))
    order = sorted(range(len(cases)), key=lambda i: -cases[i].duration_s)
    with ThreadPoolExecutor(max_workers=together) as threads:
        futures = {i: threads.submit(_in_fresh_process, fn, cases[i]) for i in order}
        rows = [futures[i].result() for i in range(len(cases))]
    for r in rows:
        r["concurrent_cases"] = together
    return rows


def startup_times() -> dict[str, float]:
    """Seconds to the first control steps of ``ch2-baseline`` and ``ch6-channel`` (analytic, numba)
    from a fresh process: with an empty numba cache, compiling every kernel on its first call
    (``cold_compile_s``), then with the cache filled (``cached_start_s``); and, into another
    empty cache, after :func:`snake_mj.parallel.precompile.warm` has compiled the same kernels in two
    processes (``parallel_compile_s``: what ``snake-mj compile`` saves a first run)."""
    import subprocess
    import sys
    import tempfile

    runs = ("from snake_mj.scenarios import load; from snake_mj.api import simulate; "
            "simulate(load('ch2-baseline', ['duration_s=0.002']), 'analytic'); "
            "simulate(load('ch6-channel', ['duration_s=0.002']), 'analytic'); print(time.perf_counter() - t0)")
    lazy = "import time; t0 = time.perf_counter(); " + runs
    parallel = ("import time; t0 = time.perf_counter(); from snake_mj.parallel.precompile import warm; "
                "warm(['ch2-baseline', 'ch6-channel'], ['analytic'], workers=2); " + runs)
    out = {}
    for labels, code in ((("cold_compile_s", "cached_start_s"), lazy), (("parallel_compile_s",), parallel)):
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            for label in labels:
                r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
                out[label] = float(r.stdout.strip().splitlines()[-1]) if r.returncode == 0 else float("nan")
    return out


def run(quick: bool = False, out: Path | None = None, memory: bool = False,
        repeats: int | None = None) -> dict[str, Any]:
    """Measure every case; write ``bench.json`` (one row per case), ``startup.json`` and the scaling
    figure into ``out``. ``repeats``: timed loops per case (default :data:`REPEATS`, 1 with
    ``quick``; the memory cases run once, two at a time). Returns {"rows": [...], "startup": {...}}."""
    if repeats is not None and repeats < 1:
        from snake_mj.errors import ParameterError

        raise ParameterError("repeats", repeats, "must be >= 1")
    cases = _cases(quick, memory, repeats)
    rows = [_in_fresh_process(run_case, c) for c in cases if c.group != "memory"]
    rows += _in_fresh_processes(run_case, [c for c in cases if c.group == "memory"], MEMORY_WORKERS)
    add_ratio_to_baseline(rows)
    startup = startup_times()
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "bench.json").write_text(json.dumps(rows, indent=2))
        (out / "startup.json").write_text(json.dumps(startup, indent=2))
        from snake_mj.outputs.provenance import record

        # bench.json is a list of rows; its commit, date, CPU and command go beside it
        (out / "provenance.json").write_text(json.dumps(record(), indent=2))
        from snake_mj.outputs.figures import scaling_figure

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
    cols = (
        "per_step_us",
        "floor_per_step_us",
        "ratio_to_floor",
        "solver_iterations",
        "ratio_to_numpy",
        "ratio_to_baseline",
        "excess_ratio_to_baseline",
        "controller_us_per_step",
        "law_us_per_step",
        "real_time_factor",
        "peak_rss_mb",
        "compile_s",
    )
    fmt = lambda v: f"{v:>12.4g}" if isinstance(v, (int, float)) else f"{'–':>12}"  # noqa: E731
    lines = [f"{'case':<{width}}  " + "  ".join(f"{c[:12]:>12}" for c in cols) + "  status"]
    for r in rows:
        lines.append(f"{r['name']:<{width}}  " + "  ".join(fmt(r.get(c)) for c in cols) + f"  {r.get('status')}"
                     + (f" ({r['error']})" if r.get("error") else "")
                     + (f" (ran {r['concurrent_cases']} at a time: its times had a neighbour)"
                        if (r.get("concurrent_cases") or 1) > 1 else "")
                     + (f" (compiled while timed: {', '.join(r['compiled_while_timed'])})"
                        if r.get("compiled_while_timed") else ""))
    for k, d in scaling_ratios(rows).items():
        lines.append(f"scaling {k}: cost(n)/cost(10) = " + ", ".join(f"n={n}: {v:.3g}" for n, v in d.items()))
    s = result["startup"]
    lines.append(f"numba start-up: {s['cold_compile_s']:.1f} s with an empty cache, "
                 f"{s['cached_start_s']:.2f} s cached, {s['parallel_compile_s']:.1f} s with an empty cache "
                 "compiled in two processes (snake-mj compile)")
    return "\n".join(lines)


__all__ = ["BASELINES", "MEMORY_WORKERS", "Case", "add_ratio_to_baseline", "run", "run_case", "scaling_ratios",
           "startup_times", "table"]
