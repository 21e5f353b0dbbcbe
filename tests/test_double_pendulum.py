"""The double pendulum of book §1.4.2: its model (eq. 1.22) by the power balance, the MJCF
against the model, the VHC law (eq. 1.26) by its closed-loop error dynamics, Fig. 1.3's
convergence on both engines, and the engine cross-check."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.double_pendulum import DoublePendulumParams, DoublePendulumVHCController
from snake_mj.api import simulate
from snake_mj.build import make_controller
from snake_mj.errors import ScenarioError
from snake_mj.robots.double_pendulum.model import DoublePendulumModel, PendulumParams, VHCReference
from snake_mj.robots.double_pendulum.plant import AnalyticDoublePendulumPlant
from snake_mj.scenarios import load
from snake_mj.state import BookState

RNG = np.random.default_rng(7)


class PrintedSign(DoublePendulumModel):
    """Eq. 1.22 as printed: +sin(θ1 − θ2) θ̇1² in the second row of C q̇."""

    def coriolis(self, q, qd):
        s = math.sin(q[0] - q[1])
        return self._ml2 * np.array([s * qd[1] ** 2, s * qd[0] ** 2])


def _power_residual(model: DoublePendulumModel, x: np.ndarray, tau: float, h: float = 1e-5) -> float:
    """dE/dt − τ θ̇1, dE/dt by a central difference along the model's own flow (RK4 steps of h)."""
    from snake_mj.integrate import rk4_hold

    f = lambda y: model.rhs(y, tau)  # noqa: E731
    xp, xm = rk4_hold(f, x, h), rk4_hold(f, x, -h)
    dE = (model.energy(xp[:2], xp[2:]) - model.energy(xm[:2], xm[2:])) / (2 * h)
    return dE - tau * x[2]


def test_power_balance_fixes_the_sign_of_the_coriolis_term() -> None:
    """dE/dt = τ θ̇1 (the motor's power) at random states and torques with the sign derived in
    :mod:`snake_mj.robots.double_pendulum.model`; the book's printed sign violates it."""
    good, printed = DoublePendulumModel(PendulumParams()), PrintedSign(PendulumParams())
    worst_good, worst_printed = 0.0, 0.0
    for _ in range(20):
        x = np.concatenate([RNG.uniform(-math.pi, math.pi, 2), RNG.uniform(-3, 3, 2)])
        tau = float(RNG.uniform(-20, 20))
        worst_good = max(worst_good, abs(_power_residual(good, x, tau)))
        worst_printed = max(worst_printed, abs(_power_residual(printed, x, tau)))
    assert worst_good < 1e-5
    assert worst_printed > 1.0


def test_free_swing_conserves_energy_on_the_analytic_plant() -> None:
    p = PendulumParams()
    plant = AnalyticDoublePendulumPlant(p, 1e-3)
    m = DoublePendulumModel(p)
    plant.reset(m.state(np.array([math.pi / 2, 0.0]), np.zeros(2)))
    E0 = m.energy(np.array([math.pi / 2, 0.0]), np.zeros(2))
    drift = 0.0
    for _ in range(10_000):  # 10 s of a chaotic swing
        plant.step(np.zeros(1))
        s = plant.observe()
        drift = max(drift, abs(m.energy(s.theta, s.theta_dot) - E0))
    assert drift < 1e-6 * abs(E0) + 1e-6


