"""The control loop: the only loop that drives a plant with a controller.

scenario (data) → :func:`snake_mj.build.assemble` → an :class:`Assembly` (plant, controller, task,
settings, perturbation) → :func:`run_loop` → sinks (:mod:`snake_mj.outputs.runfolder`: metrics,
time series, rerun, figures, video). Per control period k
(t = k Te) the loop only steps and records:

1. the task changes the plant (``task.before_step``: the true friction c(t), ...);
2. the controller gets the measurement (t, θ, θ̇, p, ṗ, the torque applied during the last
   period, the task's reference) and returns τ and its declared signals;
3. the plant saturates τ at the actuator limit and holds it for Te (a whole number of physics
   steps); it checks the state for NaN and explosions every step.

The periods between two logged samples run in one compiled call (:mod:`snake_mj.blocks`) when
the plant and the controller both offer a compiled form and the task needs nothing of them; they
are the same operations on the same values (the series are the same bit for bit), so the steps
above describe those periods too. Where the plant's kernel also reads its health (the MuJoCo
snakes), the logged period's own step 3 and its health open that call (its lead period): only
its measurement, controller step and row run in Python, and where the law has a logged form (C4,
C5; a run without noise or delay, after :data:`TIMED_PERIODS` timed steps) the block before it has
run its controller step too.

Samples are logged every ``log_dt_s``; the plant's per-contact health (normal-force ratio,
contact loss, lift, new warnings) is read at the same stride, so that the per-step Python work is
O(1) calls. A run ends ``completed``, ``diverged`` (the state blew up:
time and reason) or ``failed`` (the controller raised, returned a torque of the wrong shape or a
non-finite torque, or logged an undeclared signal: reason); every sample computed so far is kept.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from snake_mj._loop_kernels import first_nonfinite, step_totals, step_totals_mapped
from snake_mj.errors import SimulationDiverged
from snake_mj.perturb import Perturbation
from snake_mj.plant.base import GroundFrictionPlant, Health, Plant
from snake_mj.protocol import Measurement, Signal
from snake_mj.recorder import Recorder
from snake_mj.task import Task

if TYPE_CHECKING:  # the loop calls a controller's methods only; the controllers package is not needed to run it
    from controllers import Controller

STATE_SIGNALS = (
    Signal("t", "s", "time t [s]"),
    Signal("theta", "rad", "θ [rad]"),
    Signal("theta_dot", "rad/s", "θ̇ [rad/s]"),
    Signal("p", "m", "p [m]"),
    Signal("p_dot", "m/s", "ṗ [m/s]"),
    Signal("tau_cmd", "N m", "τ commanded [N m]"),
    Signal("tau", "N m", "‖τ‖ [N m]", plot=True, figure="torque_norm"),
)
"""Signals the loop itself records."""
TIMED_PERIODS = 20
"""The controller steps the loop times in Python (the logged periods after t = 0, and any period a
block left to Python) before a compiled block may run the logged periods' law itself (its logged
form: :meth:`snake_mj.blocks.Block.logged_output`), so that the run's ``controller_us_per_step``
stays measured: 20 steps of a few tens of µs, the first 0.2 s of a 10 ms log."""
CONTROLLER_PREFIX = "ctrl_"
"""Prefix of a controller signal whose name a task or the loop already uses (kept, not dropped)."""


class ControllerFailed(RuntimeError):
    """The controller raised, or returned a bad torque or an undeclared signal."""

    def __init__(self, time: float, controller: str, reason: str) -> None:
        self.time = time
        self._args = (time, controller, reason)
        super().__init__(f"controller {controller!r} failed at t = {time:.4f} s: {reason}")

    def __reduce__(self):  # picklable (a process pool re-raises it in the parent)
        return type(self), self._args


@dataclass(frozen=True)
class RunConfig:
    """How long and how finely a run is stepped and logged.

    Attributes:
        duration_s: simulated time (s).
        control_dt_s: control period Te (s).
        log_dt_s: logging period (s), a whole multiple of Te.
        t_settle_s: start of the settling window of the metrics (s).
    """

    duration_s: float
    control_dt_s: float
    log_dt_s: float
    t_settle_s: float


@dataclass(frozen=True)
class Assembly:
    """Everything :func:`run_loop` needs to run one scenario on one engine (made by
    :func:`snake_mj.build.assemble`).

    Attributes:
        plant: the engine's plant of the robot.
        controller: the scenario's controller, built on its nominal model.
        task: initial state, reference, friction schedule, errors and metrics.
        config: duration, control and logging periods, settling time.
        info: the run's labels for its metrics (:func:`snake_mj.build.run_info`).
        perturbation: measurement noise and command delay, or None when the scenario sets neither.
    """

    plant: Plant
    controller: Controller
    task: Task
    config: RunConfig
    info: dict[str, Any]
    perturbation: Perturbation | None


@dataclass
class RunResult:
    """Everything a run produced (before it is written to disk).

    Attributes:
        timeseries: arrays sampled every ``log_dt_s`` by name (see :class:`Recorder`; a long run's
            are a :class:`snake_mj.series.SpilledSeries`).
        totals: control-rate accumulators (energy, saturation, max torque, health extremes).
        status: ``"completed"``, ``"diverged"`` or ``"failed"``.
        reason: one-line reason ("" when completed).
        wall_time_s: wall-clock time of the loop.
        steps: control steps taken.
        physics_dt_s: the plant's internal step.
        signals: declarations of every logged signal (loop, task, controller).
        config: the run configuration.
        task: the task (it computes its own metrics).
        info: labels of the run from the builder (scenario name, engine, controller, seed, ...).
    """

    timeseries: Mapping[str, np.ndarray]
    totals: dict[str, float]
    status: str
    reason: str
    wall_time_s: float
    steps: int
    physics_dt_s: float
    signals: dict[str, Signal]
    config: RunConfig
    task: Task
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def engine(self) -> str:
        return str(self.info.get("engine", ""))


def controller_us_per_step(totals: Mapping[str, Any], steps: int) -> float:
    """The controller's own time per period (µs), over the periods the loop ran and timed in
    Python (the first excluded: it loads compiled code; the compiled blocks run the law inside one
    call with the plant and time neither apart). With blocks that is the logged periods' steps, and
    for a law with a logged form (C4, C5) only the first :data:`TIMED_PERIODS` of them: the law in
    a block is the bench's ``law in block`` column."""
    timed = totals.get("controller_steps")
    return 1e6 * float(totals.get("controller_s", 0.0)) / max(int(timed) if timed is not None else steps - 1, 1)


