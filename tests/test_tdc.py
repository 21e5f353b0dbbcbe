"""C4 (TDC, book ch. 3) and C5 (ARTDC, book ch. 4): each equation on its own.

The TDE identities are checked on a plant the controller does not know (the planar model with
its own viscous friction; the controller has no friction model at all): when the state is the
same in two consecutive periods, the TDE errors obey ξ(t) = (I − M_h⁻¹ M̄_h) ξ(t−γ) (eq. 3.10 and
condition 3.9) and ε_σ(t) = (I − g_σ ḡ1) ε_σ(t−γ) + c (ḧ(t) − ḧ(t−γ)) (eq. 3.20 and condition
3.22; c = [−eᵀMH/eᵀMe; 0] couples the body shape into the head angle).
"""

from __future__ import annotations

import warnings

import numba
import numpy as np
import pytest
from conftest import loop_measurement

from controllers import Measurement, Reference
from controllers._linalg import extreme_eigenvalues, norm2x2
from controllers._tdc_kernel import outer_law, tdc_core
from controllers.base import Compensator, ControllerWarning, ReferenceVector
from controllers.tdc import BOOK_G1, dual_rate, lyapunov_residual, sat, tde_margin
from snake_mj import build
from snake_mj.analytic import PlanarModel
from snake_mj.analytic.constraint import constraint_terms, manifold_state
from snake_mj.api import simulate
from snake_mj.errors import ScenarioError
from snake_mj.params import GroundFriction
from snake_mj.scenarios import load

DT = 1e-3


def _plant(ctrl) -> PlanarModel:
    """The true plant: the controller's robot with friction it does not know (c_t = 0.3, c_n = 2.1)."""
    return PlanarModel(ctrl.model.robot, GroundFriction(ct=0.3, cn=2.1))


def _response(plant: PlanarModel, ctrl, meas: Measurement, comp: Compensator, tau, u):
    """ḧ and σ̇ of the true plant at the measured state under τ with compensator inputs u (eq. 1.29)."""
    Xd, Yd = plant.link_velocities(meas.theta, meas.theta_dot, meas.p_dot)
    Fx, Fy, te = plant.ground_friction(meas.theta, meas.theta_dot, Xd, Yd)
    th_dd, p_dd = plant.accelerations(meas.theta, meas.theta_dot, Fx, Fy, te, tau)
    g, b, p, ref = ctrl.gait, plant.ops.b, ctrl.params, meas.reference
    h_dd = -np.diff(th_dd) + g.phi(comp.lam) * comp.lam_dot**2 - g.dphi(comp.lam) * u[0] - b * u[1]
    thn, thn_d = meas.theta[-1], meas.theta_dot[-1]
    ut, vn = np.array([np.cos(thn), np.sin(thn)]), np.array([-np.sin(thn), np.cos(thn)])
    vt_dot = thn_d * (vn @ meas.p_dot) + ut @ p_dd  # book eq. 1.36
    s_dot = np.array([th_dd[-1] - ref.heading_ddot + p.Kn * (thn_d - ref.heading_dot),
                      u[0] + p.Kv * (vt_dot - ref.speed_dot)])
    return h_dd, s_dot


def _state(ctrl, rng, on_manifold: bool):
    comp = Compensator(lam=float(rng.uniform(0, 6)), lam_dot=float(rng.uniform(0.2, 1.0)),
                       phi0=float(rng.uniform(-0.1, 0.1)), phi0_dot=float(rng.uniform(-0.2, 0.2)))
    theta, theta_dot = manifold_state(ctrl.model, ctrl.gait, float(rng.uniform(-1, 1)), float(rng.normal(scale=0.2)),
                                      comp.lam, comp.lam_dot, comp.phi0, comp.phi0_dot)
    if not on_manifold:
        theta = theta + rng.normal(scale=0.05, size=theta.size)
        theta_dot = theta_dot + rng.normal(scale=0.1, size=theta.size)
    ref = Reference(heading=-0.4, heading_dot=0.01, heading_ddot=0.002, speed=0.05, speed_dot=0.001)
    return theta, theta_dot, comp, ref


