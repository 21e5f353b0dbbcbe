"""Run a scenario end to end: assemble, loop, sinks (used by the CLI, the tests and the studies).

scenario (:func:`snake_mj.scenarios.load`, with the gains choice of :mod:`snake_mj.scenarios.gains`)
→ :func:`snake_mj.build.assemble` → :func:`snake_mj.runner.run_loop` →
:mod:`snake_mj.outputs.runfolder` (metrics, time series, figures, rrd) and, on request, the video
(:mod:`snake_mj.outputs.render`). :func:`run` is the stable entry point (``snake_mj.run``, and the
``snake-mj run`` command calls it); :func:`simulate` and :func:`write_run` are the steps it
composes, for the studies that write their runs themselves.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from snake_mj import build
from snake_mj.runner import RunResult, run_loop
from snake_mj.scenario import Scenario


@dataclass
class RunOutput:
    """Where a run was written and its metrics."""

    out_dir: Path
    metrics: dict[str, Any]
    result: RunResult


def default_out_dir(sc: Scenario, engine: str) -> Path:
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    return Path("runs") / f"{sc.name}-{engine}-{stamp}"


def simulate(sc: Scenario, engine: str, duration_s: float | None = None,
             progress: Callable[[int], None] | None = None) -> RunResult:
    """Assemble the scenario's run on ``engine`` and run the loop (``progress``: see
    :func:`snake_mj.runner.run_loop`)."""
    return run_loop(build.assemble(sc, engine, duration_s), progress)


def write_run(res: RunResult, out_dir: Path, rrd: bool = True, video: bool = False,
              scenario: Scenario | None = None, figures: bool = True) -> RunOutput:
    """Write every output of a run; ``video`` renders ``video.mp4`` first (needs ``scenario``);
    ``figures`` False skips ``figures/*.png`` (bulk runs; ``snake-mj figures`` renders them later)."""
    vid = None
    if video:
        from snake_mj.outputs import render

        if scenario is None:
            raise ValueError("write_run(video=True) needs the scenario to pose the model")
        vid = render.render_timeseries(scenario, res.timeseries, out_dir / "video.mp4",
                                       label=f"{scenario.name} ({res.engine})")
    from snake_mj.outputs import runfolder

    m = runfolder.write_run(res, out_dir, rrd=rrd, video=vid, figures=figures)
    return RunOutput(out_dir, m, res)


@dataclass(frozen=True)
class Run:
    """A finished run, as ``snake_mj.run`` returns it.

    Attributes:
        folder: the run folder it was written to (``metrics.json``, ``timeseries.npz``, figures,
            ``run.rrd``, ``video.mp4``); read it back with ``snake_mj.outputs.runfolder.read_run``.
        metrics: the run's ``metrics.json`` as a dict (``status``, ``reason``, the task's metrics,
            ``provenance``, ...; ``None`` for values that are not finite or do not apply).
        timeseries: the logged series, every 10 ms (``t``, ``theta``, ``p``, ``tau``, the task's
            and the controller's signals), as in ``timeseries.npz``.
        scenario: the scenario's name.
        engine: ``"mujoco"`` or ``"analytic"``.
        result: the loop's result (steps, wall time, totals), as written.
    """

    folder: Path
    metrics: dict[str, Any]
    timeseries: dict[str, np.ndarray]
    scenario: str
    engine: str
    result: RunResult | None = None

    @property
    def status(self) -> str:
        """``"completed"``, ``"diverged"`` or ``"failed"``."""
        return self.metrics["status"]

    @property
    def reason(self) -> str:
        """Why the run diverged or failed (``""`` when it completed)."""
        return self.metrics.get("reason") or ""


def _override_items(overrides: Mapping[str, Any] | Sequence[str]) -> list[str]:
    """``--set`` items from ``{"controller.KP": 20}`` (Python values) or ``["controller.KP=20"]`` (TOML)."""
    if isinstance(overrides, Mapping):
        import tomli_w

        return [f"{k}={tomli_w.dumps({'v': v}).partition('=')[2].strip()}" for k, v in overrides.items()]
    if isinstance(overrides, str):
        return [overrides]
    return list(overrides)


def _progress_bar(total_steps: int):
    """A tqdm bar on stderr over the control steps, and its update function (None, None when
    stderr is not a terminal)."""
    import sys

    if not sys.stderr.isatty():
        return None, None
    from tqdm import tqdm

    bar = tqdm(total=total_steps, unit="step", unit_scale=True, file=sys.stderr, dynamic_ncols=True)
    last = [0]

    def update(k: int) -> None:
        bar.update(k - last[0])
        last[0] = k

    return update, bar


def run(scenario: str | Path, engine: str = "mujoco", duration_s: float | None = None,
        overrides: Mapping[str, Any] | Sequence[str] = (), seed: int | None = None,
        out: str | Path | None = None, rrd: bool = True, video: bool = False, gains: str = "book",
        task: str | None = None, progress: bool = False) -> Run:
    """Run a scenario and write its run folder: ``snake-mj run`` as a function.

    Args:
        scenario: a catalogue name (``snake-mj list``) or the path of a scenario TOML file.
        engine: ``"mujoco"`` or ``"analytic"``.
        duration_s: simulated seconds (default: the scenario's ``duration_s``).
        overrides: scenario keys to override, as ``{"controller.KP": 20.0}`` (Python values) or
            as ``--set`` items (``["controller.KP=20.0"]``, TOML values); unknown keys and wrong
            types are errors naming the key.
        seed: the scenario's ``seed`` (random friction schedules, perturbations).
        out: the run folder (default ``runs/<scenario>-<engine>-<UTC stamp>/``).
        rrd: write ``run.rrd`` (the rerun recording).
        video: also render ``video.mp4`` off-screen (needs EGL, see ``snake_mj.outputs.render``).
        gains: the controller's gains: ``"book"`` (the scenario's, default), ``"tuned"`` (the shipped
            tuned gains of ``task``) or the path of a gains file (:mod:`snake_mj.scenarios.gains`);
            ``overrides`` of ``controller.*`` keys still win over them.
        task: with ``gains="tuned"``: the benchmark task whose tuned gains to use.
        progress: show a progress bar on stderr (when it is a terminal).

    Returns:
        The run, with its folder, metrics and time series. A run that diverged or whose
            controller failed is returned too, with ``status`` and ``reason`` saying so and its
            partial outputs written.

    Raises:
        ScenarioError: an unknown scenario, key, value, engine or gains choice (before anything runs).
        RenderUnavailable: ``video=True`` without an off-screen OpenGL backend.
    """
    from snake_mj.scenarios import load

    items = _override_items(overrides)
    if seed is not None:
        items.append(f"seed={int(seed)}")
    if duration_s is not None:
        items.append(f"duration_s={float(duration_s)!r}")
    if gains != "book" or task:
        from snake_mj.errors import ScenarioError
        from snake_mj.scenarios.gains import choice

        if task and gains != "tuned":
            raise ScenarioError(f"--task {task}", "only with --gains tuned (it names whose tuned gains to use)")
        # the gains before the other overrides, so that an explicit controller.* override still wins
        items = choice(gains, task, load(str(scenario), items).controller_kind, engine)[1] + items
    sc = load(str(scenario), items)
    if video:  # fail before simulating, not after
        from snake_mj.outputs.render import check_backend

        check_backend()
    folder = Path(out) if out is not None else default_out_dir(sc, engine)
    assembly = build.assemble(sc, engine)
    update, bar = _progress_bar(int(round(assembly.config.duration_s / assembly.config.control_dt_s))) \
        if progress else (None, None)
    try:
        res = run_loop(assembly, update)
    finally:
        if bar is not None:
            bar.close()
    written = write_run(res, folder, rrd=rrd, video=video, scenario=sc)
    return Run(folder, written.metrics, res.timeseries, sc.name, engine, res)
