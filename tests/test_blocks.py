"""The loop's compiled blocks (:mod:`snake_mj.blocks`) run the same periods as the Python loop.

Every run here is made twice, with the blocks and with :func:`snake_mj.blocks.block_for`
returning None (every period in Python), and the two must agree bit for bit: every logged
series, the totals (energy, ∫‖τ‖², saturation counts, max ‖τ‖), the status, the reason and the
periods run. The cases cover each law the blocks run (C1; C2 and C3, the sliding-mode laws with
C3's adaptive η of book eq. 2.34; C4 and C5, whose time-delay estimate reads the torque applied
in the period before and whose history the kernel updates in place; C6 and C7, whose λ̇² is the
C library's pow as in Python and whose C7 adaptation carries F of the last period; the fixed
gait's PD, which reads the time) on both engines, with and without the in-loop perturbations
(measurement noise, whose draws a block makes at once, and a command delay) and each friction schedule (the book's ch2
polynomial, which changes every period, Table 4.1's random draws, a constant one; the analytic
Coulomb law, whose substep count follows the friction), a divergence inside a block and a
controller failure inside one; C8 and C9 on the MuJoCo channel, whose walls change the model
before every physics step from the contacts of the step before; the learned policies' held
torques. Durations are a few seconds: a block spans the 9 periods between
two logged samples, so a 2 s run already holds about 180 of them.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
import pytest

from snake_mj import blocks, build, runner
from snake_mj._loop_kernels import step_totals
from snake_mj.scenarios import load


def _digest(ts) -> str:
    h = hashlib.sha256()
    for k in sorted(ts):
        h.update(k.encode())
        h.update(np.ascontiguousarray(ts[k]).tobytes())
    return h.hexdigest()


def _run(name: str, engine: str, sets: list[str], duration: float, compiled: bool, monkeypatch,
         prepare=None) -> runner.RunResult:
    a = build.assemble(load(name, sets), engine, duration_s=duration)
    if prepare is not None:
        prepare(a)
    with monkeypatch.context() as m:
        if not compiled:
            m.setattr(blocks, "block_for", lambda *args: None)
        return runner.run_loop(a)


TOTALS = ("energy", "tau_sq", "sat_steps", "sat_joint_samples", "max_tau_norm", "warnings", "health_samples",
          "ratio_min", "ratio_max", "contact_loss_samples", "contact_samples", "max_lift")
"""The loop's totals a block adds to: its periods' and, after a lead period, the plant's health."""


def _same(a: runner.RunResult, b: runner.RunResult) -> None:
    assert (a.status, a.reason, a.steps) == (b.status, b.reason, b.steps)
    assert {k: a.totals[k] for k in TOTALS} == {k: b.totals[k] for k in TOTALS}
    assert a.timeseries.keys() == b.timeseries.keys()
    assert _digest(a.timeseries) == _digest(b.timeseries)


UNCERTAIN = ["friction.schedule='ch4-random'", "perturb.noise_theta_rad=0.002", "perturb.noise_theta_dot_radps=0.02",
             "perturb.delay_steps=1", "perturb.nominal_friction_scale=2.0"]
"""The in-loop perturbations of the planar-uncertain-v2 task: measurement noise and a one-period delay."""

POLICIES = Path(__file__).resolve().parent.parent / "snake_mj" / "scenarios" / "policies"


def _policy(task: str, name: str) -> list[str]:
    """The shipped policy ``name`` of ``task`` as the controller (its torque held between evaluations)."""
    return ['controller.kind="policy"', f'controller.path="{POLICIES / task / name}.npz"']