def _one_tde_period(ctrl, rng, on_manifold: bool):
    """A previous period at the same state (inputs u_p, applied torque τ_p), then one step."""
    plant = _plant(ctrl)
    theta, theta_dot, comp, ref = _state(ctrl, rng, on_manifold)
    n = theta.size
    p_dot = rng.normal(scale=0.05, size=2)
    meas = loop_measurement(1.0, theta, theta_dot, rng.normal(size=2), p_dot, rng.normal(scale=0.05, size=n - 1), ref)
    u_p = rng.normal(scale=0.5, size=2)
    hdd_p, sdot_p = _response(plant, ctrl, meas, comp, meas.tau_applied, u_p)
    terms = constraint_terms(ctrl.model, ctrl.gait, theta, theta_dot, p_dot, comp.lam, comp.lam_dot, comp.phi0,
                             comp.phi0_dot, loads=(np.zeros(n), np.zeros(n), np.zeros(n)))
    sigma = np.array([theta_dot[-1] - ref.heading_dot + ctrl.params.Kn * (theta[-1] - ref.heading),
                      comp.lam_dot + ctrl.params.Kv * (terms.vt - ref.speed)])
    w_p = -(terms.ddPhi * comp.lam_dot**2 + terms.dPhi * u_p[0] + ctrl.model.ops.b * u_p[1])
    A = np.linalg.solve(terms.M, np.eye(n))
    A = -np.diff(-np.diff(A, axis=0), axis=1)  # D M⁻¹ Dᵀ
    ctrl.reset()
    ctrl.comp = Compensator(comp.lam, comp.lam_dot, comp.phi0, comp.phi0_dot)
    ctrl.history(u_prev=u_p, fphi_prev=np.linalg.solve(A, w_p), hdot_prev=terms.h_dot - DT * hdd_p,
                 sigma_prev=sigma - DT * sdot_p,
                 v_prev=ctrl.params.KP * terms.h + ctrl.params.KD * terms.h_dot,  # C4's desired −ḧ of that period
                 r_prev=ctrl.params.K * sigma)
    out = ctrl.step(meas)
    u = np.array([out.signals["u_lam"], out.signals["u_phi0"]])
    hdd, sdot = _response(plant, ctrl, meas, comp, out.tau, u)
    return dict(terms=terms, A=A, hdd_p=hdd_p, sdot_p=sdot_p, hdd=hdd, sdot=sdot, sigma=sigma, out=out, comp=comp)


