"""C6, C7 (book ch. 5) and C9 (ch. 6): the flatness equations, each on its own."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import loop_measurement

from controllers import Measurement, Reference
from controllers.base import Compensator
from controllers.flat import eta0_rate, flat_system, sat_F
from snake_mj import build
from snake_mj.analytic import PlanarModel
from snake_mj.analytic.constraint import constraint_terms, manifold_state
from snake_mj.api import simulate
from snake_mj.errors import ScenarioError
from snake_mj.scenarios import load


def _random(ctrl, rng):
    comp = Compensator(lam=float(rng.uniform(0, 6)), lam_dot=float(rng.uniform(0.2, 1.0)),
                       phi0=float(rng.uniform(-0.1, 0.1)), phi0_dot=float(rng.uniform(-0.2, 0.2)))
    th, thd = manifold_state(ctrl.model, ctrl.gait, float(rng.uniform(-1, 1)), float(rng.normal(scale=0.2)),
                             comp.lam, comp.lam_dot, comp.phi0, comp.phi0_dot)
    th = th + rng.normal(scale=0.05, size=th.size)  # off the VHC manifold
    thd = thd + rng.normal(scale=0.1, size=th.size)
    ref = Reference(heading=-0.4, heading_dot=0.01, heading_ddot=0.002, speed=0.05, speed_dot=0.001)
    meas = loop_measurement(1.0, th, thd, rng.normal(size=2), rng.normal(scale=0.05, size=2), np.zeros(th.size - 1),
                            ref)
    return meas, comp


def _closed_loop(ctrl, meas: Measurement, comp: Compensator):
    """Step the controller at (meas, comp); return the nominal model's response: ḧ, the head's
    θ̈_n − θ̈_ref, v̇_t, and the coupling c = −eᵀMH/eᵀMe."""
    ctrl.comp = Compensator(comp.lam, comp.lam_dot, comp.phi0, comp.phi0_dot)
    out = ctrl.step(meas)
    m: PlanarModel = ctrl.model
    Xd, Yd = m.link_velocities(meas.theta, meas.theta_dot, meas.p_dot)
    Fx, Fy, te = m.ground_friction(meas.theta, meas.theta_dot, Xd, Yd)
    th_dd, p_dd = m.accelerations(meas.theta, meas.theta_dot, Fx, Fy, te, out.tau)
    s = out.signals
    h_dd = -np.diff(th_dd) + ctrl.gait.phi(comp.lam) * comp.lam_dot**2 - ctrl.gait.dphi(comp.lam) * s["u_lam"] \
        - m.ops.b * s["u_phi0"]
    thn, thn_d = meas.theta[-1], meas.theta_dot[-1]
    u, v = np.array([np.cos(thn), np.sin(thn)]), np.array([-np.sin(thn), np.cos(thn)])
    vt_dot = thn_d * (v @ meas.p_dot) + u @ p_dd  # book eq. 1.36
    M = m.mw(meas.theta)[0]
    e = np.ones(len(meas.theta))
    c = -(e @ M @ m.ops.H) / (e @ M @ e)
    return out, h_dd, th_dd[-1] - meas.reference.heading_ddot, vt_dot, c


def test_flat_input_matrix_is_square_with_the_book_determinant(rng) -> None:
    """Eq. 5.38: g_F is (n+1)×(n+1) and det g_F = det(D M⁻¹ Dᵀ) ψ3."""
    ctrl = build.make_controller(load("ch5-flat"))
    for _ in range(5):
        meas, comp = _random(ctrl, rng)
        t = constraint_terms(ctrl.model, ctrl.gait, meas.theta, meas.theta_dot, meas.p_dot, comp.lam, comp.lam_dot,
                             comp.phi0, comp.phi0_dot)
        f, g = flat_system(t, ctrl.model.ops, t.f2, meas, comp, ctrl.params.Kv)
        n = ctrl.model.n
        assert g.shape == (n + 1, n + 1) and f.shape == (n + 1,)
        A = -np.diff(-np.diff(np.linalg.inv(t.M), axis=0), axis=1)
        assert np.linalg.det(g) == pytest.approx(np.linalg.det(A) * t.psi3, rel=1e-9)


@pytest.mark.parametrize("kernels", ["numpy", "numba"])
def test_c6_closed_loop_is_the_linear_system_of_5_41(kernels: str, rng) -> None:
    """On the exact nominal model: F̈_t + K_a1 Ḟ_t + K_a2 F_t = 0 and Ḟ_{n+1} + K_{n+1} F_{n+1} = 0
    exactly, and the head row F̈_n + K_n1 Ḟ_n + K_n2 F_n = c F̈_t (the book's g_F drops the
    head's coupling to ḧ, which vanishes on the VHC manifold)."""
    ctrl = build.make_controller(load("ch5-flat", [f"kernels={kernels}"]))
    p = ctrl.params
    for _ in range(5):
        meas, comp = _random(ctrl, rng)
        out, h_dd, thn_dd, vt_dot, c = _closed_loop(ctrl, meas, comp)
        t = constraint_terms(ctrl.model, ctrl.gait, meas.theta, meas.theta_dot, meas.p_dot, comp.lam, comp.lam_dot,
                             comp.phi0, comp.phi0_dot)
        np.testing.assert_allclose(h_dd + p.Ka1 * t.h_dot + p.Ka2 * t.h, 0.0, atol=1e-7)
        Fn = meas.theta[-1] - meas.reference.heading
        dFn = meas.theta_dot[-1] - meas.reference.heading_dot
        assert thn_dd + p.Kn1 * dFn + p.Kn2 * Fn == pytest.approx(c @ h_dd, abs=1e-7)
        Fv = p.Kv * (t.vt - meas.reference.speed) + comp.lam_dot
        dFv = p.Kv * (vt_dot - meas.reference.speed_dot) + out.signals["u_lam"]
        assert dFv + p.Kn_plus_1 * Fv == pytest.approx(0.0, abs=1e-8)


def test_c6_closed_loop_along_a_run() -> None:
    """The same identity at the states a closed-loop run visits (ch5-flat: plant = nominal model):
    ḧ = −K_a1 ḣ − K_a2 h at every logged sample, and h(t) is that linear system's solution."""
    res = simulate(load("ch5-flat", ["duration_s=2"]), "analytic")
    ts = res.timeseries
    ctrl = build.make_controller(load("ch5-flat"))
    ref = Reference(heading=-np.pi / 4, speed=0.05)
    worst = 0.0
    for k in range(0, len(ts["t"]) - 1, 10):
        comp = Compensator(*(float(ts[x][k]) for x in ("lam", "lam_dot", "phi0", "phi0_dot")))
        meas = loop_measurement(float(ts["t"][k]), ts["theta"][k], ts["theta_dot"][k], ts["p"][k], ts["p_dot"][k],
                                ts["tau"][k], ref)
        _, h_dd, *_ = _closed_loop(ctrl, meas, comp)
        t = constraint_terms(ctrl.model, ctrl.gait, meas.theta, meas.theta_dot, meas.p_dot, comp.lam, comp.lam_dot,
                             comp.phi0, comp.phi0_dot)
        worst = max(worst, float(np.max(np.abs(h_dd + 10 * t.h_dot + 10 * t.h))))
    assert worst < 1e-6
    # so h(t) = h(0) y(t), y'' + 10 y' + 10 y = 0, y(0) = 1, y'(0) = 0 (ḣ(0) = 0: the run starts at rest),
    # up to the 1 ms sampling of τ
    s1, s2 = np.roots([1.0, 10.0, 10.0])
    k = int(np.searchsorted(ts["t"], 1.0))
    y = (s2 * np.exp(s1 * ts["t"][k]) - s1 * np.exp(s2 * ts["t"][k])) / (s2 - s1)
    np.testing.assert_allclose(ts["h"][k], y * ts["h"][0], atol=0.01 * np.linalg.norm(ts["h"][0]))


@pytest.mark.parametrize("kernels", ["numpy", "numba"])
def test_c7_filtered_outputs_follow_the_robust_law(kernels: str, rng) -> None:
    """Eq. 5.52 on the exact nominal model: Ḟ = −K_F F − η0 sat(F) (+ the head's c ḧ), F filtered."""
    ctrl = build.make_controller(load("ch5-flat-arc", [f"kernels={kernels}"]))
    p = ctrl.params
    for _ in range(4):
        meas, comp = _random(ctrl, rng)
        ctrl.reset()
        eta0 = ctrl.eta0
        out, h_dd, thn_dd, vt_dot, c = _closed_loop(ctrl, meas, comp)
        t = constraint_terms(ctrl.model, ctrl.gait, meas.theta, meas.theta_dot, meas.p_dot, comp.lam, comp.lam_dot,
                             comp.phi0, comp.phi0_dot)
        F = out.signals["F"]
        KF = np.concatenate([np.full(len(t.h), p.Ka2), [p.Kn2, p.Kn_plus_1]])
        want = -KF * F - eta0 * sat_F(F, p.eps_F)
        dFn = meas.theta_dot[-1] - meas.reference.heading_dot
        got = np.concatenate([h_dd + p.Ka1 * t.h_dot, [thn_dd + p.Kn1 * dFn - c @ h_dd,
                                                        p.Kv * (vt_dot - meas.reference.speed_dot)
                                                        + out.signals["u_lam"]]])
        np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-7)
        assert ctrl.eta0 == pytest.approx(eta0 + 1e-3 * eta0_rate(eta0, F, np.zeros_like(F), p.delta, p.eta_bar1,
                                                                   p.eta_bar2))