CASES = [
    ("ch2-baseline", "mujoco", []),
    ("ch2-baseline", "analytic", []),
    ("ch2-smc", "mujoco", []),
    ("ch2-smc", "analytic", []),
    ("ch2-asmc", "mujoco", ["friction.schedule='ch4-random'", "friction.resample_s=0.25"]),
    ("ch2-asmc", "analytic", ["friction.schedule='ch4-random'", "friction.resample_s=0.25"]),
    ("ch2-baseline", "mujoco", ["friction.schedule='constant'"]),
    ("ch2-baseline", "analytic", ["analytic.friction_law='coulomb'"]),
    ("gait", "mujoco", []),
    ("gait", "analytic", []),
    ("ch3-tdc", "mujoco", []),
    ("ch3-tdc", "analytic", []),
    ("ch4-artdc", "mujoco", []),
    ("ch4-artdc", "analytic", []),
    ("ch5-flat", "mujoco", []),
    ("ch5-flat", "analytic", []),
    ("ch5-flat-arc", "mujoco", []),
    ("ch5-flat-arc", "analytic", []),
    ("ch2-baseline", "mujoco", UNCERTAIN),
    ("ch3-tdc", "analytic", UNCERTAIN),
    ("ch5-flat-arc", "mujoco", UNCERTAIN),
    ("gait", "analytic", ["perturb.noise_p_m=0.01", "perturb.noise_p_dot_mps=0.01", "perturb.delay_steps=3"]),
    # the channel on MuJoCo: the walls' update before every physics step reads the contacts and
    # constraint forces from the mjData (snake_mj.plant._mjdata); C8 and C9 compute their nominal
    # wall loads in the block
    ("ch6-channel", "mujoco", []),
    ("ch6-channel-arc", "mujoco", []),
    ("ch6-channel", "mujoco", ["mujoco.wall_friction='native'"]),  # the cone's μ from the slip, per physics step
    ("ch6-channel-mismatch", "mujoco", ["channel.damping='joint'", "perturb.noise_theta_rad=0.002",
                                        "perturb.delay_steps=1"]),
    # the analytic channel: the block re-picks the substep count after every period, as its step does
    # (the ratchet wall law needs 61-67 substeps, changing with the state)
    ("ch6-channel", "analytic", []),
    ("ch6-channel-arc", "analytic", []),
    ("ch6-channel", "analytic", ["friction.wall='ratchet'"]),
    # the shipped learned policies: the blocks run the periods that hold the torque; a period that
    # evaluates the network (every 10th, which is every logged one) runs in Python
    ("ch5-baseline", "analytic", ["friction.schedule='constant'", "friction.ct=0.5", "friction.cn=3.0",
                                  *_policy("planar-track-v2", "ppo-analytic")]),  # planar-track-v2's ground
    ("ch5-baseline", "analytic", UNCERTAIN + _policy("planar-uncertain-v2", "sac-analytic")),
    ("ch6-channel", "mujoco", _policy("channel-v3", "ppo-mujoco")),
]


@pytest.mark.parametrize("name,engine,sets", CASES, ids=[f"{c[0]}-{c[1]}-{i}" for i, c in enumerate(CASES)])
def test_blocks_give_the_python_loops_run_bit_for_bit(name, engine, sets, monkeypatch) -> None:
    python = _run(name, engine, sets, 2.0, False, monkeypatch)
    compiled = _run(name, engine, sets, 2.0, True, monkeypatch)
    _same(python, compiled)
    assert python.totals["block_steps"] == 0
    # every period but the logged ones (one in 10 at log_dt 10 ms) and t = 0 ran in a block
    assert compiled.totals["block_steps"] == compiled.steps - compiled.steps // 10
    # the logged periods after t = 0 ran the controller's step in Python, timed; with a law's logged
    # form (C4, C5, on a run without noise or delay), only until the loop timed TIMED_PERIODS of them
    logged = compiled.steps // 10 - 1
    timed = min(logged, runner.TIMED_PERIODS) if _logs(name, engine, sets) else logged
    assert compiled.totals["controller_steps"] == timed


def _logs(name: str, engine: str, sets: list[str]) -> bool:
    """Whether the run's block can run its logged periods' law (:attr:`snake_mj.blocks.Block.logs`)."""
    a = build.assemble(load(name, sets), engine, duration_s=1.0)
    a.plant.reset(a.task.initial_state())
    a.controller.reset()
    block = blocks.block_for(a.plant, a.controller, a.perturbation)
    return block is not None and block.logs