def test_mjcf_matches_the_model() -> None:
    """MuJoCo's mass matrix, bias force and tip positions equal eq. 1.22's at random states
    (angles from the upward vertical, θ2 absolute = shoulder + elbow)."""
    import mujoco

    from snake_mj.robots.double_pendulum.mujoco import MujocoDoublePendulumPlant

    p = PendulumParams()
    plant = MujocoDoublePendulumPlant(p)
    model = DoublePendulumModel(p)
    mm, d = plant.model, plant.data
    T = np.array([[1.0, 0.0], [-1.0, 1.0]])  # (shoulder, elbow) rates = T (θ̇1, θ̇2)
    for _ in range(10):
        q, qd = RNG.uniform(-math.pi, math.pi, 2), RNG.uniform(-3, 3, 2)
        plant.pose.write(d.qpos, BookState(q, np.zeros(2), qd, np.zeros(2)), d.qvel)
        mujoco.mj_forward(mm, d)
        M = np.zeros((2, 2))
        mujoco.mj_fullM(mm, d, M)
        # generalized forces transform with Tᵀ: M_abs = Tᵀ M_mj T, bias_abs = Tᵀ bias_mj
        np.testing.assert_allclose(T.T @ M @ T, model.mass_matrix(q), atol=1e-8)
        np.testing.assert_allclose(T.T @ d.qfrc_bias, model.coriolis(q, qd) + model.gravity(q), atol=1e-8)
        tips = np.array([d.xipos[mm.body(f"link_{i}").id][[0, 2]] for i in (1, 2)])
        np.testing.assert_allclose(tips, model.tips(q), atol=1e-12)


def test_vhc_law_gives_the_linear_error_dynamics_on_the_nominal_model() -> None:
    """Eq. 1.26 on the exact model: ë + k_d ė + k_p e = 0 at random states (to rounding)."""
    from controllers.base import ControlContext

    p = PendulumParams()
    ctrl = DoublePendulumVHCController(ControlContext(None, None, 1e-3, model=p), DoublePendulumParams(kp=5, kd=5))
    model, ref = DoublePendulumModel(p), VHCReference(0.25)
    for _ in range(50):
        q, qd = RNG.uniform(-math.pi, math.pi, 2), RNG.uniform(-3, 3, 2)
        tau, bbar, _ = ctrl.torque(q, qd, ref)
        qdd = model.acceleration(q, qd, tau)
        phi, dphi, ddphi = ref.phi(q[1])
        e, ed = q[0] - phi, qd[0] - dphi * qd[1]
        edd = qdd[0] - dphi * qdd[1] - ddphi * qd[1] ** 2
        assert abs(edd + 5 * ed + 5 * e) < 1e-9 * (1 + abs(tau))
        assert bbar > 0  # the VHC is regular (condition 1.25)


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_fig_1_3_the_vhc_error_converges_within_5_s(engine: str) -> None:
    """Book Fig. 1.3: from q(0) = [π/2, 0] the VHC error converges within about 5 s; the passive
    link settles about its stable equilibrium θ2 = π (the book, after Fig. 1.5)."""
    from snake_mj.outputs.metrics import compute

    m = compute(simulate(load("ex-double-pendulum"), engine))
    assert m["status"] == "completed"
    assert m["vhc_convergence_time_s"] is not None and m["vhc_convergence_time_s"] < 5.0
    assert m["final_abs_vhc_error_rad"] < 1e-3
    assert abs(m["mean_theta2_after_settle_rad"] - math.pi) < 0.1
    assert m["min_abs_b_bar"] > 0


def test_engines_agree_on_the_pendulum() -> None:
    """The MJCF is the analytic model (rigid bodies, no contacts, RK4 at 1 ms on both): over the
    10 s closed-loop run the joint angles agree to 1e-6 rad, the energy (up to 40 J) to 1e-6 of
    itself (measured 4e-7 rad and 1.5e-5 J; the tip masses' 1e-9 kg m² inertia in the MJCF and
    the rounding of two different RK4 codes)."""
    sc = load("ex-double-pendulum")
    a, m = simulate(sc, "analytic").timeseries, simulate(sc, "mujoco").timeseries
    assert np.max(np.abs(a["theta"] - m["theta"])) < 1e-6
    assert np.max(np.abs(a["mech_energy"] - m["mech_energy"])) < 1e-6 * np.max(np.abs(a["mech_energy"]))


@pytest.mark.parametrize("override,key", [("controller.kp=-5", "controller.kp"),
                                          ("robot.mass_kg=0", "robot.mass_kg"),
                                          ("robot.torque_limit_nm=-1", "robot.torque_limit_nm"),
                                          ("initial.theta_rad=[1.0, nan]", "initial.theta_rad")])
def test_bad_input_names_the_key(override: str, key: str) -> None:
    with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
        sc = load("ex-double-pendulum", [override])
        make_controller(sc)
        simulate(sc, "analytic", duration_s=0.01)
