"""Identities of the analytic planar model (book eq. 1.8)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_state

from snake_mj.analytic import PlanarModel, Serpenoid, body_shape_torque, constraint_terms
from snake_mj.analytic.constraint import manifold_state
from snake_mj.integrate import rk4_hold
from snake_mj.params import GroundFriction, RobotParams

BOOK = RobotParams()


def test_operator_identities() -> None:
    m = PlanarModel()
    o = m.ops
    assert np.allclose(o.D @ o.H, np.eye(9))
    assert np.allclose(o.D @ o.e, 0)
    assert np.allclose(o.N @ o.N.T, o.V)  # N Nᵀ = V (book §1.2)
    th = np.random.default_rng(1).normal(size=10)
    assert np.allclose(o.H @ (o.D @ th) + o.e * th[-1], th)  # θ = Hφ + e θ_n


def test_chain_geometry(rng) -> None:
    """Book eq. 1.3 kinematics: joints coincide and the mean of the link CMs is p."""
    for n in (2, 5, 10, 31):
        m = PlanarModel(RobotParams(n=n))
        x = random_state(rng, n)
        theta, p = x[:n], x[n : n + 2]
        X, Y = m.link_positions(theta, p)
        front = np.stack([X + m.l * np.cos(theta), Y + m.l * np.sin(theta)], 1)
        back = np.stack([X - m.l * np.cos(theta), Y - m.l * np.sin(theta)], 1)
        assert np.allclose(front[:-1], back[1:], atol=1e-14)
        assert np.allclose([X.mean(), Y.mean()], p, atol=1e-14)
        # velocities are the time derivative of the positions
        thd, pd = x[n + 2 : 2 * n + 2], x[2 * n + 2 :]
        h = 1e-6
        Xp, Yp = m.link_positions(theta + h * thd, p + h * pd)
        Xm, Ym = m.link_positions(theta - h * thd, p - h * pd)
        Xd, Yd = m.link_velocities(theta, thd, pd)
        assert np.allclose((Xp - Xm) / (2 * h), Xd, atol=1e-8)
        assert np.allclose((Yp - Ym) / (2 * h), Yd, atol=1e-8)
        # and the head-based inverse kinematics returns p, ṗ
        p2, pd2 = m.cm_from_head(theta, thd, np.array([X[-1], Y[-1]]), np.array([Xd[-1], Yd[-1]]))
        assert np.allclose(p2, p, atol=1e-14) and np.allclose(pd2, pd, atol=1e-14)


def test_mass_matrix_spd(rng) -> None:
    m = PlanarModel()
    M = m.mass_matrix(random_state(rng, 10)[:10])
    assert np.allclose(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0


def test_energy_conserved_without_friction_and_torque(rng) -> None:
    """Book eq. 1.8: with f_R = 0 and τ = 0, T is conserved and ṗ is constant (eq. 1.8)."""
    m = PlanarModel()
    x = random_state(rng, 10)
    n = m.n
    T0 = m.kinetic_energy(x[:n], x[n + 2 : 2 * n + 2], x[2 * n + 2 :])
    pd0 = x[2 * n + 2 :].copy()
    def f(y):
        return m.rhs(y, np.zeros(n - 1), coef=(0.0, 0.0))
    for _ in range(10000):  # 1 s at 1e-4 s
        x = rk4_hold(f, x, 1e-4)
    T1 = m.kinetic_energy(x[:n], x[n + 2 : 2 * n + 2], x[2 * n + 2 :])
    assert abs(T1 - T0) / T0 < 1e-9
    assert np.allclose(x[2 * n + 2 :], pd0, atol=1e-13)


def _point_power(m: PlanarModel, x: np.ndarray, coef) -> float:
    """f·v summed over contact points, each point's velocity by differentiating its position."""
    n = m.n
    theta, p, thd, pd = x[:n], x[n : n + 2], x[n + 2 : 2 * n + 2], x[2 * n + 2 :]
    offsets = [0.0] if m.contact_s is None else [-m.contact_s, m.contact_s]
    share = 1.0 / len(offsets)
    h = 1e-6
    total = 0.0
    for s in offsets:
        def pos(dt, s=s):
            X, Y = m.link_positions(theta + dt * thd, p + dt * pd)
            th = theta + dt * thd
            return X + s * np.cos(th), Y + s * np.sin(th)
        (xp, yp), (xm, ym) = pos(h), pos(-h)
        vx, vy = (xp - xm) / (2 * h), (yp - ym) / (2 * h)
        c, sn = np.cos(theta), np.sin(theta)
        ft, fn = m.link_frame_force(vx * c + vy * sn, -vx * sn + vy * c, coef, share)
        total += float((ft * c - fn * sn) @ vx + (ft * sn + fn * c) @ vy)
    return total