@pytest.mark.parametrize("engine", ["mujoco", "analytic"])
def test_a_divergence_inside_a_block_ends_the_run_as_the_plants_step_does(engine, monkeypatch) -> None:
    # K_D Te = 2.2 > 2 (the sampled-data bound of controllers.laws.loop_bounds) with no actuator
    # limit: the shape loop grows about 20 % a period and the state leaves its bounds at t = 0.07 s
    sets = ["robot.torque_limit_nm=1e9", "controller.KD=2200", "perturb.delay_steps=2", "perturb.noise_theta_rad=1e-4"]
    python = _run("ch2-baseline", engine, sets, 1.0, False, monkeypatch)
    compiled = _run("ch2-baseline", engine, sets, 1.0, True, monkeypatch)
    assert python.status == "diverged", python.reason
    assert python.steps % 10 != 0  # it diverged in a period a block runs
    _same(python, compiled)


def _leads(monkeypatch) -> list[bool]:
    """Record, for every block call of the runs that follow, whether it ran a lead period."""
    seen: list[bool] = []
    real = blocks.Block.run

    def run(self, *args, **kwargs):
        try:
            return real(self, *args, **kwargs)
        finally:
            seen.append(self.lead_ran)

    monkeypatch.setattr(blocks.Block, "run", run)
    return seen


@pytest.mark.parametrize("name,engine,sets", [("ch2-baseline", "mujoco", []), ("ch3-tdc", "mujoco", []),
                                              ("ch6-channel", "mujoco", []), ("ch6-channel-arc", "mujoco", []),
                                              ("ch2-baseline", "analytic", []),
                                              ("ch2-baseline", "analytic", ["analytic.friction_law='coulomb'"]),
                                              ("ch6-channel", "analytic", ["friction.wall='ratchet'"])])
def test_a_logged_periods_step_runs_in_the_block_after_it_where_the_kernel_reads_the_health(
        name, engine, sets, monkeypatch) -> None:
    # the kernel runs the logged period's step and reads the health after it (MuJoCo: from the
    # mjData, planar_health_at, chain_health_at; analytic: NaN in the state, after which the
    # channel's block re-picks its substep count), so every block starts with it, t = 0's included;
    # the runs' bits are the Python loop's (test_blocks_give_the_python_loops_run_bit_for_bit)
    seen = _leads(monkeypatch)
    r = _run(name, engine, sets, 0.5, True, monkeypatch)
    assert r.status == "completed"
    assert len(seen) == r.steps // 10
    assert sum(seen) == len(seen)


@pytest.mark.parametrize("engine", ["mujoco", "analytic"])
def test_a_divergence_in_a_logged_periods_step_ends_the_run_as_the_plants_step_does(engine, monkeypatch) -> None:
    # the run of the test above, logged every d periods where d is the period whose step diverges:
    # that period's step runs in the block as its lead
    sets = ["robot.torque_limit_nm=1e9", "controller.KD=2200", "perturb.delay_steps=2", "perturb.noise_theta_rad=1e-4"]
    d = _run("ch2-baseline", engine, sets, 1.0, False, monkeypatch).steps
    assert d > 2
    sets.append(f"log_dt_s={d * 1e-3!r}")
    seen = _leads(monkeypatch)
    python = _run("ch2-baseline", engine, sets, 1.0, False, monkeypatch)
    compiled = _run("ch2-baseline", engine, sets, 1.0, True, monkeypatch)
    assert python.status == "diverged" and python.steps == d, python.reason
    _same(python, compiled)
    # the block after t = 0, then the lead that diverged
    assert seen == [True, False]