@pytest.mark.parametrize("kernels", ["numpy", "numba"])
@pytest.mark.parametrize("on_manifold", [True, False])
def test_tdc_error_recursion_on_an_unknown_plant(kernels: str, on_manifold: bool, rng) -> None:
    """Eqs. 3.10 and 3.20 with their one-period delay: τ(t−γ) is the applied torque of the
    Measurement, ḧ(t−γ), σ̇(t−γ) backward differences; the TDE errors contract by I − M_h⁻¹M̄_h
    (condition 3.9) and I − g_σ ḡ1 (condition 3.22)."""
    ctrl = build.make_controller(load("ch3-tdc", [f"kernels={kernels}"]))
    p = ctrl.params
    for _ in range(4):
        r = _one_tde_period(ctrl, rng, on_manifold)
        t, A = r["terms"], r["A"]
        v = p.KP * t.h + p.KD * t.h_dot
        xi_p, xi = r["hdd_p"] + v, r["hdd"] + v
        np.testing.assert_allclose(xi, (np.eye(len(xi)) - A @ ctrl.Mbar) @ xi_p, rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(r["out"].signals["xi"], xi_p, rtol=1e-6, atol=1e-6)  # logged: last period's
        eM = np.ones(len(xi) + 1) @ t.M
        c = np.array([-(eM @ ctrl.model.ops.H) / (eM @ np.ones(len(xi) + 1)), np.zeros(len(xi))])
        eps_p, eps = r["sdot_p"] + p.K * r["sigma"], r["sdot"] + p.K * r["sigma"]
        np.testing.assert_allclose(eps, (np.eye(2) - t.g_sigma @ ctrl.g1) @ eps_p + c @ (r["hdd"] - r["hdd_p"]),
                                   rtol=1e-7, atol=1e-8)
        assert r["out"].signals["tde_margin_h"] == pytest.approx(1 - np.linalg.norm(np.eye(len(xi)) - A @ ctrl.Mbar, 2))
        assert r["out"].signals["tde_margin_sigma"] == pytest.approx(tde_margin(t.g_sigma, np.array(BOOK_G1)))


def test_exact_inertia_cancels_the_tde_error() -> None:
    """M̄_h = M_h at the state makes (3.9)'s norm 0: the body shape follows ḧ = −K_P h − K_D ḣ exactly
    on the unknown plant (the time-delay estimate of friction and Coriolis terms is exact at a
    repeated state)."""
    ctrl = build.make_controller(load("ch3-tdc"))
    theta = _state(ctrl, np.random.default_rng(7), False)[0]  # the state _one_tde_period will draw
    A = -np.diff(-np.diff(np.linalg.inv(ctrl.model.mw(theta)[0]), axis=0), axis=1)
    Mh = np.linalg.inv(A)
    ctrl = build.make_controller(load("ch3-tdc", [f"controller.Mbar={(0.5 * (Mh + Mh.T)).tolist()}"]))
    r = _one_tde_period(ctrl, np.random.default_rng(7), False)
    t = r["terms"]
    assert r["out"].signals["tde_margin_h"] == pytest.approx(1.0, abs=1e-9)
    xi = r["hdd"] + ctrl.params.KP * t.h + ctrl.params.KD * t.h_dot
    assert np.linalg.norm(xi) < 1e-8 * np.linalg.norm(r["hdd_p"] + ctrl.params.KP * t.h + ctrl.params.KD * t.h_dot)


@pytest.fixture(scope="module")
def jitted():
    """A compiled caller of outer_law (which resolves to _outer_law_fast), made once for the
    module: its compile costs seconds, and the margin forms share the argument types."""
    return numba.njit(lambda *a: outer_law(*a))


@pytest.mark.parametrize("margin", [0, 1, 2])
def test_outer_law_is_eq_3_10_and_both_margin_forms_are_the_spectral_norm(margin: int, rng) -> None:
    """The numpy reference against eq. 3.10 written out with explicit inverses, M_h⁻¹ = D M⁻¹ Dᵀ:
    f_φ = M_h w, τ = τ(t−γ) + f_φ(t−γ) − M̄ ḧ(t−γ) − f_φ − M̄ v; both margin forms are
    1 − ‖I − M_h⁻¹ M̄_h‖₂. (The compiled path, _outer_law_fast, is checked against it below.)"""
    n = 10
    X = rng.normal(size=(n, n))
    M = X @ X.T + n * np.eye(n)
    Mbar = 7e-4 * np.eye(n - 1) if margin == 1 else np.diag(rng.uniform(1e-4, 1e-3, n - 1))
    w, h_dot, hdd_prev, tau_prev, fphi_prev, v = (rng.normal(size=n - 1) for _ in range(6))
    tau, fphi, m = outer_law(M, w, h_dot, hdd_prev, tau_prev, fphi_prev, Mbar, v, margin)
    A = -np.diff(-np.diff(np.linalg.inv(M), axis=0), axis=1)
    np.testing.assert_allclose(fphi, np.linalg.inv(A) @ w, rtol=1e-10)
    np.testing.assert_allclose(tau, tau_prev + fphi_prev - Mbar @ hdd_prev - fphi - Mbar @ v, rtol=1e-10)
    if margin:
        assert m == pytest.approx(1 - np.linalg.norm(np.eye(n - 1) - A @ Mbar, 2), rel=1e-10)
    else:
        assert np.isnan(m)


@pytest.mark.parametrize("margin", [0, 1, 2])
def test_compiled_outer_law_matches_numpy(margin: int, rng, jitted) -> None:
    """Book eq. 3.10 and condition (3.9) as tdc_kernel runs them (Cholesky solves, extreme
    eigenvalues by Sturm bisection: _outer_law_fast, what compiled callers of outer_law get) against the
    numpy reference (LAPACK solves and eigenvalues): 1e-9 relative, on random M and states."""
    call = jitted  # a compiled caller: resolves to the compiled outer law
    for _ in range(20):
        n = 10
        X = rng.normal(size=(n, n))
        M = X @ X.T + n * np.eye(n)
        Mbar = 5e-4 * np.eye(n - 1) if margin < 2 else np.diag(rng.uniform(1e-4, 1e-3, n - 1))
        args = [M] + [rng.normal(size=n - 1) for _ in range(5)] + [Mbar, rng.normal(size=n - 1), margin]
        for want, got in zip(outer_law(*args), call(*args), strict=True):
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12, equal_nan=True)