def declared_signals(task: Task, controller: Controller, plant: Plant | None = None
                     ) -> tuple[dict[str, Signal], dict[str, str]]:
    """All signal declarations of a run, and the controller's name → logged name map (a name
    the loop or the task already uses gets :data:`CONTROLLER_PREFIX`). ``tau_cmd`` and ``tau``
    carry the plant's input unit and symbol (the snake's: N m, τ, as in :data:`STATE_SIGNALS`)."""
    sig = {s.name: s for s in STATE_SIGNALS + task.signals}
    if plant is not None:
        u, lab = plant.input_unit, plant.input_label
        sig["tau_cmd"] = Signal("tau_cmd", u, f"{lab} commanded [{u}]")
        sig["tau"] = Signal("tau", u, f"‖{lab}‖ [{u}]", plot=True, figure="torque_norm")
    rename: dict[str, str] = {}
    for s in controller.signals:
        name = CONTROLLER_PREFIX + s.name if s.name in sig else s.name
        rename[s.name] = name
        sig[name] = Signal(name, s.unit, s.label, s.plot, s.figure, s.summary, s.logy)
    return sig, rename


def _controller_step(controller: Controller, meas: Measurement, n_tau: int, rename: dict[str, str],
                     logged: bool = True):
    """Call the controller; check its torque, and its signals on a ``logged`` step, the only steps
    whose signals are read (raise :class:`ControllerFailed`; the first step is logged, so an
    undeclared signal fails the run at t = 0)."""
    try:
        out = controller.step(meas)
        tau = np.asarray(out.tau, dtype=float)
    except Exception as e:  # the user's code: any exception ends the run as failed
        raise ControllerFailed(meas.t, type(controller).__name__, f"{type(e).__name__}: {e}") from e
    if tau.shape != (n_tau,):
        raise ControllerFailed(meas.t, type(controller).__name__,
                               f"torque has shape {tau.shape}, expected ({n_tau},)")
    bad = first_nonfinite(tau)
    if bad >= 0:
        raise ControllerFailed(meas.t, type(controller).__name__,
                               f"non-finite torque {tau[bad]!r} at joint {bad + 1}")
    if logged and not out.signals.keys() <= rename.keys():  # one set comparison in C; the loop names the culprit
        name = type(controller).__name__
        for k in out.signals:
            if k not in rename:
                raise ControllerFailed(meas.t, name, f"signal {k!r} is not declared in {name}.signals")
    return out, tau