def test_a_block_stops_after_its_lead_when_the_mjdata_has_no_contact(monkeypatch) -> None:
    """The lead period of a snake in the air: the block runs it, reads no health (no contact) and
    stops; the plant's health() then reads the mjData, the same as after the plant's own step."""
    import mujoco

    plants = []
    for _ in range(2):
        a = build.assemble(load("ch2-baseline"), "mujoco", duration_s=1.0)
        runner.run_loop(build.assemble(load("ch2-baseline"), "mujoco", duration_s=0.05))  # compiled
        a.plant.reset(a.task.initial_state())
        a.controller.reset()
        if not plants:  # the block, made on the ground, where the plant confirms the mjData's layout
            block = blocks.block_for(a.plant, a.controller, None)
        d = a.plant.data
        d.qpos[a.plant.q_z] += 0.05  # 5 cm up: falling, no contact for about 0.1 s
        mujoco.mj_forward(a.plant.model, d)
        a.plant._x_obs = None
        assert d.ncon == 0
        plants.append(a)
    tau = np.full(plants[0].plant.n_inputs, 0.3)
    assert block is not None and block.leads
    done = block.run(5, 1, 1e-3, 0.0, plants[0].task.reference(0.0), np.zeros_like(tau), None, lead=tau)
    assert (block.lead_ran, done, block.lead_health()) == (True, 0, None)
    p, q = plants[0].plant, plants[1].plant
    applied = q.step(tau)
    assert block.applied.tobytes() == applied.tobytes()
    assert p.observe().to_vector().tobytes() == q.observe().to_vector().tobytes() and p.time == q.time
    assert p.health() == q.health()
    # the lead's totals, as the loop adds them after the plant's step (at rest: θ̇ = 0, no work)
    power, _, _, norm = step_totals(applied, tau, np.zeros(p.n), p.torque_limit)
    assert block.totals.tolist() == [power * 1e-3, norm * norm * 1e-3, 0.0, 0.0, norm] and norm > 0.0


@pytest.mark.parametrize("sets", [[], UNCERTAIN], ids=["plain", "noise-and-delay"])
def test_a_controller_failure_inside_a_block_fails_the_run_as_the_python_loop_does(sets, monkeypatch) -> None:
    # with noise, the block stops before the failing period and puts the generators back where the
    # Python loop draws that period's noise
    # C3's η̇ (eq. 2.34) with η̄ = NaN: once η passes μ = 2 (about 0.5 s at η̇ = μ) η is NaN and the
    # next torque is not finite; the parameters are set past their validation, on purpose
    def poison(a: runner.Assembly) -> None:
        object.__setattr__(a.controller.params, "eta_bar", math.nan)
        object.__setattr__(a.controller.params, "mu", 2.0)

    python = _run("ch2-asmc", "analytic", sets, 2.0, False, monkeypatch, poison)
    compiled = _run("ch2-asmc", "analytic", sets, 2.0, True, monkeypatch, poison)
    assert python.status == "failed" and "non-finite torque" in python.reason, python.reason
    assert python.steps % 10 != 0
    _same(python, compiled)


def _logged_outputs(monkeypatch) -> list[int]:
    """Record the logged periods whose output came from a block's logged form, in the runs that follow."""
    seen: list[int] = []
    real = blocks.Block.logged_output

    def logged_output(self, k, reference):
        out = real(self, k, reference)
        if out is not None:
            seen.append(k)
        return out

    monkeypatch.setattr(blocks.Block, "logged_output", logged_output)
    return seen


@pytest.mark.parametrize("engine", ["mujoco", "analytic"])
@pytest.mark.parametrize("name,sets,logs", [("ch2-baseline", [], False), ("ch3-tdc", [], True),
                                            ("ch4-artdc", [], True), ("ch3-tdc", UNCERTAIN, False),
                                            ("ch2-smc", [], False), ("ch6-channel", [], False)],
                         ids=["C1", "C4", "C5", "C4-noise-and-delay", "C2", "C8"])
def test_a_logged_periods_law_runs_in_the_block_before_it_once_the_loop_timed_its_steps(
        name, sets, logs, engine, monkeypatch) -> None:
    # C4 and C5 offer a logged form (CompiledLaw.logged): after TIMED_PERIODS logged periods timed
    # in Python, each block also runs the law of the logged period after it; the series are the
    # same bits (test_blocks_give_the_python_loops_run_bit_for_bit); a measurement with noise or
    # delay, and a law without a logged form (C1, C2, C8), keep the controller's step in Python
    seen = _logged_outputs(monkeypatch)
    r = _run(name, engine, sets, 1.0, True, monkeypatch)
    assert r.status == "completed" and _logs(name, engine, sets) == logs
    first = 10 * (runner.TIMED_PERIODS + 1)  # t = 0, then the timed ones
    assert seen == (list(range(first, r.steps, 10)) if logs else [])