@pytest.mark.parametrize(
    "law,coef,contact_s",
    [("viscous", (0.5, 3.0), None), ("coulomb", (0.1, 0.6), None),
     ("viscous", (0.5, 3.0), 0.05), ("coulomb", (0.1, 0.6), 0.06)],
)
def test_power_balance(rng, law, coef, contact_s) -> None:
    """dT/dt = f·v + τ·Dθ̇ (book eq. 1.8) for random states, both laws, CM and point contacts."""
    m = PlanarModel(BOOK, GroundFriction(law=law, eps_v=1e-2), contact_s=contact_s)
    n = m.n
    def T(y):
        return m.kinetic_energy(y[:n], y[n + 2 : 2 * n + 2], y[2 * n + 2 :])
    for _ in range(20):
        x = random_state(rng, n)
        tau = rng.normal(scale=3.0, size=n - 1)
        xd = m.rhs(x, tau, coef)
        h = 1e-5
        dT = (T(x + h * xd) - T(x - h * xd)) / (2 * h)
        phi_dot = -np.diff(x[n + 2 : 2 * n + 2])
        fv = _point_power(m, x, coef)
        rhs = fv + tau @ phi_dot
        assert abs(dT - rhs) <= 1e-6 * max(abs(dT), abs(fv), 1e-3)
        assert fv <= 0  # friction dissipates
        assert abs(m.friction_power(x, coef) - fv) <= 1e-6 * max(abs(fv), 1e-3)


def test_point_contacts_make_link_moments() -> None:
    m = PlanarModel(BOOK, GroundFriction(), contact_s=0.05)
    x = np.zeros(24)
    x[12 + 4] = 1.0  # spin link 5 alone (θ̇_5) : ends slip sideways in opposite directions
    _, _, tau_e = m.loads(x)
    assert tau_e[4] < 0 and abs(tau_e[4]) > 1e-3


def _on_manifold(rng, m: PlanarModel, gait: Serpenoid):
    lam, lam_dot = rng.uniform(0, 2 * np.pi), rng.uniform(0.2, 1.5)
    phi0, phi0_dot = rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3)
    thn, thn_dot = rng.uniform(-np.pi, np.pi), rng.uniform(-0.5, 0.5)
    theta, theta_dot = manifold_state(m, gait, thn, thn_dot, lam, lam_dot, phi0, phi0_dot)
    p_dot = rng.normal(scale=0.05, size=2)
    return theta, theta_dot, p_dot, lam, lam_dot, phi0, phi0_dot


