"""Perturbations (``[perturb]``): off by default, seeded, each on its own stream, each doing what it says."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from controllers import Controller, ControlOutput, Measurement, Reference
from snake_mj import build
from snake_mj.api import simulate
from snake_mj.errors import ScenarioError
from snake_mj.perturb import Perturbation, PerturbParams
from snake_mj.robots.snake.scenario import initial_state, plant_robot
from snake_mj.runner import run_loop
from snake_mj.scenarios import load


class _Probe(Controller):
    """Records what it sees and commands a known torque sequence (k-th step: k · 1e-3 N m on every joint)."""

    kind = "probe"
    Params = PerturbParams  # any frozen dataclass with defaults

    def reset(self) -> None:
        self.seen: list[Measurement] = []
        self.k = 0

    def step(self, meas: Measurement) -> ControlOutput:
        self.seen.append(meas)
        self.k += 1
        return ControlOutput(tau=np.full(len(meas.theta) - 1, self.k * 1e-3))


def _probe_run(overrides: list[str], duration: float = 0.2):
    sc = load("ch2-baseline", ["duration_s=" + repr(duration), "log_dt_s=0.001"] + overrides)
    run = build.assemble(sc, "analytic")
    ctrl = _Probe(run.controller.ctx)
    res = run_loop(replace(run, controller=ctrl))
    return res, ctrl


def test_off_by_default_is_bit_identical() -> None:
    a = simulate(load("ch4-tdc", ["duration_s=0.5"]), "analytic").timeseries
    b = simulate(load("ch4-tdc", ["duration_s=0.5", "perturb.delay_steps=0", "perturb.noise_theta_rad=0.0"]),
                 "analytic").timeseries
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert build.make_perturbation(load("ch4-tdc")) is None


def test_noise_has_its_sigma_and_its_own_stream() -> None:
    """σ on θ as set; the friction schedule's draws of the same seed are unchanged by the noise."""
    res, ctrl = _probe_run(["perturb.noise_theta_rad=0.01", "perturb.noise_p_dot_mps=0.002"])
    ts = res.timeseries
    err = np.array([m.theta for m in ctrl.seen]) - ts["theta"][: len(ctrl.seen)]
    assert np.std(err) == pytest.approx(0.01, rel=0.05) and abs(np.mean(err)) < 1e-3
    perr = np.array([m.p_dot for m in ctrl.seen]) - ts["p_dot"][: len(ctrl.seen)]
    assert np.std(perr) == pytest.approx(0.002, rel=0.1)
    np.testing.assert_array_equal(np.array([m.theta_dot for m in ctrl.seen]), ts["theta_dot"][: len(ctrl.seen)])
    quiet = simulate(load("ch4-tdc", ["duration_s=3"]), "analytic").timeseries
    noisy = simulate(load("ch4-tdc", ["duration_s=3", "perturb.noise_theta_rad=0.001"]), "analytic").timeseries
    np.testing.assert_array_equal(quiet["ct"], noisy["ct"])
    np.testing.assert_array_equal(quiet["cn"], noisy["cn"])
    assert not np.array_equal(quiet["theta"], noisy["theta"])


def test_same_seed_same_noise_other_seed_other_noise() -> None:
    a = _probe_run(["perturb.noise_theta_rad=0.01"])[1].seen
    b = _probe_run(["perturb.noise_theta_rad=0.01"])[1].seen
    c = _probe_run(["perturb.noise_theta_rad=0.01", "seed=1"])[1].seen
    assert all(np.array_equal(x.theta, y.theta) for x, y in zip(a, b, strict=True))
    assert not np.array_equal(a[5].theta, c[5].theta)


@pytest.mark.parametrize("k", [1, 3])
def test_delay_applies_the_command_of_k_periods_ago(k: int) -> None:
    res, ctrl = _probe_run([f"perturb.delay_steps={k}"])
    tau, cmd = res.timeseries["tau"], res.timeseries["tau_cmd"]
    np.testing.assert_array_equal(tau[:k], 0.0)
    np.testing.assert_allclose(tau[k:50], cmd[: 50 - k])
    # the controller is told the torque that was applied (what a torque sensor reports)
    np.testing.assert_allclose(ctrl.seen[k + 1].tau_applied, cmd[0])