@pytest.mark.parametrize("engine", ["mujoco", "analytic"])
def test_a_logged_form_with_a_non_finite_torque_leaves_the_period_to_the_controllers_step(engine, monkeypatch) -> None:
    # C5 with η_σ1 = NaN past its validation: once ‖σ‖ ≤ δ_σ first (about 1 s), η_σ (eq. 4.22) is
    # NaN and the next torque is not finite. Logged every d periods, d the failing one, with no period timed
    # first: the block before it runs its logged form, which refuses it with nothing changed; the
    # controller's step then fails the run as in the Python loop
    def poison(a: runner.Assembly) -> None:
        a.controller._kernel_prm[9] = math.nan  # the compiled step's copy of prm (tdc_kernel)
        a.controller._prm[9] = math.nan

    monkeypatch.setattr(runner, "TIMED_PERIODS", 0)
    d = _run("ch4-artdc", engine, [], 3.0, False, monkeypatch, poison).steps
    assert 10 < d < 3000
    sets = [f"log_dt_s={d * 1e-3!r}"]
    seen = _logged_outputs(monkeypatch)
    asked: list[bool] = []
    real = blocks.Block.run

    def run(self, *args):
        asked.append(args[8])  # log_next
        return real(self, *args)

    monkeypatch.setattr(blocks.Block, "run", run)
    python = _run("ch4-artdc", engine, sets, 3.0, False, monkeypatch, poison)
    compiled = _run("ch4-artdc", engine, sets, 3.0, True, monkeypatch, poison)
    assert python.status == "failed" and python.steps == d and "non-finite torque" in python.reason, python.reason
    _same(python, compiled)
    assert asked == [True] and seen == []  # one block, up to d, asked for d's logged form: refused


def test_a_task_whose_reference_changes_at_a_logged_period_after_a_block_is_refused(monkeypatch) -> None:
    # Task.block_inputs promises the reference through the logged period after a block, whose law
    # the block may run; a task that breaks it gets a readable error, not a row of the old reference
    from snake_mj.protocol import Reference

    a = build.assemble(load("ch3-tdc"), "analytic", duration_s=1.0)
    later = Reference(heading=0.0, speed=0.06)
    real = a.task.reference
    monkeypatch.setattr(a.task, "reference", lambda t: real(t) if t < 0.5 else later)
    with pytest.raises(RuntimeError, match="reference changed at the logged period"):
        runner.run_loop(a)


def test_only_the_book_laws_on_the_compiled_kernels_get_blocks() -> None:
    from controllers.baseline import BaselineController

    def block(name: str, engine: str, sets: list[str] = ()) -> blocks.Block | None:
        a = build.assemble(load(name, list(sets)), engine, duration_s=1.0)
        return blocks.block_for(a.plant, a.controller, a.perturbation)

    assert block("ch2-baseline", "mujoco") is not None and block("ch2-smc", "analytic") is not None
    assert block("ch2-baseline", "mujoco", ['kernels="numpy"']) is None
    assert block("ch6-channel", "mujoco") is not None and block("ch6-channel-arc", "mujoco") is not None
    assert block("ch6-channel", "mujoco", ['kernels="numpy"']) is None
    assert block("ch6-channel-arc", "analytic") is not None
    assert block("ch5-baseline", "analytic", _policy("planar-track-v2", "ppo-analytic")) is not None

    class Mine(BaselineController):  # a user's law derived from C1 keeps every period in Python
        pass

    a = build.assemble(load("ch2-baseline"), "analytic", duration_s=1.0)
    mine = Mine(a.controller.ctx, a.controller.params)
    assert mine.compiled_law() is None and blocks.block_for(a.plant, mine, None) is None
