"""``snake-mj bench``: a performance table, each row also as a ratio to a baseline measured in
the same run (one bare ``mj_step`` of the planar model, n = 10), so that numbers from different
machines compare. Rates are operations per wall-clock second (best of three repeats).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Callable

import numpy as np


def _rate(fn: Callable[[], object], min_time: float) -> float:
    """Operations per second of ``fn`` (best of three repeats of at least ``min_time`` s each)."""
    fn()
    best = 0.0
    for _ in range(3):
        n, t0 = 0, time.perf_counter()
        while True:
            fn()
            n += 1
            dt = time.perf_counter() - t0
            if dt >= min_time:
                break
        best = max(best, n / dt)
    return best


def run(quick: bool = False, out: Path | None = None) -> list[dict]:
    """Measure and return the rows: name, rate, unit and the cost of one operation (one control step
    for the runs) in baseline mj_step units."""
    import mujoco

    from snake_mj.analytic import ChannelModel, PlanarModel
    from snake_mj.mjcf_builder import build_channel, build_planar, compile_model
    from snake_mj.params import GroundFriction, RobotParams

    min_time = 0.2 if quick else 1.0
    rows: list[dict] = []
    m = compile_model(build_planar())
    d = mujoco.MjData(m)
    baseline = _rate(lambda: mujoco.mj_step(m, d), min_time)
    rows.append(dict(name="mj_step planar n=10 (baseline)", rate=baseline, unit="steps/s"))
    mc = compile_model(build_channel())
    dc = mujoco.MjData(mc)
    rows.append(dict(name="mj_step channel n=10", rate=_rate(lambda: mujoco.mj_step(mc, dc), min_time),
                     unit="steps/s"))
    rng = np.random.default_rng(0)
    for n in (10, 50):
        for law in ("viscous", "coulomb"):
            pm = PlanarModel(RobotParams(n=n), GroundFriction(law=law))
            x = rng.normal(size=2 * n + 4)
            tau = rng.normal(size=n - 1)
            rows.append(dict(name=f"analytic RHS planar n={n} {law}", rate=_rate(lambda: pm.rhs(x, tau), min_time),
                             unit="evals/s"))
    ch = ChannelModel()
    xc = np.zeros(24)
    xc[:10], xc[10] = np.pi / 2 + 0.3 * np.sin(np.arange(10)), 0.075
    rows.append(dict(name="analytic RHS channel n=10", rate=_rate(lambda: ch.rhs(xc, np.zeros(9)), min_time),
                     unit="evals/s"))
    from snake_mj import api
    from snake_mj.scenarios import load

    dur = 2.0 if quick else 10.0
    for scen, engine in (("gait", "mujoco"), ("gait", "analytic"), ("ch2-baseline", "analytic"),
                         ("ch2-baseline", "mujoco"), ("ch6-channel", "mujoco"), ("ch6-channel", "analytic")):
        sc = load(scen, [f"duration_s={dur}"])
        res = api.simulate(sc, engine)
        rows.append(dict(name=f"run {scen} on {engine} ({dur:g} s)", rate=dur / res.wall_time_s,
                         unit="x real time", steps_per_s=res.steps / res.wall_time_s))
    try:
        from snake_mj.render import SceneRenderer
        from snake_mj.state import BookState

        r = SceneRenderer(load("gait"), (640, 480))
        s = BookState.straight(10)
        rows.append(dict(name="render 640x480 planar (EGL)", rate=_rate(lambda: r.frame([s], "bench"), min_time),
                         unit="frames/s"))
        r.close()
    except Exception as e:  # rendering is optional for the table
        rows.append(dict(name="render 640x480 planar (EGL)", rate=0.0, unit="frames/s", error=str(e)))
    for row in rows:
        # cost of one operation in units of one baseline mj_step (machine independent-ish)
        per = row.get("steps_per_s", row["rate"])
        row["cost_in_baseline_steps"] = baseline / per if per > 0 else float("inf")
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "bench.json").write_text(json.dumps(rows, indent=2))
    return rows


def table(rows: list[dict]) -> str:
    width = max(len(r["name"]) for r in rows)
    lines = [f"{'item':<{width}}  {'rate':>12}  {'unit':<12}  {'cost / baseline step':>20}"]
    for r in rows:
        lines.append(f"{r['name']:<{width}}  {r['rate']:>12.4g}  {r['unit']:<12}  {r['cost_in_baseline_steps']:>20.3g}")
    return "\n".join(lines)