@pytest.mark.parametrize("offset", ["neck", "all"])
@pytest.mark.parametrize("law", ["viscous", "coulomb"])
def test_constraint_system_matches_full_model(rng, offset, law) -> None:
    """Book eqs. 1.31-1.33: with the ḧ = 0 body-shape torque, θ̈_n = ψ1 + ψ2 u_λ + ψ3 u_φ0."""
    m = PlanarModel(RobotParams(offset=offset), GroundFriction(law=law, eps_v=1e-3))
    gait = Serpenoid(np.radians(30), np.radians(72), m.n)
    for _ in range(10):
        theta, theta_dot, p_dot, lam, lam_dot, phi0, phi0_dot = _on_manifold(rng, m, gait)
        terms = constraint_terms(m, gait, theta, theta_dot, p_dot, lam, lam_dot, phi0, phi0_dot)
        assert np.allclose(terms.h, 0, atol=1e-14) and np.allclose(terms.h_dot, 0, atol=1e-14)
        u_lam, u_phi0 = rng.normal(size=2)
        tau = body_shape_torque(terms, m.ops, lam_dot, u_lam, u_phi0)
        x = np.concatenate([theta, np.zeros(2), theta_dot, p_dot])
        xd = m.rhs(x, tau)
        theta_ddot = xd[m.n + 2 : 2 * m.n + 2]
        h_ddot = m.ops.D @ theta_ddot - terms.ddPhi * lam_dot**2 - terms.dPhi * u_lam - m.ops.b * u_phi0
        assert np.allclose(h_ddot, 0, atol=1e-10)
        predicted = terms.psi1 + terms.psi2 * u_lam + terms.psi3 * u_phi0
        assert theta_ddot[-1] == pytest.approx(predicted, rel=1e-10, abs=1e-10)
        # f2, f3 (eqs. 1.36-1.37) are the derivatives of the head-frame CM velocity
        p_ddot = xd[2 * m.n + 2 :]
        thn, thn_dot = theta[-1], theta_dot[-1]
        u, v = np.array([np.cos(thn), np.sin(thn)]), np.array([-np.sin(thn), np.cos(thn)])
        vt_dot = -np.sin(thn) * thn_dot * p_dot[0] + np.cos(thn) * thn_dot * p_dot[1] + u @ p_ddot
        vn_dot = -np.cos(thn) * thn_dot * p_dot[0] - np.sin(thn) * thn_dot * p_dot[1] + v @ p_ddot
        assert terms.f2 == pytest.approx(vt_dot, abs=1e-12)
        assert terms.f3 == pytest.approx(vn_dot, abs=1e-12)


def test_cm_dynamics_on_manifold(rng) -> None:
    """Book eq. 1.34: p̈ = Ψ4 ṗ + ψ5 θ̇_n + ψ6 λ̇ + ψ7 φ̇0 = (1/nm) Eᵀ f_R (viscous)."""
    m = PlanarModel(BOOK, GroundFriction(ct=1.0, cn=4.0))
    gait = Serpenoid(np.radians(30), np.radians(72), m.n)
    for _ in range(10):
        theta, theta_dot, p_dot, lam, lam_dot, phi0, phi0_dot = _on_manifold(rng, m, gait)
        t = constraint_terms(m, gait, theta, theta_dot, p_dot, lam, lam_dot, phi0, phi0_dot)
        linear = t.Psi4 @ p_dot + t.psi5 * theta_dot[-1] + t.psi6 * lam_dot + t.psi7 * phi0_dot
        Fx, Fy, _ = m.loads(np.concatenate([theta, np.zeros(2), theta_dot, p_dot]))
        assert np.allclose(linear, np.array([Fx.sum(), Fy.sum()]) / (m.n * m.m), atol=1e-14)
        assert np.allclose(linear, t.p_ddot, atol=1e-14)


def test_psi3_bounded_over_gait_cycle() -> None:
    """Book ch. 2 (Theorem 2.1): with the neck offset ψ3 ∈ [−1.00, −0.96]."""
    m = PlanarModel()
    gait = Serpenoid(np.radians(30), np.radians(72), m.n)
    vals = []
    for lam in np.linspace(0, 2 * np.pi, 73):
        for phi0 in np.linspace(-1, 1, 21):
            theta, theta_dot = manifold_state(m, gait, 0.0, 0.0, lam, 0.0, phi0, 0.0)
            vals.append(constraint_terms(m, gait, theta, theta_dot, np.zeros(2), lam, 0, phi0, 0).psi3)
    assert -1.00 <= min(vals) and max(vals) <= -0.96
    # with the offset on every joint ψ3 is about −4.5 (measured)
    m_all = PlanarModel(RobotParams(offset="all"))
    th, thd = manifold_state(m_all, gait, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert constraint_terms(m_all, gait, th, thd, np.zeros(2), 0, 0, 0, 0).psi3 == pytest.approx(-4.5, abs=0.6)
