"""C2 (SMC) and C3 (ASMC), book §2.3-2.4: each equation on its own."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import loop_measurement

from controllers import Reference
from controllers.base import Compensator
from controllers.smc import asmc_rate, switching
from snake_mj import build
from snake_mj.analytic import PlanarModel
from snake_mj.analytic.constraint import manifold_state
from snake_mj.api import simulate
from snake_mj.errors import ScenarioError
from snake_mj.params import GroundFriction, RobotParams
from snake_mj.scenarios import load


def _on_manifold(ctrl, rng):
    """A measurement on the VHC manifold (h = 0, ḣ = 0) of the controller's compensator state."""
    comp = Compensator(lam=float(rng.uniform(0, 6)), lam_dot=float(rng.uniform(0.2, 1.0)),
                       phi0=float(rng.uniform(-0.1, 0.1)), phi0_dot=float(rng.uniform(-0.2, 0.2)))
    ctrl.comp = comp
    theta_n, theta_n_dot = float(rng.uniform(-1, 1)), float(rng.normal(scale=0.2))
    theta, theta_dot = manifold_state(ctrl.model, ctrl.gait, theta_n, theta_n_dot, comp.lam, comp.lam_dot,
                                      comp.phi0, comp.phi0_dot)
    ref = Reference(heading=-0.4, heading_dot=0.01, heading_ddot=0.002, speed=0.05, speed_dot=0.001)
    meas = loop_measurement(1.0, theta, theta_dot, rng.normal(size=2), rng.normal(scale=0.05, size=2),
                       np.zeros(len(theta) - 1), ref)
    return meas, Compensator(comp.lam, comp.lam_dot, comp.phi0, comp.phi0_dot)


def _sigma_dot(ctrl, meas, comp0, out):
    """σ̇ on the nominal model itself (eq. 1.8 accelerations under the controller's τ)."""
    m: PlanarModel = ctrl.model
    p, ref = ctrl.params, meas.reference
    Xd, Yd = m.link_velocities(meas.theta, meas.theta_dot, meas.p_dot)
    Fx, Fy, te = m.ground_friction(meas.theta, meas.theta_dot, Xd, Yd)
    th_dd, p_dd = m.accelerations(meas.theta, meas.theta_dot, Fx, Fy, te, out.tau)
    thn, thn_d = meas.theta[-1], meas.theta_dot[-1]
    u, v = np.array([np.cos(thn), np.sin(thn)]), np.array([-np.sin(thn), np.cos(thn)])
    vt_dot = thn_d * (v @ meas.p_dot) + u @ p_dd  # book eq. 1.36
    u_lam, u_phi0 = out.signals["u_lam"], out.signals["u_phi0"]
    s1 = th_dd[-1] - ref.heading_ddot + p.Kn * (thn_d - ref.heading_dot)
    s2 = u_lam + p.Kv * (vt_dot - ref.speed_dot)
    # ḧ = D θ̈ − Φ'' λ̇² − Φ' u_λ − b u_φ0 (eq. 1.29 twice differentiated)
    h_dd = (-np.diff(th_dd) + ctrl.gait.phi(comp0.lam) * comp0.lam_dot**2 - ctrl.gait.dphi(comp0.lam) * u_lam
            - m.ops.b * u_phi0)
    return np.array([s1, s2]), h_dd


@pytest.mark.parametrize("kernels", ["numpy", "numba"])
@pytest.mark.parametrize("boundary", [0.0, 50.0])
def test_sliding_dynamics_on_the_exact_nominal_model(kernels: str, boundary: float, rng) -> None:
    """Book eq. 2.15: with the plant equal to the nominal model, σ̇ = −η sign(σ) (or −η σ/φ_b
    inside a boundary layer φ_b), and the body-shape law keeps ḧ = 0 on the manifold (1.31)."""
    sc = load("ch2-smc", [f"kernels={kernels}", f"controller.boundary_layer={boundary}"])
    ctrl = build.make_controller(sc)
    for _ in range(5):
        meas, comp0 = _on_manifold(ctrl, rng)
        out = ctrl.step(meas)
        sdot, h_dd = _sigma_dot(ctrl, meas, comp0, out)
        sigma, eta = out.signals["sigma"], ctrl.params.eta
        np.testing.assert_allclose(sdot, -eta * switching(sigma, boundary), rtol=1e-8, atol=1e-8)
        np.testing.assert_allclose(h_dd, 0.0, atol=1e-8)
        if boundary:
            assert np.all(np.abs(sigma) < boundary)  # inside the layer: σ̇ = −η σ/φ_b, continuous


