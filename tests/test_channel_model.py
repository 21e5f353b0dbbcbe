"""Identities of the analytic channel model (book ch. 6)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from snake_mj.analytic import ChannelModel
from snake_mj.integrate import rk4_hold
from snake_mj.params import ChannelParams


def _brute_extremes(theta: float, xc: float, yc: float, a: float, b: float):
    """Points of min / max abscissa of the ellipse boundary by search + Brent refinement."""
    u = np.array([np.cos(theta), np.sin(theta)])
    v = np.array([-np.sin(theta), np.cos(theta)])
    def pt(t):
        return np.array([xc, yc]) + b * np.cos(t) * u + a * np.sin(t) * v
    ts = np.linspace(0, 2 * np.pi, 20001)
    xs = np.array([pt(t)[0] for t in ts])
    out = []
    for sign in (1.0, -1.0):  # min then max
        t0 = ts[np.argmin(sign * xs)]
        r = minimize_scalar(lambda t, sign=sign: sign * pt(t)[0], bracket=(t0 - 1e-3, t0, t0 + 1e-3),
                            method="brent", options={"xtol": 1e-14})
        out.append(pt(r.x))
    return out


def test_extreme_points_match_brute_force(rng) -> None:
    """Book eqs. 6.2-6.3 (re-derived signs) against a search over the ellipse boundary."""
    m = ChannelModel()
    a, b = m.channel.a, m.channel.b
    theta = rng.uniform(-np.pi, np.pi, 40)
    X, Y = rng.normal(size=40), rng.normal(size=40)
    xl, yl, xr, yr = m.extreme_points(theta, X, Y)
    for i in range(40):
        lo, hi = _brute_extremes(theta[i], X[i], Y[i], a, b)
        assert np.allclose([xl[i], yl[i]], lo, atol=1e-9)
        assert np.allclose([xr[i], yr[i]], hi, atol=1e-9)


def test_hertz_force_at_one_millimetre() -> None:
    """Table 6.1: P(1 mm) ≈ 2.0 N (E* = E/(1−ν²), R = b²/a)."""
    m = ChannelModel()
    assert float(m.hertz(1e-3)) == pytest.approx(2.0, rel=0.02)
    assert float(m.hertz(-1e-3)) == 0.0


def test_no_force_far_from_walls() -> None:
    m = ChannelModel()
    gaps = np.linspace(2.0001e-3, 0.1, 500)
    assert np.all(m.normal_force(gaps) == 0.0)
    # a link in the middle of the channel, 2 mm or more from both walls, feels nothing
    n = m.n
    x = np.zeros(2 * n + 4)
    x[:n] = np.pi / 2
    x[n] = m.channel.width / 2
    x[n + 2 : 2 * n + 2] = 0.3  # rotating: the extreme points move but stay clear
    k = m.wall_contacts(x)
    assert np.all(k["g_l"] > 2e-3) and np.all(k["g_r"] > 2e-3)
    Fx, Fy, tau_e = m.loads(x)
    assert np.all(Fx == 0) and np.all(Fy == 0)


def test_gate_is_continuous() -> None:
    """The gated force and its slope are continuous, in particular where contact engages."""
    m = ChannelModel()
    r = m.channel.r_rub
    for h in (1e-6, 1e-7, 1e-8):
        g = np.arange(-3e-3, 3e-3, h)
        f = m.normal_force(g)
        slope = 1.5 * m.hertz_c * np.sqrt(4e-3)  # Hertz slope at δ = 4 mm (g = −3 mm)
        assert np.max(np.abs(np.diff(f))) < 1.01 * slope * h
    assert float(m.normal_force(r)) == 0.0
    left, right = float(m.normal_force(r - 1e-9)), float(m.normal_force(r + 1e-9))
    assert left < 1e-9 and right == 0.0
    # monotone: closer to (or into) the wall means more force
    g = np.linspace(-3e-3, r, 1000)
    assert np.all(np.diff(m.normal_force(g)) <= 0)


def _wavy_state(m: ChannelModel, rng, amp: float = 0.35) -> np.ndarray:
    n = m.n
    x = np.zeros(2 * n + 4)
    x[:n] = np.pi / 2 + amp * np.sin(1.2 * np.arange(n) + rng.uniform(0, 6))
    x[n] = m.channel.width / 2
    x[n + 2 : 2 * n + 2] = rng.normal(scale=0.5, size=n)
    x[2 * n + 2 :] = rng.normal(scale=0.05, size=2)
    return x


@pytest.mark.parametrize("damping", ["link", "joint"])
@pytest.mark.parametrize("wall", ["book", "coulomb", "ratchet"])
def test_power_balance(rng, wall, damping) -> None:
    """d(T + U)/dt = Σ C v_c + P_damp + τ·φ̇ (eqs. 6.23-6.24 with exact contact arms), with the
    damping power P_damp = −μ_τ θ̇·θ̇ of the book's link form (eq. 6.22) or −μ_τ φ̇·φ̇ of the joint form."""
    m = ChannelModel(channel=ChannelParams(wall_law=wall, damping=damping))
    n = m.n
    checked = 0
    for _ in range(30):
        x = _wavy_state(m, rng, amp=rng.uniform(0.3, 0.5))
        k = m.wall_contacts(x)
        if not np.any(np.abs(k["N_l"]) + np.abs(k["N_r"]) > 0.05):
            continue
        checked += 1
        tau = rng.normal(size=n - 1)
        xd = m.rhs(x, tau)
        h = 1e-6
        dE = (m.mechanical_energy(x + h * xd) - m.mechanical_energy(x - h * xd)) / (2 * h)
        theta_dot = x[n + 2 : 2 * n + 2]
        phi_dot = -np.diff(theta_dot)
        rates = theta_dot if damping == "link" else phi_dot
        power = float(k["C_l"] @ k["v_l"] + k["C_r"] @ k["v_r"]) - m.channel.mu_tau * rates @ rates + tau @ phi_dot
        assert dE == pytest.approx(power, rel=1e-5, abs=1e-7)
    assert checked >= 5