def test_eta0_law_branches() -> None:
    """Eq. 5.54: grow at η̄_i ‖F‖ while FᵀḞ > 0 or η0 ≤ 0; shrink at ½ η̄_i ‖F‖; i by ‖F‖ ≤ δ."""
    small, big = np.array([0.003, 0.004]), np.array([0.3, 0.4])
    up, down = np.ones(2), -np.ones(2)
    assert eta0_rate(1.0, small, up, 0.01, 0.1, 0.3) == pytest.approx(0.1 * 0.005)
    assert eta0_rate(1.0, small, down, 0.01, 0.1, 0.3) == pytest.approx(-0.5 * 0.1 * 0.005)
    assert eta0_rate(1.0, big, up, 0.01, 0.1, 0.3) == pytest.approx(0.3 * 0.5)
    assert eta0_rate(1.0, big, down, 0.01, 0.1, 0.3) == pytest.approx(-0.5 * 0.3 * 0.5)
    assert eta0_rate(0.0, big, down, 0.01, 0.1, 0.3) == pytest.approx(0.3 * 0.5)


def test_sat_F_is_continuous_at_eps() -> None:
    x = np.array([0.6, 0.8])  # unit vector
    np.testing.assert_allclose(sat_F(0.01 * x, 0.01), x)
    np.testing.assert_allclose(sat_F(0.0099999 * x, 0.01), x, atol=1e-5)
    np.testing.assert_allclose(sat_F(0.005 * x, 0.01), 0.5 * x)
    np.testing.assert_allclose(sat_F(3 * x, 0.01), x)


