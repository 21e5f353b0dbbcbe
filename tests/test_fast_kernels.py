"""The compiled kernels of snake_mj.analytic.fast agree with the numpy reference models.

Planar RHS (book eq. 1.8) for both friction laws and contact options, one RK4 control period
(integrate.rk4_hold), the constraint terms (book eqs. 1.29-1.38, also with ``loads=``), the
body-shape torque (eq. 1.31) with scalar and matrix gains, the joint-acceleration torque, and the
channel model (book eqs. 6.23-6.24). Agreement: 1e-9 relative to the size of each quantity.
No timing assertions (performance is measured by benchmarks).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import loop_measurement

from snake_mj.analytic import ChannelModel, PlanarModel, Serpenoid, fast
from snake_mj.analytic import constraint as ref
from snake_mj.analytic._rk4_kernel import rk4_hold_planar
from snake_mj.integrate import rk4_hold
from snake_mj.params import ChannelParams, GroundFriction, RobotParams, channel_robot

RTOL = 1e-9
NS = (2, 3, 10, 25)
LAWS = ("viscous", "coulomb")
CONTACTS = (None, 0.05)
OFFSETS = ("neck", "all")


def assert_close(got, want, rtol: float = RTOL, what: str = "") -> None:
    """|got − want| ≤ rtol·|want| + 1e-12·max|want| elementwise (atol scaled by the quantity)."""
    if want is None:
        assert got is None, what
        return
    got = np.asarray(got, dtype=float)
    want = np.asarray(want, dtype=float)
    assert got.shape == want.shape, what
    scale = max(float(np.max(np.abs(want))), 1e-300) if want.size else 1.0
    np.testing.assert_allclose(got, want, rtol=rtol, atol=1e-12 * scale, err_msg=what)


def random_state(rng: np.random.Generator, n: int) -> np.ndarray:
    theta = rng.uniform(-np.pi, np.pi) + np.cumsum(rng.uniform(-0.6, 0.6, n))
    return np.concatenate([theta, rng.normal(size=2), rng.normal(scale=0.8, size=n), rng.normal(scale=0.1, size=2)])


def planar(n: int, law: str, contact, offset: str = "neck") -> PlanarModel:
    fr = GroundFriction(law=law, ct=1.0, cn=4.0, mu_t=0.1, mu_n=0.6)
    return PlanarModel(RobotParams(n=n, offset=offset), fr, contact_s=contact)


def case_id(n, law, contact, offset) -> str:
    return f"n{n}-{law}-{'cm' if contact is None else 'pts'}-{offset}"


CASES = [(n, law, c, o) for n in NS for law in LAWS for c in CONTACTS for o in OFFSETS]


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)


# ---------------------------------------------------------------------------- planar model
@pytest.mark.parametrize("n,law,contact,offset", CASES, ids=[case_id(*c) for c in CASES])
def test_planar_rhs_matches_numpy(rng, n, law, contact, offset):
    """Book eq. 1.8: θ̈ by the O(n) joint-force solve equals the dense M θ̈ = ... solve."""
    m = planar(n, law, contact, offset)
    for _ in range(3):
        x, tau = random_state(rng, n), rng.normal(size=n - 1)
        assert_close(fast.planar_rhs(m, x, tau), m.rhs(x, tau), what="default coef")
        coef = (float(rng.uniform(0.2, 1.0)), float(rng.uniform(1.0, 5.0)))
        assert_close(fast.planar_rhs(m, x, tau, coef=coef), m.rhs(x, tau, coef), what="explicit coef")


@pytest.mark.parametrize("n,law,contact", [(n, law, c) for n in NS for law in LAWS for c in CONTACTS])
@pytest.mark.parametrize("substeps", (1, 19))
def test_rk4_period_matches_rk4_hold(rng, n, law, contact, substeps):
    """One 1 ms control period, torque held: rk4_hold_planar = integrate.rk4_hold(PlanarModel.rhs)."""
    m = planar(n, law, contact)
    x, tau = random_state(rng, n), rng.normal(size=n - 1)
    coef = m.coef
    want = rk4_hold(lambda y: m.rhs(y, tau, coef), x, 1e-3, substeps)
    assert_close(fast.rk4_planar(m, x, tau, 1e-3, substeps=substeps, coef=coef), want)
    p = fast.prepare(m)
    assert_close(rk4_hold_planar(x, tau, p.prm, coef[0], coef[1], 1e-3, substeps), want, what="raw kernel")


def test_rk4_rejects_bad_substeps():
    m = planar(3, "viscous", None)
    with pytest.raises(ValueError):
        fast.rk4_planar(m, np.zeros(10), np.zeros(2), 1e-3, substeps=0)


# ---------------------------------------------------------------------------- constraint terms
FIELDS = [f.name for f in dataclasses.fields(ref.ConstraintTerms)]


def assert_terms_close(got: ref.ConstraintTerms, want: ref.ConstraintTerms) -> None:
    assert isinstance(got, ref.ConstraintTerms)
    for name in FIELDS:
        assert_close(getattr(got, name), getattr(want, name), what=name)


def compensator(rng):
    return [float(v) for v in (rng.uniform(-3, 3), rng.normal(), rng.normal(scale=0.2), rng.normal(scale=0.5))]


@pytest.mark.parametrize("n,law,contact,offset", CASES, ids=[case_id(*c) for c in CASES])
def test_constraint_terms_match_numpy(rng, n, law, contact, offset):
    """ψ1..ψ3 (eq. 1.33), Ψ4..ψ7 (eq. 1.37, viscous at the CM only), M, W, bias, h, ḣ, ..."""
    m = planar(n, law, contact, offset)
    gait = Serpenoid(float(rng.uniform(0.2, 0.8)), float(rng.uniform(0.5, 1.5)), n)
    for _ in range(2):
        x = random_state(rng, n)
        th, thd, pd = x[:n], x[n + 2 : 2 * n + 2], x[2 * n + 2 :]
        lam, lam_dot, phi0, phi0_dot = compensator(rng)
        want = ref.constraint_terms(m, gait, th, thd, pd, lam, lam_dot, phi0, phi0_dot)
        got = fast.constraint_terms(m, gait, th, thd, pd, lam, lam_dot, phi0, phi0_dot)
        assert (got.Psi4 is None) == (law != "viscous" or contact is not None)
        assert_terms_close(got, want)
        coef = (0.7, 2.5)
        assert_terms_close(fast.constraint_terms(m, gait, th, thd, pd, lam, lam_dot, phi0, phi0_dot, coef=coef),
                           ref.constraint_terms(m, gait, th, thd, pd, lam, lam_dot, phi0, phi0_dot, coef=coef))
        # externally given loads (scalar and per-link moments)
        Fx, Fy, te = m.ground_friction(th, thd, *m.link_velocities(th, thd, pd))
        for loads in ((Fx, Fy, te), (Fx, Fy, 0.0), (2 * Fx, -Fy, rng.normal(size=n))):
            assert_terms_close(
                fast.constraint_terms(m, gait, th, thd, pd, lam, lam_dot, phi0, phi0_dot, loads=loads),
                ref.constraint_terms(m, gait, th, thd, pd, lam, lam_dot, phi0, phi0_dot, loads=loads),
            )


@pytest.mark.parametrize("n,offset", [(n, o) for n in NS for o in OFFSETS])
def test_body_shape_and_joint_acceleration_torque(rng, n, offset):
    """Book eq. 1.31 with scalar and (n−1)×(n−1) gains; τ = (D M⁻¹ Dᵀ)⁻¹[φ̈ − D M⁻¹ bias]."""
    m = planar(n, "viscous", None, offset)
    gait = Serpenoid(0.5, 1.2, n)
    for _ in range(3):
        x = random_state(rng, n)
        th, thd, pd = x[:n], x[n + 2 : 2 * n + 2], x[2 * n + 2 :]
        lam, lam_dot, phi0, phi0_dot = compensator(rng)
        t_ref = ref.constraint_terms(m, gait, th, thd, pd, lam, lam_dot, phi0, phi0_dot)
        t_fast = fast.constraint_terms(m, gait, th, thd, pd, lam, lam_dot, phi0, phi0_dot)
        u_lam, u_phi0 = float(rng.normal()), float(rng.normal())
        KPm = rng.normal(size=(n - 1, n - 1)) + 5 * np.eye(n - 1)
        KDm = rng.normal(size=(n - 1, n - 1))
        for KP, KD in ((0.0, 0.0), (10.0, 10.0), (KPm, KDm), (3.0, KDm), (KPm, 2.0)):
            want = ref.body_shape_torque(t_ref, m.ops, lam_dot, u_lam, u_phi0, KP=KP, KD=KD)
            assert_close(fast.body_shape_torque(t_fast, m.ops, lam_dot, u_lam, u_phi0, KP=KP, KD=KD), want)
            # numpy-made terms work as well
            assert_close(fast.body_shape_torque(t_ref, m.ops, lam_dot, u_lam, u_phi0, KP=KP, KD=KD), want)
        # a copy with a changed field must not reuse the kernel's buffer
        h2 = t_ref.h + 0.1
        want = ref.body_shape_torque(dataclasses.replace(t_ref, h=h2), m.ops, lam_dot, u_lam, u_phi0, KP=4.0, KD=1.0)
        got = fast.body_shape_torque(dataclasses.replace(t_fast, h=h2), m.ops, lam_dot, u_lam, u_phi0, KP=4.0, KD=1.0)
        assert_close(got, want, what="replaced h")
        phi_ddot = rng.normal(size=n - 1)
        assert_close(fast.joint_acceleration_torque(t_fast.M, t_fast.bias, m.ops, phi_ddot),
                     ref.joint_acceleration_torque(t_ref.M, t_ref.bias, m.ops, phi_ddot))


def test_body_shape_torque_enforces_the_constraint(rng):
    """With the fast torque applied to the fast RHS, ḧ = −K_P h − K_D ḣ (book eq. 1.31)."""
    n = 10
    m = planar(n, "viscous", None)
    gait = Serpenoid(0.5, 1.2, n)
    x = random_state(rng, n)
    th, thd, pd = x[:n], x[n + 2 : 2 * n + 2], x[2 * n + 2 :]
    lam, lam_dot, phi0, phi0_dot = compensator(rng)
    u_lam, u_phi0, KP, KD = 0.4, -0.3, 7.0, 3.0
    t = fast.constraint_terms(m, gait, th, thd, pd, lam, lam_dot, phi0, phi0_dot)
    tau = fast.body_shape_torque(t, m.ops, lam_dot, u_lam, u_phi0, KP=KP, KD=KD)
    thdd = fast.planar_rhs(m, x, tau)[n + 2 : 2 * n + 2]
    # ḧ = D θ̈ − Φ'' λ̇² − Φ' λ̈ − b φ̈0 with λ̈ = u_λ, φ̈0 = u_φ0
    h_ddot = -np.diff(thdd) - t.ddPhi * lam_dot**2 - t.dPhi * u_lam - m.ops.b * u_phi0
    assert_close(h_ddot, -KP * t.h - KD * t.h_dot, rtol=1e-8)


# ---------------------------------------------------------------------------- channel model
def channel_state(rng, model: ChannelModel) -> np.ndarray:
    """A posture along the channel (zigzag about θ = π/2) whose nearest link end touches one
    wall with a penetration of at most 3 mm (or a gap of at most 1 mm)."""
    n = model.n
    theta = np.pi / 2 + 0.2 * (-1.0) ** np.arange(n) + rng.uniform(-0.02, 0.02, n)
    x = np.concatenate([theta, [0.0, rng.normal()], rng.normal(size=n), rng.normal(scale=0.1, size=2)])
    k = model.wall_contacts(x)
    target = rng.uniform(-3e-3, 1e-3)
    if rng.uniform() < 0.5:
        x[n] = target - k["g_l"].min()
    else:
        x[n] = k["g_r"].min() - target
    return x


@pytest.mark.parametrize("n", NS)
@pytest.mark.parametrize("wall_law", ("book", "coulomb", "ratchet"))
def test_channel_rhs_and_rk4_match_numpy(rng, n, wall_law):
    """Book eqs. 6.23-6.24 (walls, Hertz contact, wall friction, joint damping) and one RK4 period."""
    cm = ChannelModel(channel_robot(n=n), ChannelParams(wall_law=wall_law))
    touching = 0
    for _ in range(4):
        x, tau = channel_state(rng, cm), rng.normal(size=n - 1)
        k = cm.wall_contacts(x)
        touching += int(np.sum(k["N_l"] != 0) + np.sum(k["N_r"] != 0))
        assert_close(fast.channel_rhs(cm, x, tau), cm.rhs(x, tau))
        assert_close(fast.channel_rhs(cm, x, tau, mu=0.2), cm.rhs(x, tau, mu=0.2), what="mu")
        for sub in (1, 19):
            want = rk4_hold(lambda y, tau=tau: cm.rhs(y, tau), x, 1e-3, sub)
            assert_close(fast.rk4_channel(cm, x, tau, 1e-3, substeps=sub), want, what=f"rk4 {sub}")
        # the channel controller's path: constraint terms with the nominal wall loads
        gait = Serpenoid(0.5, 1.2, n)
        th, thd, pd = x[:n], x[n + 2 : 2 * n + 2], x[2 * n + 2 :]
        loads = cm.loads(x)
        assert_terms_close(fast.constraint_terms(cm, gait, th, thd, pd, 0.3, 1.0, 0.1, -0.2, loads=loads),
                           ref.constraint_terms(cm, gait, th, thd, pd, 0.3, 1.0, 0.1, -0.2, loads=loads))
    assert touching >= 4, "every random state should touch a wall"


def test_channel_model_needs_loads():
    cm = ChannelModel()
    n = cm.n
    with pytest.raises(TypeError):
        fast.constraint_terms(cm, Serpenoid(0.5, 1.2, n), np.zeros(n), np.zeros(n), np.zeros(2), 0, 0, 0, 0)


def test_prepare_is_cached_per_model():
    m = planar(4, "viscous", None)
    assert fast.prepare(m) is fast.prepare(m)
    assert fast.prepare(planar(4, "viscous", None)) is not fast.prepare(m)


@pytest.mark.parametrize("scenario", ["ch2-baseline", "ch6-channel", "ch2-smc", "ch2-asmc"])
def test_fused_c1_step_matches_the_numpy_laws(scenario: str) -> None:
    """C1 (book eqs. 1.31, 1.40, 1.45), C8 (eqs. 6.27, 6.29, 6.33), C2/C3 (eqs. 2.10-2.15, 2.34):
    the compiled one-call step
    (controllers/_c1_kernel.py) gives the numpy path's torque and signals within 1e-9, for
    random states and compensator states, over several steps (the compensator advances alike)."""
    from controllers import Reference
    from snake_mj import build
    from snake_mj.scenarios import load

    rng = np.random.default_rng(11)
    sc = {k: load(scenario, [f"kernels={k}"]) for k in ("numba", "numpy")}
    ctl = {k: build.make_controller(s) for k, s in sc.items()}
    n = sc["numpy"]["robot"]["n"]
    ref = Reference(heading=0.3, heading_dot=0.02, speed=0.05, speed_dot=0.001)
    for _ in range(5):
        theta = 1.5 + np.cumsum(rng.uniform(-0.3, 0.3, n))
        x0 = 0.075 if scenario == "ch6-channel" else 0.0
        meas = loop_measurement(rng.uniform(0, 10), theta, rng.normal(scale=0.3, size=n),
                           np.array([x0, rng.normal()]), rng.normal(scale=0.05, size=2), np.zeros(n - 1), ref)
        out = {k: c.step(meas) for k, c in ctl.items()}
        a, b = out["numba"], out["numpy"]
        np.testing.assert_allclose(a.tau, b.tau, rtol=1e-9, atol=1e-9 * np.max(np.abs(b.tau)))
        keys = ("u_lam", "u_phi0", "psi3", "h", "lam", "lam_dot", "phi0", "phi0_dot")
        assert set(a.signals) == set(b.signals)
        for key in keys + (("sigma", "eta") if "sigma" in b.signals else ()):
            np.testing.assert_allclose(a.signals[key], b.signals[key], rtol=1e-9, atol=1e-12, err_msg=key)


@pytest.mark.parametrize("scenario", ["ch5-flat", "ch5-flat-arc", "ch6-channel-arc", "ch3-tdc", "ch4-artdc"])
def test_fused_flat_and_tdc_steps_match_the_numpy_laws(scenario: str) -> None:
    """C6 (book eq. 5.38), C7 (eqs. 5.45-5.54, η0 by 5.54), C9 (C7 on the nominal channel loads,
    eqs. 6.2-6.22), C4 (eqs. 3.10, 3.20) and C5 (eqs. 4.12, 4.13, 4.21, 4.22): the compiled one-call
    steps (controllers/_flat_kernel.py, controllers/_tdc_kernel.py) give the numpy path's torque,
    signals and adaptive states within 1e-9 over several steps from random states, with the
    history (F_prev, the TDE delays) and the compensator advancing alike."""
    from controllers import Reference
    from snake_mj import build
    from snake_mj.scenarios import load

    rng = np.random.default_rng(12)
    sc = {k: load(scenario, [f"kernels={k}"]) for k in ("numba", "numpy")}
    ctl = {k: build.make_controller(s) for k, s in sc.items()}
    n = sc["numpy"]["robot"]["n"]
    ref = Reference(heading=0.3, heading_dot=0.02, heading_ddot=0.01, speed=0.05, speed_dot=0.001)
    tau_applied = np.zeros(n - 1)
    for k in range(6):
        theta = 1.5 + np.cumsum(rng.uniform(-0.3, 0.3, n))
        x0 = 0.075 if scenario.startswith("ch6") else 0.0
        meas = loop_measurement(k * 1e-3, theta, rng.normal(scale=0.3, size=n), np.array([x0, rng.normal()]),
                           rng.normal(scale=0.05, size=2), tau_applied, ref)
        out = {k: c.step(meas) for k, c in ctl.items()}
        a, b = out["numba"], out["numpy"]
        np.testing.assert_allclose(a.tau, b.tau, rtol=1e-9, atol=1e-9 * np.max(np.abs(b.tau)))
        assert set(a.signals) == set(b.signals)
        for key, want in b.signals.items():
            want = np.asarray(want, dtype=float)
            np.testing.assert_allclose(a.signals[key], want, rtol=1e-9, atol=1e-12 * max(1.0, np.max(np.abs(want))),
                                       err_msg=key)
        for attr in ("eta0", "eta_h", "eta_sigma"):
            if hasattr(ctl["numpy"], attr):
                assert getattr(ctl["numba"], attr) == pytest.approx(getattr(ctl["numpy"], attr), rel=1e-9, abs=1e-12)
        tau_applied = np.clip(b.tau, -7.0, 7.0)


@pytest.mark.parametrize("overrides", [[], ["controller.ramp_s=2.0", "controller.offset_rad=0.1"]])
def test_compiled_gait_pd_step_matches_numpy(overrides: list[str]) -> None:
    """The fixed gait's PD mode (controllers/_gait_kernel.py) gives the numpy path's torque and
    signals bit for bit, on the ramp and after it, from random states (its operations are the
    numpy path's, in their order)."""
    from controllers import Reference
    from snake_mj import build
    from snake_mj.scenarios import load

    rng = np.random.default_rng(13)
    ctl = {k: build.make_controller(load("gait", [f"kernels={k}", *overrides])) for k in ("numba", "numpy")}
    n = load("gait")["robot"]["n"]
    for t in (0.0, 0.7, 1.9, 2.0, 35.3):
        meas = loop_measurement(t, rng.normal(scale=0.5, size=n), rng.normal(scale=0.3, size=n), rng.normal(size=2),
                           rng.normal(size=2), np.zeros(n - 1), Reference(heading=0.0, speed=0.05))
        a, b = ctl["numba"].step(meas), ctl["numpy"].step(meas)
        assert np.array_equal(a.tau, b.tau) and set(a.signals) == set(b.signals)
        for key in b.signals:
            assert np.array_equal(np.asarray(a.signals[key]), np.asarray(b.signals[key])), key


def test_compiled_loop_helpers_match_numpy(rng) -> None:
    """The compiled helpers of the loop and the MuJoCo plant (snake_mj/_loop_kernels.py,
    snake_mj/plant/_kernels.py) against numpy:
    the state read (θ_i = θ_n + Σ φ_j, the CM from the head link, book eq. 1.3 inverted), the
    per-step bookkeeping (|τ·Dθ̇|, saturation counts, ‖τ‖) and the clip."""
    from snake_mj import _loop_kernels
    from snake_mj.plant import _kernels
    from snake_mj.robots.snake.plant.mujoco_planar import MujocoPlanarPlant
    from snake_mj.state import BookState

    plant = MujocoPlanarPlant()
    s = BookState(0.3 + np.cumsum(rng.uniform(-0.4, 0.4, 10)), rng.normal(size=2), rng.normal(size=10),
                  rng.normal(scale=0.1, size=2))
    plant.reset(s)
    d = plant.data
    np.testing.assert_allclose(plant.pose.read_compiled(d.qpos, d.qvel),
                               np.concatenate(plant.pose.read(d.qpos, d.qvel)), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(plant.pose.read_compiled(d.qpos, d.qvel), s.to_vector(), rtol=1e-9, atol=1e-9)
    tau, cmd = rng.normal(size=9), rng.normal(scale=5, size=9)
    power, any_over, count, norm = _loop_kernels.step_totals(tau, cmd, s.theta_dot, 3.0)
    over = np.abs(cmd) > 3.0
    assert power == pytest.approx(abs(tau @ -np.diff(s.theta_dot)), rel=1e-12)
    assert (any_over, count) == (int(over.any()), int(over.sum())) and norm == pytest.approx(np.linalg.norm(tau))
    x = np.array([-9.0, -1.0, 0.5, 7.0, 12.0, np.nan])
    np.testing.assert_array_equal(_kernels.clip(x, 7.0), np.clip(x, -7.0, 7.0))
    assert _loop_kernels.first_nonfinite(x) == 5 and _loop_kernels.first_nonfinite(x[:5]) == -1


def test_numpy_sum_adds_in_numpys_order() -> None:
    """snake_mj.plant._kernels.numpy_sum gives np.sum's bits (numpy's pairwise summation: in turn
    under 8 values, 8 running sums up to 128, halves above), for runs that take each branch and
    two levels of halving, at offsets into a longer array, over 10^±8 magnitudes where the order
    of the additions shows in the last bits."""
    from snake_mj.plant._kernels import numpy_sum

    rng = np.random.default_rng(7)
    orders = 0
    for count in (*range(0, 140), 255, 256, 257, 600, 1031):
        a = rng.standard_normal(count + 3) * 10.0 ** rng.integers(-8, 9, count + 3)
        run = a[3:]
        assert numpy_sum(a, 3, count) == run.sum(), count
        orders += math.fsum(run) != run.sum()  # where a different order would give other bits
    assert orders > 50