@pytest.fixture(scope="module")
def cores():
    """(tdc_core's own text compiled: its array expressions with numba's temporaries, as
    tdc_kernel ran it before the scratch-array form; a compiled caller of tdc_core, which
    resolves to that form, _tdc_core_fast), made once for the module: each compile costs seconds."""
    return numba.njit(tdc_core), numba.njit(lambda *a: tdc_core(*a))


def _bits(x) -> bytes:
    return np.asarray(x, dtype=float).tobytes()


@pytest.mark.parametrize("scenario", ["ch3-tdc", "ch4-artdc", "ch4-artdc:robot.n=2"])
def test_compiled_core_is_tdc_cores_text_compiled_bit_for_bit(scenario: str, rng, cores) -> None:
    """The C4/C5 step that compiled callers get (_tdc_core_fast: its temporaries in one scratch
    array, the outer law by _outer_law_into) against tdc_core's text compiled as written (eqs.
    3.10, 3.20, 4.12, 4.21, 4.13, 4.22): every output and the advanced history the same bits,
    over 30 periods from the first, on and off the constraint manifold, in all three margin modes
    of (3.9), each period's torque the next one's applied torque; C5 also on a 2-link robot, whose
    one joint leaves σ's two products no room in the joints' scratch."""
    written, fast = cores
    name, *overrides = scenario.split(":")
    ctrl = build.make_controller(load(name, overrides))
    n = ctrl.model.robot.n
    hist_w, hist_f = ctrl._history.copy(), ctrl._history.copy()
    tau_applied, loads = np.zeros(n - 1), (np.zeros(n), np.zeros(n), np.zeros(n))
    for k in range(30):
        theta, theta_dot, comp, ref = _state(ctrl, rng, on_manifold=k % 2 == 0)
        p_dot = rng.normal(scale=0.05, size=2)
        t = constraint_terms(ctrl.model, ctrl.gait, theta, theta_dot, p_dot, comp.lam, comp.lam_dot, comp.phi0,
                             comp.phi0_dot, loads=loads)
        args = (t.M, np.array(t.h), np.array(t.h_dot), t.dPhi, t.ddPhi, ctrl._b, t.vt, t.psi2, t.psi3,
                float(theta[-1]), float(theta_dot[-1]), comp.lam_dot, ReferenceVector().fill(ref), ctrl._prm,
                ctrl.Mbar, ctrl.g1)
        tail = (tau_applied, k == 0, ctrl.robust, k % 3, ctrl.ctx.control_dt)
        got_w, got_f = written(*args, hist_w, *tail), fast(*args, hist_f, *tail)
        assert [_bits(x) for x in got_f] == [_bits(x) for x in got_w], f"period {k}"
        assert _bits(hist_f) == _bits(hist_w), f"period {k}: the history"
        assert np.all(np.isfinite(got_f[0]))
        tau_applied = got_f[0].copy()


def test_extreme_eigenvalues_by_bisection(rng) -> None:
    """The smallest and largest eigenvalue of symmetric matrices (indefinite, positive definite,
    clustered, diagonal, 1×1) within 1e-12 of numpy's eigvalsh, relative to the largest |λ|."""
    ext = numba.njit(extreme_eigenvalues)
    for trial in range(200):
        n = int(rng.integers(1, 25))
        X = rng.normal(size=(n, n)) * 10.0 ** rng.uniform(-3, 3)
        Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
        S = [X + X.T, X @ X.T, Q @ np.diag(np.round(rng.normal(size=n), 1)) @ Q.T, np.diag(rng.normal(size=n))][
            trial % 4
        ]
        ev = np.linalg.eigvalsh(S)
        lo, hi = ext(S)
        scale = max(float(np.max(np.abs(ev))), 1e-300)
        assert abs(lo - ev[0]) <= 1e-12 * scale and abs(hi - ev[-1]) <= 1e-12 * scale


def test_closed_form_2x2_norm(rng) -> None:
    for _ in range(20):
        E = rng.normal(size=(2, 2))
        assert norm2x2(*E.ravel()) == pytest.approx(np.linalg.norm(E, 2), rel=1e-12)