def test_damping_forms_differ_on_a_rigid_rotation() -> None:
    """The link form (book eq. 6.22) resists a rigid rotation of the whole snake; the joint form
    does not (it sees only the joint rates)."""
    x = np.zeros(2 * 10 + 4)
    x[10 + 2 : 2 * 10 + 2] = 0.7  # every link turning at 0.7 rad/s
    link = ChannelModel(channel=ChannelParams(damping="link")).damping_torque(x[12:22])
    joint = ChannelModel(channel=ChannelParams(damping="joint")).damping_torque(x[12:22])
    assert np.allclose(link, -0.4 * 0.7) and np.all(joint == 0.0)


@pytest.mark.parametrize("wall,mu", [("coulomb", 0.5), ("book", 0.0)])
def test_energy_never_increases_without_torque(rng, wall, mu) -> None:
    """With joint damping and a dissipative (or no) wall friction, T + U never increases."""
    m = ChannelModel(channel=ChannelParams(wall_law=wall, mu_fric=mu))
    x = _wavy_state(m, rng, amp=0.45)
    tau = np.zeros(m.n - 1)
    def f(y):
        return m.rhs(y, tau)
    E = [m.mechanical_energy(x)]
    in_contact = 0
    for k in range(300):  # 0.3 s at 1 ms, 4 substeps
        x = rk4_hold(f, x, 1e-3, 4)
        if k % 3 == 0:
            E.append(m.mechanical_energy(x))
            c = m.wall_contacts(x)
            in_contact += int(np.any(np.abs(c["N_l"]) + np.abs(c["N_r"]) > 0))
    E = np.array(E)
    assert in_contact > 10  # the run really exercises the walls
    assert np.all(np.diff(E) <= 1e-9 * E[0])
    assert E[-1] < E[0]


def test_book_wall_law_is_an_active_skin() -> None:
    """The book's direction-dependent law (eqs. 6.14-6.15) pushes forward at zero slip and does
    positive work when the contact slips slowly forward: it is not dissipative."""
    m = ChannelModel()
    N = np.array([2.0])
    assert m.wall_friction(N, np.array([0.0]))[0] == pytest.approx(0.5 * 2.0)
    v = np.array([0.002])
    assert float(m.wall_friction(N, v) @ v) > 0
    assert m.wall_friction(N, -v)[0] > 0.5 * 2.0  # slipping backward: up to 2 μ |N| forward