def test_boundary_layer_is_continuous_and_saturates() -> None:
    s = np.array([-2.0, -0.5, 0.0, 0.5, 2.0])
    assert np.array_equal(switching(s, 1.0), [-1.0, -0.5, 0.0, 0.5, 1.0])
    assert np.array_equal(switching(s, 0.0), [-1.0, -1.0, 0.0, 1.0, 1.0])


def test_asmc_gain_law_branches() -> None:
    """Book eq. 2.34: η̇ = η̄‖σ‖ sign(‖σ‖ − 4ηTe) above μ, η̇ = μ at or below it."""
    mu, eta_bar, dt = 1.5, 0.5, 1e-3
    eta = 3.0  # ε_η = 4 η Te = 0.012
    assert asmc_rate(eta, 0.5, mu, eta_bar, dt) == pytest.approx(eta_bar * 0.5)  # ‖σ‖ > ε_η: grows
    assert asmc_rate(eta, 0.005, mu, eta_bar, dt) == pytest.approx(-eta_bar * 0.005)  # ‖σ‖ < ε_η: shrinks
    assert asmc_rate(mu, 0.5, mu, eta_bar, dt) == mu  # at the bound
    assert asmc_rate(0.2, 0.0, mu, eta_bar, dt) == mu  # below it


def test_asmc_gain_stays_above_its_lower_bound_in_a_run() -> None:
    """η(t) ≥ μ − η̄ max‖σ‖ Te: the lower branch pushes η back up (Plestan et al.)."""
    res = simulate(load("ch2-asmc", ["duration_s=3"]), "analytic")
    assert res.status == "completed"
    eta, sigma = res.timeseries["eta"][:-1], np.linalg.norm(res.timeseries["sigma"][:-1], axis=1)
    assert eta[0] == 1.5
    assert eta.min() >= 1.5 - 0.5 * sigma.max() * 1e-3 - 1e-12
    assert eta.max() > 1.5  # it adapts


@pytest.mark.parametrize("key,value", [("eta", -1.0), ("boundary_layer", -0.1)])
def test_smc_bad_gain_names_the_key(key: str, value: float) -> None:
    with pytest.raises(ScenarioError, match=f"controller.{key}"):
        build.make_controller(load("ch2-smc", [f"controller.{key}={value}"]))


@pytest.mark.parametrize("key,value", [("mu", 0.0), ("eta_bar", -1.0), ("eta0", -2.0)])
def test_asmc_bad_gain_names_the_key(key: str, value: float) -> None:
    with pytest.raises(ScenarioError, match=f"controller.{key}"):
        build.make_controller(load("ch2-asmc", [f"controller.{key}={value}"]))


def test_asmc_has_no_fixed_eta_key() -> None:
    with pytest.raises(ScenarioError, match="controller.eta: unknown key"):
        load("ch2-asmc", ["controller.eta=3"])


def test_switching_gain_metrics() -> None:
    from snake_mj.outputs.metrics import compute

    m = compute(simulate(load("ch2-smc", ["duration_s=0.5"]), "analytic"))
    assert m["final_eta"] == 12.0 and m["max_eta"] == 12.0


def test_nominal_model_is_the_controllers_own() -> None:
    ctrl = build.make_controller(load("ch2-smc"))
    assert ctrl.model.friction == GroundFriction(ct=1.0, cn=4.0) and ctrl.model.robot == RobotParams()