def test_book_tde_margins_over_a_gait_cycle() -> None:
    """An implementation independent of the controller's: with the neck offset the norms of (3.9) and (3.22)
    reach about 0.999 and 0.71 over a gait cycle on the VHC manifold, i.e. margins 0.001 and 0.29."""
    ctrl = build.make_controller(load("ch3-tdc"))
    n = ctrl.model.n
    mh, ms = [], []
    for lam in np.linspace(0, 2 * np.pi, 73):
        th, thd = manifold_state(ctrl.model, ctrl.gait, -0.7, 0.0, lam, 0.5, 0.0, 0.0)
        t = constraint_terms(ctrl.model, ctrl.gait, th, thd, np.zeros(2), lam, 0.5, 0.0, 0.0,
                             loads=(np.zeros(n), np.zeros(n), np.zeros(n)))
        mh.append(outer_law(t.M, np.zeros(n - 1), t.h_dot, t.h, t.h, t.h, ctrl.Mbar, t.h, 2)[2])
        ms.append(tde_margin(t.g_sigma, ctrl.g1))
    assert 0 < min(mh) < 0.002
    assert min(ms) == pytest.approx(0.29, abs=0.01)


def test_offset_all_gets_a_scaled_inverse_and_book_g1_warns() -> None:
    """With offset = "all" the book's ḡ1 violates (3.22); the automatic ḡ1 = κ g_σ⁻¹ at the
    straight posture has margin κ there (I − g_σ κ g_σ⁻¹ = (1 − κ) I)."""
    ctrl = build.make_controller(load("ch3-tdc", ["robot.offset='all'", "controller.g1_scale=0.5"]))
    n = ctrl.model.n
    t = constraint_terms(ctrl.model, ctrl.gait, np.zeros(n), np.zeros(n), np.zeros(2), 0.0, 0.0, 0.0, 0.0,
                         loads=(np.zeros(n), np.zeros(n), np.zeros(n)))
    assert tde_margin(t.g_sigma, ctrl.g1) == pytest.approx(0.5)
    with pytest.warns(ControllerWarning, match="controller.g1"):
        build.make_controller(load("ch3-tdc", ["robot.offset='all'", f"controller.g1={[list(r) for r in BOOK_G1]}"]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the book's ḡ1 with the neck offset is fine
        build.make_controller(load("ch3-tdc", [f"controller.g1={[list(r) for r in BOOK_G1]}"]))


@pytest.mark.parametrize("override", ["controller.Mbar=-1e-4", "controller.Mbar=[[1e-3, 2e-3], [2e-3, 1e-3]]",
                                      "controller.Mbar=[1e-3, 1e-3]", "controller.Mbar=[[1e-3, 0], [1e-3, 1e-3]]",
                                      "controller.K=0", "controller.KP=-1", "controller.g1=[1, 2]",
                                      "controller.g1_scale=1.5", "controller.KP=[1, 2]"])
def test_tdc_bad_setting_names_the_key(override: str) -> None:
    key = override.split("=")[0]
    with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
        build.make_controller(load("ch3-tdc", [override]))


def test_mbar_forms() -> None:
    a = build.make_controller(load("ch3-tdc")).Mbar
    b = build.make_controller(load("ch3-tdc", [f"controller.Mbar={[5e-4] * 9}"])).Mbar
    np.testing.assert_array_equal(a, 5e-4 * np.eye(9))
    np.testing.assert_array_equal(a, b)


# ----------------------------------------------------------------------------- C5
def test_gamma_solves_the_lyapunov_equation() -> None:
    """Book eq. 4.9: Γ = [[5.05 I, 0.25 I], [0.25 I, 0.255 I]] gives Λ = −(K̄ᵀΓ + ΓK̄) = diag(5, 4.6) > 0
    for K_P = K_D = 10."""
    np.testing.assert_allclose(lyapunov_residual(10, 10, 5.05, 0.25, 0.255), np.diag([5.0, 4.6]), atol=1e-12)


def test_bad_gamma_names_the_key() -> None:
    with pytest.raises(ScenarioError, match="controller.Gamma11"):
        build.make_controller(load("ch4-artdc", ["controller.Gamma22=0.01"]))


def test_sat_branches() -> None:
    """sat(x) = x/‖x‖ outside the boundary δ, x/δ inside (eqs. 4.12, 4.21): continuous at ‖x‖ = δ."""
    x = np.array([3.0, 4.0])
    np.testing.assert_allclose(sat(x, 1.0), [0.6, 0.8])
    np.testing.assert_allclose(sat(x * 1e-3, 0.01), [0.3, 0.4])
    np.testing.assert_allclose(sat(x / 5 * 0.01, 0.01), sat(x / 5 * 0.0100001, 0.01), atol=1e-5)


def test_dual_rate_law_branches() -> None:
    """Book eqs. 4.13, 4.22: grow at η_i‖x‖ while xᵀẋ > 0 or η ≤ 0, shrink at η_i‖x‖ when η > 0 and
    xᵀẋ ≤ 0; rate η_1 inside ‖x‖ ≤ δ, η_2 outside."""
    small, big = np.array([0.003, 0.004]), np.array([0.3, 0.4])
    out, into = np.array([1.0, 1.0]), np.array([-1.0, -1.0])
    assert dual_rate(1.0, small, out, 0.01, 1.0, 5.0) == pytest.approx(0.005)
    assert dual_rate(1.0, small, into, 0.01, 1.0, 5.0) == pytest.approx(-0.005)
    assert dual_rate(1.0, big, out, 0.01, 1.0, 5.0) == pytest.approx(2.5)
    assert dual_rate(1.0, big, into, 0.01, 1.0, 5.0) == pytest.approx(-2.5)
    assert dual_rate(0.0, big, into, 0.01, 1.0, 5.0) == pytest.approx(2.5)  # η ≤ 0: grow back
    assert dual_rate(-0.1, small, np.zeros(2), 0.01, 1.0, 5.0) == pytest.approx(0.005)
    assert dual_rate(1.0, big, np.array([0.4, -0.3]), 0.01, 1.0, 5.0) == pytest.approx(-2.5)  # xᵀẋ = 0


@pytest.mark.parametrize("kernels", ["numpy", "numba"])
def test_artdc_robust_terms_in_the_recursion(kernels: str, rng) -> None:
    """Eqs. 4.12 and 4.21: the robust terms η_h sat(s) and η_σ sat(σ) join the desired error
    dynamics; the TDE errors contract as in C4 with v = K_P h + K_D ḣ + η_h sat(s)."""
    ctrl = build.make_controller(load("ch4-artdc", [f"kernels={kernels}", "controller.eta_h0=3.0"]))
    p = ctrl.params
    for _ in range(3):
        r = _one_tde_period(ctrl, rng, False)
        t, A = r["terms"], r["A"]
        s = p.Gamma12 * t.h + p.Gamma22 * t.h_dot
        np.testing.assert_allclose(r["out"].signals["s"], s, rtol=1e-12)
        v = p.KP * t.h + p.KD * t.h_dot + 3.0 * sat(s, p.delta_h)
        np.testing.assert_allclose(r["hdd"] + v, (np.eye(len(s)) - A @ ctrl.Mbar) @ (r["hdd_p"] + v), rtol=1e-7,
                                   atol=1e-9)
        # η_σ advanced by one explicit Euler step of the dual-rate law (4.22), ẋ = σ̇(t−γ)
        assert ctrl.eta_sigma == pytest.approx(p.eta_sigma0 + DT * dual_rate(p.eta_sigma0, r["sigma"], r["sdot_p"],
                                                                              p.delta_sigma, p.eta_sigma1,
                                                                              p.eta_sigma2))


def test_artdc_run_reports_gains_and_margins() -> None:
    from snake_mj.outputs.metrics import compute

    res = simulate(load("ch4-artdc", ["duration_s=2"]), "analytic")
    m = compute(res)
    assert res.status == "completed"
    assert m["max_eta_h"] >= 1.0 and m["max_eta_sigma"] >= m["final_eta_sigma"]
    assert 0 < m["min_tde_margin_h"] < 0.01 and 0.2 < m["min_tde_margin_sigma"] < 0.7
    assert m["rms_xi"] > 0 and m["rms_eps_sigma"] > 0
    ts = res.timeseries
    assert ts["eta_h"][0] == 1.0 and ts["eta_sigma"][0] == 2.0


def test_tdc_numba_and_numpy_runs_agree() -> None:
    a = simulate(load("ch3-tdc", ["duration_s=0.5", "kernels='numpy'"]), "analytic").timeseries
    b = simulate(load("ch3-tdc", ["duration_s=0.5", "kernels='numba'"]), "analytic").timeseries
    np.testing.assert_allclose(a["tau"], b["tau"], rtol=1e-6, atol=1e-9)