def _state_row(t: float, s, task: Task, ref, plant_row: dict[str, float]) -> dict[str, Any]:
    row: dict[str, Any] = {"t": t, "theta": s.theta, "theta_dot": s.theta_dot, "p": s.p, "p_dot": s.p_dot}
    row.update(task.errors(s, ref))
    row.update(plant_row)
    return row


def _add_health(tot: dict[str, Any], h: Health, t: float, plant: Plant) -> None:
    """Add a logged period's health (after its step, at time t of its start) to the run's totals;
    raise :class:`SimulationDiverged` when it reports NaN."""
    tot["warnings"] += h.warnings  # counted since the last health() call: none lost
    tot["health_samples"] += 1
    if not math.isnan(h.normal_force_ratio) and t >= 0.1:
        tot["ratio_min"] = min(tot["ratio_min"], h.normal_force_ratio)
        tot["ratio_max"] = max(tot["ratio_max"], h.normal_force_ratio)
        tot["contact_loss_samples"] += int(h.links_without_contact > 0)
        tot["contact_samples"] += 1
    if not math.isnan(h.max_lift_m):
        tot["max_lift"] = max(tot["max_lift"], h.max_lift_m)
    if h.nan:
        raise SimulationDiverged(plant.time, "plant state", "NaN")


def _block_periods(block: Any, task: Task, plant: Plant, k0: int, steps: int, stride: int, dt: float, ref,
                   tau_applied: np.ndarray, lead: np.ndarray | None, running: tuple, tot: dict[str, Any],
                   log_next: bool = False) -> tuple[int, tuple, np.ndarray | None, SimulationDiverged | None] | None:
    """Run a compiled block from period ``k0`` up to the next logged one (after its ``lead`` period,
    when given) on the loop's running totals (energy, ∫‖τ‖², saturated periods, saturated joint
    samples, max ‖τ‖), and with ``log_next`` the law of that logged period too when the block
    reaches it and the run goes on past it (:meth:`snake_mj.blocks.Block.logged_output`). Returns
    None when the task lets no period run there (nothing ran), else (the periods its law ran, the
    totals after them, the torque applied in its last period or None when nothing ran, the
    divergence it raised or None). A divergence keeps the totals of the periods before it; the
    task and the plant are left as after its last period."""
    end = min(steps, (k0 // stride + 1) * stride)
    count, friction = task.block_inputs(plant, k0, end - k0, dt)
    if not count:
        return None
    b = block.totals
    b[:] = running
    failed = None
    try:
        block.run(count, k0, dt, plant.time, ref, tau_applied, friction, lead,
                  log_next and k0 + count == end and end < steps)
    except SimulationDiverged as e:
        failed = e
    ran = block.periods - tot["block_steps"]
    tot["block_steps"] = block.periods
    if friction is not None and ran:
        task.before_step(plant, (k0 + ran - 1) * dt)
    energy, tau_sq, sat, sat_j, max_norm = b.tolist()
    return (ran, (energy, tau_sq, int(sat), int(sat_j), max_norm),
            block.applied.copy() if ran or block.lead_ran else None, failed)


def _block(plant: Plant, controller: Controller, perturbation: Perturbation | None):
    """The run's compiled block (:func:`snake_mj.blocks.block_for`), or None; the blocks' module (it
    imports the laws' kernels from :mod:`controllers`) loads only when both parts can offer one."""
    if getattr(plant, "compiled_plant", None) is None or getattr(controller, "compiled_law", None) is None:
        return None  # a duck-typed plant or controller
    from snake_mj import blocks

    return blocks.block_for(plant, controller, perturbation)


def run_loop(run: Assembly, progress: Callable[[int], None] | None = None) -> RunResult:
    """Run one assembled run to its end, to divergence or to a controller failure (module
    docstring); ``progress`` is called with the control step about every 1000 steps.

    The assembly's ``perturbation`` (a :class:`snake_mj.perturb.Perturbation`) adds measurement
    noise before the controller and delays the command on its way to the actuators; None: neither."""
    plant, controller, task, config, perturbation = run.plant, run.controller, run.task, run.config, run.perturbation
    dt = config.control_dt_s
    steps = int(round(config.duration_s / dt))
    stride = int(round(config.log_dt_s / dt))
    limit = plant.torque_limit
    n, n_in = plant.n, plant.n_inputs
    rate_map = plant.power_map
    signals, rename = declared_signals(task, controller, plant)
    renamed = any(k != v for k, v in rename.items())
    plant.reset(task.initial_state())
    controller.reset()
    if perturbation is not None:
        perturbation.reset()
    block = _block(plant, controller, perturbation) if stride > 1 else None  # after the resets: this run's state
    logs = block is not None and block.logs  # its law's logged periods can run in its blocks
    rec = Recorder(steps // stride + 2, context=f" (now log_dt_s = {config.log_dt_s:g} s, duration_s = "
                                              f"{config.duration_s:g} s)")
    tot = dict(energy=0.0, tau_sq=0.0, sat_steps=0, sat_joint_samples=0, max_tau_norm=0.0, ratio_min=math.inf,
               ratio_max=-math.inf, contact_loss_samples=0, contact_samples=0, warnings=0, max_lift=-math.inf,
               health_samples=0, controller_s=0.0, controller_steps=0, block_steps=0,
               ground_health=isinstance(plant, GroundFrictionPlant))
    clock = time.perf_counter
    # the per-step totals in locals (written into tot after the loop; a dict update is 4× slower)
    energy, tau_sq, sat_steps, sat_joint, max_norm, controller_s, timed = 0.0, 0.0, 0, 0, 0.0, 0.0, 0
    status, reason = "completed", ""
    t0 = time.perf_counter()
    k = 0
    tau_applied = np.zeros(n_in)
    try:
        while k <= steps:
            t = k * dt
            plant_row = task.before_step(plant, t)
            s = plant.observe()
            ref = task.reference(t)
            out = None
            logged = k % stride == 0 or k == steps
            row: dict[str, Any] = _state_row(t, s, task, ref, plant_row) if logged else {}
            if k < steps:  # the final sample has no control step
                out = block.logged_output(k, ref) if logged and logs else None
                if out is not None:  # its law ran in the block before (its logged form)
                    tau_cmd = out.tau
                else:
                    meas = Measurement(t, s.theta, s.theta_dot, s.p, s.p_dot, tau_applied, ref)
                    if perturbation is not None:
                        meas = perturbation.observe(meas)
                    if block is not None:  # the law's state from the blocks before
                        block.release()
                    c0 = clock()
                    try:
                        out, tau_cmd = _controller_step(controller, meas, n_in, rename, logged)
                        if k:  # the controller's own compute time (the first step loads compiled code)
                            controller_s += clock() - c0
                            timed += 1
                    except ControllerFailed:
                        rec.add(row or _state_row(t, s, task, ref, plant_row))  # keep the state it failed at
                        raise
                tau_sent = tau_cmd if perturbation is None else perturbation.actuate(tau_cmd)
            lead = (out is not None and block is not None and logged and block.leads and (k + 1) % stride
                    and k + 1 < steps)
            if row:
                if out is not None:
                    row["tau_cmd"] = tau_cmd
                    # at the logging stride only; a lead period saturates it in its block (its place kept)
                    row["tau"] = None if lead else plant.saturate(tau_sent)
                    if renamed:
                        for name, v in out.signals.items():
                            row[rename[name]] = v
                    else:  # the controller's names are the logged ones: one update in C
                        row.update(out.signals)
                if not lead:
                    rec.add(row)
            if out is None:
                break
            if lead:  # this period's step, the health after it and the periods up to the next logged one
                res = _block_periods(block, task, plant, k + 1, steps, stride, dt, ref, tau_applied, tau_sent,
                                     (energy, tau_sq, sat_steps, sat_joint, max_norm), tot,
                                     logs and timed >= TIMED_PERIODS)
                led = res is not None and block.lead_ran
                row["tau"] = block.lead_applied if led else plant.saturate(tau_sent)
                rec.add(row)  # copied into the series here
                if res is not None:
                    ran, (energy, tau_sq, sat_steps, sat_joint, max_norm), applied, failed = res
                    if led:  # the health of the periods before a divergence first
                        # the block stops after the lead when it could not read the health: the plant reads it
                        _add_health(tot, block.lead_health() or plant.health(), t, plant)
                        if progress is not None and k % 1000 < stride:
                            progress(k)
                        k += 1 + ran
                        tau_applied = applied
                    if failed is not None:
                        raise failed
                    if led:
                        continue
            applied = plant.step(tau_sent)
            tau_applied = applied
            if rate_map is None:
                power, sat_any, sat_count, norm = step_totals(applied, tau_sent, s.theta_dot, limit)
            else:
                power, sat_any, sat_count, norm = step_totals_mapped(applied, tau_sent, s.theta_dot, rate_map)
            energy += power * dt  # |τ·φ̇| Te with φ̇ of the period's start (NaN: no work known)
            tau_sq += norm * norm * dt  # ‖τ‖² Te: the control energy ∫‖τ‖² dt
            sat_steps += sat_any
            sat_joint += sat_count
            if norm > max_norm:
                max_norm = norm
            if logged:  # per-contact health at the logging stride (step() checks NaN every step)
                _add_health(tot, plant.health(), t, plant)
                if progress is not None and k % 1000 < stride:
                    progress(k)
            k += 1
            if block is not None and k % stride and k < steps:  # the periods up to the next logged one
                res = _block_periods(block, task, plant, k, steps, stride, dt, ref, tau_applied, None,
                                     (energy, tau_sq, sat_steps, sat_joint, max_norm), tot,
                                     logs and timed >= TIMED_PERIODS)
                if res is not None:
                    ran, (energy, tau_sq, sat_steps, sat_joint, max_norm), applied, failed = res
                    k += ran
                    if applied is not None:
                        tau_applied = applied
                    if failed is not None:
                        raise failed
    except SimulationDiverged as e:
        status, reason = "diverged", str(e)
    except ControllerFailed as e:
        status, reason = "failed", str(e)
    finally:
        if block is not None:  # the controller holds its state as after its last period
            block.release()
    tot.update(energy=energy, tau_sq=tau_sq, sat_steps=sat_steps, sat_joint_samples=sat_joint, max_tau_norm=max_norm,
               controller_s=controller_s, controller_steps=timed)
    tot["warnings"] += plant.health().warnings  # the steps after the last health() call
    wall = time.perf_counter() - t0
    ts = rec.arrays()
    done = k if status != "completed" else steps
    return RunResult(
        ts,
        {**tot, "n": n, "n_inputs": n_in},
        status,
        reason,
        wall,
        done,
        plant.physics_dt(),
        signals,
        config,
        task,
        dict(run.info),
    )


__all__ = ["Assembly", "ControllerFailed", "Recorder", "RunConfig", "RunResult", "STATE_SIGNALS",
           "controller_us_per_step", "declared_signals", "run_loop"]