def test_c9_nominal_channel_is_its_own(rng) -> None:
    """C9's wall loads come from its own nominal parameters (Table 6.3): changing the plant's
    channel parameters changes nothing in the controller."""
    a = build.make_controller(load("ch6-channel-arc"))
    b = build.make_controller(load("ch6-channel-arc", ["channel.mu_fric=0.9", "channel.mu_tau=0.1",
                                                       "channel.modulus_pa=80000.0", "channel.poisson=0.3"]))
    for ctrl in (a, b):
        ch = ctrl.model.channel
        assert (ch.mu_tau, ch.modulus, ch.poisson, ch.mu_fric) == (0.45, 0.04e6, 0.45, 0.3)
    x = np.concatenate([rng.normal(scale=0.3, size=10) + np.pi / 2, [0.075, 0.0], rng.normal(size=10),
                        rng.normal(scale=0.05, size=2)])
    for la, lb in zip(a.model.loads(x), b.model.loads(x), strict=True):
        np.testing.assert_array_equal(la, lb)


@pytest.mark.parametrize("scenario,override", [("ch5-flat", "controller.Ka1=0"), ("ch5-flat", "controller.Kv=-1"),
                                               ("ch5-flat-arc", "controller.eps_F=0"),
                                               ("ch5-flat-arc", "controller.eta_bar2=-0.1"),
                                               ("ch6-channel-arc", "controller.nominal_poisson=0.5"),
                                               ("ch6-channel-arc", "controller.nominal_modulus_pa=0")])
def test_flat_bad_gain_names_the_key(scenario: str, override: str) -> None:
    with pytest.raises(ScenarioError, match=override.split("=")[0].replace(".", r"\.")):
        build.make_controller(load(scenario, [override]))


def test_flat_numba_and_numpy_runs_agree() -> None:
    for s in ("ch5-flat", "ch5-flat-arc"):
        a = simulate(load(s, ["duration_s=0.3", "kernels='numpy'"]), "analytic").timeseries
        b = simulate(load(s, ["duration_s=0.3", "kernels='numba'"]), "analytic").timeseries
        np.testing.assert_allclose(a["tau"], b["tau"], rtol=1e-6, atol=1e-9)