def test_tighter_torque_limit() -> None:
    res, _ = _probe_run(["perturb.torque_limit_nm=0.05"], duration=0.2)
    assert np.nanmax(np.abs(res.timeseries["tau"])) == pytest.approx(0.05)  # the final sample has no command
    assert plant_robot(load("ch2-baseline", ["perturb.torque_limit_nm=9"])).torque_limit == 7.0  # not looser


def test_nominal_model_mismatch_reaches_only_the_controller() -> None:
    sc = load("ch2-baseline", ["perturb.nominal_mass_scale=1.2", "perturb.nominal_inertia_scale=0.8",
                               "perturb.nominal_length_scale=1.1", "perturb.nominal_friction_scale=0.5"])
    ctrl = build.make_controller(sc)
    r = ctrl.model.robot
    assert (r.mass, r.inertia, r.half_length) == pytest.approx((1.2, 1.6e-3 * 0.8, 0.07 * 1.1))
    assert (ctrl.model.friction.ct, ctrl.model.friction.cn) == (0.5, 2.0)  # ĉ = (1, 4) × 0.5
    plant = build.make_plant(sc, "analytic")
    assert plant.model.robot.mass == 1.0 and plant.model.robot.half_length == 0.07
    c8 = build.make_controller(load("ch6-channel", ["perturb.nominal_friction_scale=0.5"]))
    assert c8.model.channel.mu_fric == 0.25  # "auto" (the channel's 0.5) × 0.5


def test_initial_randomization_is_seeded() -> None:
    a = initial_state(load("ch2-baseline", ["perturb.initial_heading_sd_rad=0.3"]))
    b = initial_state(load("ch2-baseline", ["perturb.initial_heading_sd_rad=0.3"]))
    c = initial_state(load("ch2-baseline", ["perturb.initial_heading_sd_rad=0.3", "seed=4"]))
    np.testing.assert_array_equal(a.theta, b.theta)
    assert np.ptp(a.theta) == pytest.approx(0.0, abs=1e-15) and a.theta[0] != 0.0  # the straight body turned
    assert a.theta[0] != c.theta[0]
    d = initial_state(load("ch2-baseline", ["perturb.initial_posture_sd_rad=0.1"]))
    assert np.ptp(d.theta) > 0 and np.array_equal(d.p, [0.0, 0.0])
    both = initial_state(load("ch2-baseline", ["perturb.initial_posture_sd_rad=0.1",
                                                      "perturb.initial_heading_sd_rad=0.3"]))
    np.testing.assert_allclose(both.theta, a.theta + d.theta, rtol=1e-12)  # each from its own stream


def test_each_noise_channel_has_its_own_stream() -> None:
    """Adding noise on θ̇ leaves the θ noise of the same seed unchanged."""
    a = _probe_run(["perturb.noise_theta_rad=0.01"])[1].seen
    b = _probe_run(["perturb.noise_theta_rad=0.01", "perturb.noise_theta_dot_radps=0.1"])[1].seen
    np.testing.assert_array_equal(a[0].theta, b[0].theta)
    assert not np.array_equal(a[0].theta_dot, b[0].theta_dot)


@pytest.mark.parametrize("override", ["perturb.noise_theta_rad=-0.1", "perturb.delay_steps=-1",
                                      "perturb.nominal_mass_scale=0", "perturb.torque_limit_nm=-2",
                                      "perturb.delay_steps=1.5", "perturb.loudness=3"])
def test_bad_perturbation_names_the_key(override: str) -> None:
    with pytest.raises(ScenarioError, match=override.split("=")[0].replace(".", r"\.")):
        build.make_perturbation(load("ch2-baseline", [override]))


def test_perturbations_are_recorded_in_the_metrics() -> None:
    from snake_mj.outputs.metrics import compute

    m = compute(simulate(load("ch2-baseline", ["duration_s=0.1", "perturb.delay_steps=2"]), "analytic"))
    assert m["perturb"] == {"delay_steps": 2}
    assert compute(simulate(load("ch2-baseline", ["duration_s=0.1"]), "analytic"))["perturb"] == {}


def test_perturbation_stage_alone() -> None:
    p = Perturbation(PerturbParams(delay_steps=2), seed=0)
    out = [p.actuate(np.array([float(i)])) for i in range(1, 5)]
    assert [float(x[0]) for x in out] == [0.0, 0.0, 1.0, 2.0]
    meas = Measurement(0.0, np.zeros(3), np.zeros(3), np.zeros(2), np.zeros(2), np.zeros(2), Reference(0.0))
    assert p.observe(meas) is meas  # no σ: untouched
