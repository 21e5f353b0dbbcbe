"""Run a scenario end to end: build, loop, sinks (used by the CLI, the tests and the studies).

scenario → :mod:`snake_mj.build` (task, plant, controller, config) → :func:`snake_mj.runner.run_loop`
→ :mod:`snake_mj.runfolder` (metrics, time series, figures, rrd) and, on request, the video
(:mod:`snake_mj.render`).
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable

from snake_mj import build
from snake_mj.runner import RunResult, run_loop
from snake_mj.scenarios import Scenario


@dataclass
class RunOutput:
    """Where a run was written and its metrics."""

    out_dir: Path
    metrics: dict[str, Any]
    result: RunResult


def default_out_dir(sc: Scenario, engine: str) -> Path:
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    return Path("runs") / f"{sc.name}-{engine}-{stamp}"


def simulate(sc: Scenario, engine: str, duration_s: float | None = None,
             progress: Callable[[int], None] | None = None) -> RunResult:
    """Build task, plant and controller from the scenario and run the loop."""
    plant = build.make_plant(sc, engine)
    controller = build.make_controller(sc)
    task = build.make_task(sc)
    return run_loop(plant, controller, task, build.run_config(sc, duration_s), progress, build.run_info(sc, engine),
                    build.make_perturbation(sc))


def write_run(res: RunResult, out_dir: Path, rrd: bool = True, video: bool = False,
              scenario: Scenario | None = None, figures: bool = True) -> RunOutput:
    """Write every output of a run; ``video`` renders ``video.mp4`` first (needs ``scenario``);
    ``figures`` False skips ``figures/*.png`` (bulk runs; ``snake-mj figures`` renders them later)."""
    vid = None
    if video:
        from snake_mj import render

        if scenario is None:
            raise ValueError("write_run(video=True) needs the scenario to pose the model")
        vid = render.render_timeseries(scenario, res.timeseries, out_dir / "video.mp4",
                                       label=f"{scenario.name} ({res.engine})")
    from snake_mj import runfolder

    m = runfolder.write_run(res, out_dir, rrd=rrd, video=vid, figures=figures)
    return RunOutput(out_dir, m, res)
