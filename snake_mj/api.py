"""Run a scenario end to end and write its run folder (used by the CLI, tests and crosscheck).

Run folder contents (spec 60): ``metrics.json``, ``timeseries.npz``, ``scenario.toml`` (the fully
resolved scenario), ``run.rrd`` (unless disabled), ``figures/*.png``, ``video.mp4`` on request.
"""

from __future__ import annotations

import hashlib
import json
import uuid
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable

import numpy as np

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


def figure_meta(sc: Scenario) -> dict[str, Any]:
    """What figures, recordings and videos need to know about the scene."""
    meta: dict[str, Any] = {
        "kind": sc.robot_kind, "scenario": sc.name, "heading_rad": sc["reference"]["heading_rad"],
        "half_length_m": sc["robot"]["link_length_m"] / 2, "radius_m": sc["robot"]["radius_m"],
    }
    if sc.robot_kind == "channel":
        meta.update(channel_width_m=sc["channel"]["width_m"], a_m=sc["channel"]["a_m"])
    return meta


def recording_id(sc: Scenario, engine: str) -> str:
    """A recording id that depends only on the resolved scenario and the engine (reproducible)."""
    digest = hashlib.sha256((sc.to_toml() + engine).encode()).digest()
    return str(uuid.UUID(bytes=digest[:16]))


def simulate(sc: Scenario, engine: str, duration_s: float | None = None,
             progress: Callable[[int], None] | None = None) -> RunResult:
    """Build plant, controller and schedule from the scenario and run the loop."""
    plant = build.make_plant(sc, engine)
    controller = build.make_controller(sc)
    return run_loop(sc, engine, plant, controller, build.schedule(sc), build.initial_state(sc),
                    duration_s, progress)


def write_run(res: RunResult, out_dir: Path, rrd: bool = True, video: bool = False) -> RunOutput:
    """Write every output of a finished (or diverged) run."""
    from snake_mj import figures, metrics

    out_dir.mkdir(parents=True, exist_ok=True)
    sc = res.scenario
    m = metrics.compute(res)
    m["scenario_file"] = sc.to_toml()
    np.savez_compressed(out_dir / "timeseries.npz", **res.timeseries)
    (out_dir / "scenario.toml").write_text(sc.to_toml())
    meta = figure_meta(sc)
    meta["engine"] = res.engine
    figures.write_figures([("", res.timeseries)], out_dir / "figures", meta)
    frames = None
    if video:
        from snake_mj import render

        vid = render.render_timeseries(sc, res.timeseries, out_dir / "video.mp4",
                                       label=f"{sc.name} ({res.engine})")
        m["video"] = str(vid.path)
        m["render_fps"] = vid.fps_rendered
        frames = (vid.rrd_times, vid.rrd_frames)
    if rrd:
        from snake_mj import rerun_log

        rerun_log.write_rrd(out_dir / "run.rrd", res.timeseries, meta, recording_id(sc, res.engine), frames)
    (out_dir / "metrics.json").write_text(json.dumps(m, indent=2, sort_keys=True))
    return RunOutput(out_dir, m, res)

