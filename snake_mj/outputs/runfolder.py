"""The run folder: the one place that writes and reads a run's outputs.

Contents: ``metrics.json`` (metrics, the resolved scenario as ``scenario_file``, the scene, the
signal declarations, provenance), ``timeseries.npz``, ``scenario.toml`` (the fully resolved
scenario), ``figures/*.png`` (:mod:`snake_mj.outputs.figures`), ``run.rrd`` (:mod:`snake_mj.outputs.rerun_log`,
unless disabled) and ``video.mp4`` when a rendered video is handed in (:mod:`snake_mj.outputs.render`
renders; it reads run folders through :func:`read_run`). Bulk runs (sweeps, boards, tuning) write
neither figures nor rrd; :func:`write_views` renders them from the folder later
(``snake-mj figures RUN_DIR``).
"""

from __future__ import annotations

import hashlib
import json
import tomllib
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from snake_mj.errors import ScenarioError
from snake_mj.runner import RunResult
from snake_mj.scenario import Scenario
from snake_mj.series import save_npz


@dataclass
class RunFolder:
    """A run folder read back: its metrics, time series and resolved scenario."""

    path: Path
    metrics: dict[str, Any]
    timeseries: dict[str, np.ndarray]
    scenario: Scenario

    @property
    def scene(self) -> dict[str, Any]:
        return self.metrics.get("scene", {})

    @property
    def signals(self) -> dict[str, dict[str, Any]]:
        return self.metrics.get("signals", {})


def recording_id(scenario_toml: str, engine: str) -> str:
    """A recording id that depends only on the resolved scenario and the engine (reproducible)."""
    digest = hashlib.sha256((scenario_toml + engine).encode()).digest()
    return str(uuid.UUID(bytes=digest[:16]))


def write_run(res: RunResult, out_dir: Path, rrd: bool = True, video: Any = None,
              figures: bool = True) -> dict[str, Any]:
    """Write every output of a finished, diverged or failed run; return its metrics.

    Args:
        res: the run.
        out_dir: the run folder (created).
        rrd: write ``run.rrd``.
        video: a :class:`snake_mj.outputs.render.VideoResult` already rendered into ``out_dir``, or None.
        figures: write ``figures/*.png``.
    """
    from snake_mj.outputs import figures as figs
    from snake_mj.outputs import metrics

    out_dir.mkdir(parents=True, exist_ok=True)
    m = metrics.compute(res)
    info = res.info
    m["scenario_file"] = info.get("scenario_file", "")
    m["scene"] = info.get("scene", {})
    save_npz(out_dir / "timeseries.npz", res.timeseries)  # a spilled run's a block at a time
    (out_dir / "scenario.toml").write_text(m["scenario_file"])
    meta = {**m["scene"], "engine": res.engine}
    if figures and res.timeseries.get("t", np.zeros(0)).size:
        figs.write_figures([("", res.timeseries)], out_dir / "figures", meta, m["signals"])
    frames = None
    if video is not None:
        m["video"] = str(video.path)
        m["render_fps"] = video.fps_rendered
        frames = (video.rrd_times, video.rrd_frames)
    if rrd and res.timeseries.get("t", np.zeros(0)).size:
        from snake_mj.outputs import rerun_log

        rerun_log.write_rrd(out_dir / "run.rrd", res.timeseries, meta, recording_id(m["scenario_file"], res.engine),
                            frames, m["signals"])
    (out_dir / "metrics.json").write_text(json.dumps(m, indent=2, sort_keys=True))
    return m


def read_run(run_dir: Path) -> RunFolder:
    """Read a run folder (error naming the folder if it is not one)."""
    run_dir = Path(run_dir)
    mpath, tpath = run_dir / "metrics.json", run_dir / "timeseries.npz"
    if not mpath.exists() or not tpath.exists():
        raise ScenarioError(str(run_dir), "not a run folder (metrics.json and timeseries.npz expected)")
    try:  # a folder of another program, a truncated or hand-edited file
        with np.load(tpath) as z:
            ts = {k: z[k] for k in z.files}
        m = json.loads(mpath.read_text())
        sc = Scenario(tomllib.loads(m["scenario_file"]), str(run_dir))
    except (OSError, ValueError, EOFError, KeyError, TypeError, zipfile.BadZipFile) as e:
        raise ScenarioError(str(run_dir), f"not a readable run folder ({type(e).__name__}: {e})") from None
    return RunFolder(run_dir, m, ts, sc)


def write_views(run_dir: Path, rrd: bool = False) -> list[Path]:
    """Render the figures (and ``run.rrd`` when asked) of a run folder written without them, as
    :func:`write_run` would have; return the files written.

    Raises:
        ScenarioError: not a run folder.
    """
    from snake_mj.outputs import figures as figs

    rf = read_run(run_dir)
    ts, m = rf.timeseries, rf.metrics
    if not ts.get("t", np.zeros(0)).size:
        return []
    meta = {**rf.scene, "engine": m.get("engine", "")}
    written = list(figs.write_figures([("", ts)], rf.path / "figures", meta, rf.signals) or [])
    if rrd:
        from snake_mj.outputs import rerun_log

        rerun_log.write_rrd(rf.path / "run.rrd", ts, meta, recording_id(m["scenario_file"], meta["engine"]), None,
                            rf.signals)
        written.append(rf.path / "run.rrd")
    return written


__all__ = ["RunFolder", "read_run", "recording_id", "write_run", "write_views"]
