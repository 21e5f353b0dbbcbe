"""The MuJoCo plants: anisotropic contact that follows the friction law, health, state I/O (issue 3);
the lean per-step paths equal the reference formulas bit for bit; the plant registry."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from snake_mj.analytic import ChannelModel
from snake_mj.errors import ControlPeriodError, SimulationDiverged
from snake_mj.mjcf import compile_model
from snake_mj.params import ChannelParams, RobotParams, channel_robot
from snake_mj.plant.base import GroundFrictionPlant, Plant
from snake_mj.plant.mujoco import MujocoPlant
from snake_mj.robots.snake import contact_fit
from snake_mj.robots.snake.contact_fit import FIT_RANGE_M, target_force
from snake_mj.robots.snake.mjcf import ChannelMJCF, PlanarMJCF, build_drag_probe
from snake_mj.robots.snake.plant.mujoco import book_state_error
from snake_mj.robots.snake.plant.mujoco_channel import MujocoChannelPlant
from snake_mj.robots.snake.plant.mujoco_planar import MujocoPlanarPlant
from snake_mj.state import BookState

G = 9.81


def drag(opts: PlanarMJCF, yaw: float, speed: float, along: bool, ramp: float = 0.3) -> tuple[float, float]:
    """Drag one link at constant speed; return (friction / (μ N), N / (m g)) averaged at speed."""
    m = compile_model(build_drag_probe(opts))
    d = mujoco.MjData(m)
    d.qpos[3] = yaw
    u = np.array([math.cos(yaw), math.sin(yaw)]) if along else np.array([-math.sin(yaw), math.cos(yaw)])
    dt = m.opt.timestep
    for _ in range(300):  # settle on the floor
        mujoco.mj_step(m, d)
    f6 = np.zeros(6)
    F, N = [], []
    for k in range(int(0.9 / dt)):
        t = k * dt
        d.ctrl[:2] = speed * u * (0.5 - 0.5 * math.cos(math.pi * min(t / ramp, 1.0)))  # smooth start
        mujoco.mj_step(m, d)
        if t > 0.5:
            fr, nn = np.zeros(3), 0.0
            for c in range(d.ncon):
                mujoco.mj_contactForce(m, d, c, f6)
                fr += d.contact[c].frame.reshape(3, 3).T @ f6[:3]
                nn += f6[0]
            F.append(fr)
            N.append(nn)
            assert abs(d.qvel[:2] @ u - speed) < 0.02 * speed + 1e-4  # really at constant speed
    mu = opts.mu[0] if along else opts.mu[1]
    f = np.mean(F, axis=0)
    return float(abs(f[:2] @ u) / (mu * np.mean(N))), float(np.mean(N) / G)


@pytest.mark.parametrize("contact", ["point", "capsule"])
@pytest.mark.parametrize("yaw", [0.0, 30.0, 90.0, 135.0])
def test_drag_friction_is_mu_times_normal(contact: str, yaw: float) -> None:
    """Friction force / (μ N) within 3 % of 1 along and across the link, 0.005-0.2 m/s."""
    opts = PlanarMJCF(contact=contact)
    for speed in (0.005, 0.02, 0.05, 0.2):
        for along in (True, False):
            ratio, load = drag(opts, math.radians(yaw), speed, along)
            assert ratio == pytest.approx(1.0, abs=0.03), (speed, along)
            assert load == pytest.approx(1.0, abs=0.03), (speed, along)


def pd_serpenoid(plant, seconds: float, kd: float = 0.5, ct_cn=(0.5, 3.0)):
    """Plain joint PD on α = 30°, δ = 72°, ω = 1 rad/s, 2 s ramp; yields (t, state, health)."""
    n = plant.n
    plant.reset(BookState.straight(n))
    plant.set_ground_friction(*ct_cn)
    i = np.arange(n - 1)
    for k in range(int(round(seconds / plant.control_dt))):
        t = k * plant.control_dt
        s = plant.observe()
        ramp = min(t / 2.0, 1.0)
        ref = ramp * math.radians(30) * np.sin(t + i * math.radians(72))
        ref_dot = ramp * math.radians(30) * np.cos(t + i * math.radians(72))
        plant.step(20.0 * (ref + np.diff(s.theta)) + kd * (ref_dot + np.diff(s.theta_dot)))
        yield t + plant.control_dt, plant.observe(), plant.health()


@pytest.mark.slow
def test_pd_serpenoid_keeps_every_link_on_the_floor() -> None:
    """20 s PD serpenoid, μ = (0.1, 0.6): Σ N within 5 % of n m g after 0.1 s, no link loses
    contact, lift < 0.5 mm, no MuJoCo warning; and the snake really travels."""
    plant = MujocoPlanarPlant()
    ratios, lost, lift, warnings = [], 0, 0.0, 0
    for t, s, h in pd_serpenoid(plant, 20.0):  # noqa: B007 (the last state s is read below)
        warnings += h.warnings
        if t > 0.1:
            ratios.append(h.normal_force_ratio)
            lost = max(lost, h.links_without_contact)
            lift = max(lift, h.max_lift_m)
    assert plant.ground_mu == pytest.approx((0.1, 0.6))
    assert min(ratios) > 0.95 and max(ratios) < 1.05
    assert lost == 0
    assert lift < 5e-4
    assert warnings == 0
    assert np.linalg.norm(s.p) > 0.5


def test_engine_defaults_chatter() -> None:
    """Re-measure why the defaults are not used: MuJoCo's default solref/solimp on the same gait
    loses contacts and swings the total normal force far from n m g."""
    opts = PlanarMJCF(solref=(0.02, 1.0), solimp=(0.9, 0.95, 0.001, 0.5, 2.0), solver="Newton")
    plant = MujocoPlanarPlant(planar=opts)
    ratios, lost = [], 0
    for t, _s, h in pd_serpenoid(plant, 4.0):
        if t > 0.1:
            ratios.append(h.normal_force_ratio)
            lost = max(lost, h.links_without_contact)
    swing = max(abs(max(ratios) - 1.0), abs(min(ratios) - 1.0))
    assert lost > 0 or swing > 0.2, (lost, swing)


def test_single_z_slide_shifts_load_between_links() -> None:
    """Re-measure why every link has its own z slide: with one slide for the whole chain the
    solver redistributes the normal load along the body (measured: single links carry up to
    ±52 % of m g, and the snake travels 6 % farther in 6 s); per link it stays within 0.5 %."""
    out = {}
    for vertical in ("per_link", "root"):
        plant = MujocoPlanarPlant(planar=PlanarMJCF(vertical=vertical))
        dev = 0.0
        for t, s, _h in pd_serpenoid(plant, 6.0):  # noqa: B007 (the last state s is read below)
            if t > 2.0:
                dev = max(dev, float(np.abs(plant.contact_normals() / G - 1.0).max()))
        out[vertical] = (dev, float(np.linalg.norm(s.p)))
    assert out["per_link"][0] < 0.005
    assert out["root"][0] > 0.2
    assert out["root"][1] > 1.03 * out["per_link"][1]


@pytest.mark.parametrize("kernels", ["numpy", "numba"])
def test_state_round_trip(rng, kernels: str) -> None:
    """reset(s) then observe() returns s to 1e-9, planar and channel; what observe returns cannot
    change the plant, and is read-only on both kernel sets as the analytic snake's state is (numpy: copies;
    numba: views of the state read after the step), so that a compiled controller step sees the same
    argument types on both."""
    for plant in (MujocoPlanarPlant(kernels=kernels), MujocoChannelPlant(kernels=kernels)):
        n = plant.n
        for _ in range(5):
            s = BookState(rng.uniform(-np.pi, np.pi) + np.cumsum(rng.uniform(-0.5, 0.5, n)), rng.normal(size=2),
                          rng.normal(size=n), rng.normal(scale=0.1, size=2))
            plant.reset(s)
            assert book_state_error(plant.observe(), s) < 1e-9
            o = plant.observe()
            for a in (o.theta, o.p, o.theta_dot, o.p_dot):
                with pytest.raises(ValueError, match="read-only"):
                    a[0] += 1.0
            assert book_state_error(plant.observe(), s) < 1e-9


def test_cm_velocity_equals_subtree_velocity(rng) -> None:
    """The observed p, ṗ equal MuJoCo's subtree CM and mj_subtreeVel's velocity (after a step)."""
    plant = MujocoPlanarPlant()
    n = plant.n
    plant.reset(BookState(np.cumsum(rng.uniform(-0.4, 0.4, n)), [0.2, 0.1], rng.normal(size=n), [0.05, -0.02]))
    plant.set_ground_friction(0.5, 3.0)
    for _ in range(20):
        plant.step(rng.normal(size=n - 1))
    m, d = plant.model, plant.data
    mujoco.mj_forward(m, d)
    mujoco.mj_subtreeVel(m, d)
    head = plant.body[-1]
    s = plant.observe()
    assert np.allclose(d.subtree_com[head][:2], s.p, atol=1e-12)
    assert np.allclose(d.subtree_linvel[head][:2], s.p_dot, atol=1e-12)


def test_rest_without_drop() -> None:
    """After reset every link rests on the floor at its own resting height (no drop): over 0.5 s
    at rest nothing moves and each link carries its weight."""
    plant = MujocoPlanarPlant()
    plant.reset(BookState.straight(10))
    worst = 0.0
    for _ in range(500):
        plant.step(np.zeros(9))
        h = plant.health()
        worst = max(worst, abs(h.max_lift_m))
        assert h.normal_force_ratio == pytest.approx(1.0, abs=1e-6)
    assert worst < 1e-9


def test_control_period_must_be_whole_multiple() -> None:
    with pytest.raises(ControlPeriodError, match="control_dt_s = 0.0015"):
        MujocoPlanarPlant(control_dt=0.0015, planar=PlanarMJCF(timestep=0.001))
    assert MujocoPlanarPlant(control_dt=0.002).n_sub == 2


def test_torque_saturates_at_actuator_limit() -> None:
    plant = MujocoPlanarPlant()
    plant.reset(BookState.straight(10))
    applied = plant.step(np.full(9, 100.0))
    assert np.allclose(applied, 7.0)
    assert np.allclose(plant.data.actuator_force[plant.act], 7.0)


def test_divergence_raises_with_time_and_quantity() -> None:
    plant = MujocoPlanarPlant(robot=RobotParams(torque_limit=math.inf))
    plant.reset(BookState.straight(10))
    with pytest.raises(SimulationDiverged) as ei:
        for _ in range(1000):
            plant.step(np.array([1e9, -1e9] * 4 + [1e9]))
    assert ei.value.time > 0 and ei.value.quantity


def _static_wall_forces(plant: MujocoChannelPlant, x: float) -> np.ndarray:
    """Static wall force on each link of the straight snake lying x (m) deep in the left wall's
    r_rub layer: MuJoCo's inverse dynamics with zero velocity and zero acceleration gives the
    contact force that holds each link there (the force of a link pressed into the wall)."""
    n, c = plant.n, plant.channel
    gap = c.r_rub - x
    plant.reset(BookState(np.full(n, np.pi / 2), np.array([c.a + gap, 0.0]), np.zeros(n), np.zeros(2)))
    d = plant.data
    d.qacc[:] = 0.0
    mujoco.mj_inverse(plant.model, d)
    return plant.contact_normals()


@pytest.mark.parametrize("schedule", [False, True], ids=["static-fit", "scheduled"])
def test_channel_wall_force_follows_hertz(schedule: bool) -> None:
    """Force against penetration within 10 % of the Hertz law P(δ(g)) (book eqs. 6.8-6.10) on 0.2-3 mm for every
    link of the chain (per-body stiffness scaling); with the per-step schedule (the plant's
    default) within 1 % from 0.2 to 10 mm. Cross-checked against a dynamic press below."""
    plant = MujocoChannelPlant(channel_mjcf=ChannelMJCF(hertz_schedule=schedule))
    c = plant.channel
    for x in np.geomspace(FIT_RANGE_M[0], 1e-2, 25):
        N = _static_wall_forces(plant, x)
        P = float(target_force(x, c))
        if x <= FIT_RANGE_M[1]:
            assert np.allclose(N, P, rtol=0.10), (x, N / P)
        if schedule:
            assert np.allclose(N, P, rtol=0.01), (x, N / P)
    assert float(ChannelModel().hertz(1e-3)) == pytest.approx(2.0, rel=0.02)  # the book's anchor


@pytest.mark.slow
def test_channel_dynamic_press_settles_on_the_static_law() -> None:
    """One ellipsoid link of the chain pressed by a constant force settles where P(δ) = F."""
    plant = MujocoChannelPlant()
    n, c = plant.n, plant.channel
    for F in (0.5, 2.0, 8.0):
        plant.reset(BookState(np.full(n, np.pi / 2), np.array([c.a + 0.5e-3, 0.0]), np.zeros(n), np.zeros(2)))
        plant.data.xfrc_applied[plant.body, 0] = -F
        plant.model.dof_damping[:] = 2.0
        plant.model.dof_damping[[plant.v_x, plant.v_y, plant.v_yaw]] = 20.0  # rig damper
        for _ in range(8000):
            plant.step(np.zeros(n - 1))
        s = plant.observe()
        X, _ = plant.chain.link_positions(s.theta, s.p)
        x = c.r_rub - (X - c.a)
        N = plant.contact_normals()
        assert np.allclose(N, F, rtol=0.03)
        assert np.allclose(target_force(x, c), F, rtol=0.03)


@pytest.mark.slow
def test_channel_gait_stays_between_walls() -> None:
    """20 s PD gait in the channel: every link stays inside (penetration < 3 mm), no warning."""
    plant = MujocoChannelPlant()
    n, c = plant.n, plant.channel
    model = ChannelModel(plant.robot, c)
    plant.reset(BookState(np.full(n, np.pi / 2), np.array([c.width / 2, 0.0]), np.zeros(n), np.zeros(2)))
    i = np.arange(n - 1)
    worst, warnings, touched = 1.0, 0, 0
    for k in range(20000):
        t = k * 1e-3
        s = plant.observe()
        ramp = min(t / 2.0, 1.0)
        ref = ramp * 0.35 * np.sin(t + i * 1.048)
        ref_dot = ramp * 0.35 * np.cos(t + i * 1.048)
        plant.step(20.0 * (ref + np.diff(s.theta)) + 0.5 * (ref_dot + np.diff(s.theta_dot)))
        warnings += plant.health().warnings
        if k % 50 == 0:
            w = model.wall_contacts(plant.observe().to_vector())
            worst = min(worst, float(w["g_l"].min()), float(w["g_r"].min()))
            touched += int(np.any(plant.contact_normals() > 0))
    assert worst > -3e-3
    assert touched > 100
    assert warnings == 0


def _random_state(rng, n: int, x0: float = 0.0) -> BookState:
    return BookState(rng.uniform(-np.pi, np.pi) + np.cumsum(rng.uniform(-0.5, 0.5, n)),
                     [x0 + rng.normal(scale=1e-3), rng.normal()], rng.normal(size=n), rng.normal(scale=0.1, size=2))


def _reference_observe(plant: MujocoPlant) -> np.ndarray:
    """The book state by the plain formulas (cumulative sums from the head, ``cm_from_head``)."""
    d = plant.data
    phi, phi_dot = d.qpos[plant.q_phi], d.qvel[plant.v_phi]
    theta = d.qpos[plant.q_yaw] + np.concatenate([np.cumsum(phi[::-1])[::-1], [0.0]])
    theta_dot = d.qvel[plant.v_yaw] + np.concatenate([np.cumsum(phi_dot[::-1])[::-1], [0.0]])
    head = np.array([d.qpos[plant.q_x], d.qpos[plant.q_y]])
    head_v = np.array([d.qvel[plant.v_x], d.qvel[plant.v_y]])
    p, p_dot = plant.chain.cm_from_head(theta, theta_dot, head, head_v)
    return np.concatenate([theta, p, theta_dot, p_dot])


@pytest.mark.parametrize("kernels", ["numpy", "numba"])
@pytest.mark.parametrize("n", [3, 10, 20])
def test_observe_is_the_chain_kinematics_bit_for_bit(rng, n: int, kernels: str) -> None:
    """The lean ``observe`` equals the plain formulas exactly (numpy), or to rounding (the
    compiled read, whose sums run in another order), after reset and after steps."""
    plant = MujocoPlanarPlant(robot=RobotParams(n=n), kernels=kernels)
    same = np.array_equal if kernels == "numpy" else (lambda a, b: np.allclose(a, b, rtol=1e-12, atol=1e-12))
    for _ in range(3):
        plant.reset(_random_state(rng, n))
        plant.set_ground_friction(0.5, 3.0)
        for _ in range(5):
            assert same(plant.observe().to_vector(), _reference_observe(plant))
            plant.step(rng.normal(size=n - 1))


@pytest.mark.parametrize("wall_friction", ["native", "applied"])
@pytest.mark.parametrize("kernels", ["numpy", "numba"])
def test_channel_wall_update_is_the_analytic_contact(rng, wall_friction: str, kernels: str) -> None:
    """What the channel plant writes before a physics step is the analytic contact: gaps, slips
    and moment arms equal ``ChannelModel.wall_contacts`` exactly; the scheduled solref is
    ``contact_fit.secant_solref``; ``native``: each pair's coefficient μ (1 − tanh(k v_c));
    ``applied``: the force along +Y on each link is the wall law (book eqs. 6.14-6.15) at MuJoCo's
    normal force and the slip, its moment the force's arm plus the link damping −μ_τ θ̇ (eq. 6.22).
    The numpy path exactly, the compiled one (``kernels = "numba"``) to rounding."""
    plant = MujocoChannelPlant(channel_mjcf=ChannelMJCF(wall_friction=wall_friction), kernels=kernels)
    n, c, m = plant.n, plant.channel, plant.model
    same = np.array_equal if kernels == "numpy" else (lambda a, b: np.allclose(a, b, rtol=1e-12, atol=1e-12))
    pressed = 0
    for _ in range(5):
        plant.reset(BookState(np.pi / 2 + rng.uniform(-0.4, 0.4, n), [c.width / 2 + rng.normal(scale=5e-3), 0.0],
                              rng.normal(size=n), rng.normal(scale=0.05, size=2)))
        plant.step(np.zeros(n - 1))
        plant._update_walls()
        x = _reference_observe(plant)
        k = plant.analytic.wall_contacts(x)
        g, v, arm, theta_dot = plant._wall_kinematics()
        assert np.array_equal(g, [k["g_l"], k["g_r"]]) and np.array_equal(v, [k["v_l"], k["v_r"]])
        assert np.array_equal(arm, [k["xl"] - k["X"], k["xr"] - k["X"]])
        for pairs, gap, slip in ((plant.pairs_l, k["g_l"], k["v_l"]), (plant.pairs_r, k["g_r"], k["v_r"])):
            sol = contact_fit.secant_solref(plant.analytic, gap, plant._pair_inv[pairs])
            assert same(m.pair_solref[pairs], sol)
            if wall_friction == "native":
                mu = c.mu_fric * (1.0 - np.tanh(c.k_fric * slip))
                assert same(m.pair_friction[pairs, 0], mu) and same(m.pair_friction[pairs, 1], mu)
        xf = plant.data.xfrc_applied[plant.body]
        if wall_friction == "applied":
            N = plant.wall_normals()
            pressed += int(np.any(N > 0.1))
            C = plant.analytic.wall_friction(N, v)
            assert same(xf[:, 1], C[0] + C[1])
            assert same(xf[:, 5], arm[0] * C[0] + arm[1] * C[1] - c.mu_tau * theta_dot)
        else:
            assert np.all(xf[:, 1] == 0.0) and same(xf[:, 5], -c.mu_tau * theta_dot)
        assert np.all(xf[:, [0, 2, 3, 4]] == 0.0)
    assert wall_friction == "native" or pressed >= 2  # the states really press links into a wall


def test_channel_applied_wall_pairs_are_frictionless() -> None:
    """``wall_friction = "applied"``: MuJoCo's wall pairs carry only the normal (condim 1), so the
    friction the links feel is the applied law alone; ``"native"`` keeps MuJoCo's cone (condim 3)."""
    for opt, condim in (("applied", 1), ("native", 3)):
        plant = MujocoChannelPlant(channel_mjcf=ChannelMJCF(wall_friction=opt))
        assert np.all(plant.model.pair_dim[plant._pairs.ravel()] == condim)


def _angular_momentum(chain: ChannelModel, s: BookState) -> float:
    """Σ J θ̇_i + m ((X_i − p_x) Ẏ_i − (Y_i − p_y) Ẋ_i): the chain's angular momentum about its CM."""
    X, Y = chain.link_positions(s.theta, s.p)
    Xd, Yd = chain.link_velocities(s.theta, s.theta_dot, s.p_dot)
    return float(np.sum(chain.J * s.theta_dot + chain.m * ((X - s.p[0]) * (Yd - s.p_dot[1])
                                                          - (Y - s.p[1]) * (Xd - s.p_dot[0]))))


@pytest.mark.parametrize("damping", ["link", "joint"])
def test_channel_damping_power_balance(damping: str) -> None:
    """Away from the walls with no torque, the kinetic energy falls at the damping power:
    dT/dt = −μ_τ θ̇·θ̇ (the book's link form, eq. 6.22, an applied body torque) or −μ_τ φ̇·φ̇
    (the joint form, MuJoCo's joint damping), on MuJoCo (0.25 ms) as on the analytic model;
    a rigid rotation decays only with the link form."""
    from snake_mj.robots.snake.plant.analytic import AnalyticChannelPlant

    ch = ChannelParams(damping=damping)
    robot = channel_robot()
    n = robot.n
    theta_dot = 0.6 * np.sin(np.arange(n)) + 0.4  # bending plus a rigid rotation
    s0 = BookState(np.full(n, np.pi / 2), [ch.width / 2, 0.0], theta_dot, np.zeros(2))
    chain = ChannelModel(robot, ch)
    for plant in (MujocoChannelPlant(robot, 1e-3, ch, ChannelMJCF(timestep=2.5e-4)),
                  AnalyticChannelPlant(ChannelModel(robot, ch), 1e-3)):
        plant.reset(s0)
        T, lost = [], 0.0
        for _ in range(40):  # 40 ms: the snake turns by < 0.03 rad, far from either wall
            s = plant.observe()
            T.append(chain.kinetic_energy(s.theta, s.theta_dot, s.p_dot))
            rates = s.theta_dot if damping == "link" else -np.diff(s.theta_dot)
            p0 = -ch.mu_tau * rates @ rates
            plant.step(np.zeros(n - 1))
            s1 = plant.observe()
            r1 = s1.theta_dot if damping == "link" else -np.diff(s1.theta_dot)
            lost += 0.5 * (p0 - ch.mu_tau * r1 @ r1) * 1e-3  # trapezoid of the damping power
        T.append(chain.kinetic_energy(s1.theta, s1.theta_dot, s1.p_dot))
        assert plant.health().warnings == 0
        # MuJoCo's step is first order (Euler, implicit in the joint damping, explicit in the applied
        # torque): 0.3 % at 0.25 ms; the other form's power differs by more than 2×
        assert T[-1] - T[0] == pytest.approx(lost, rel=5e-3), type(plant).__name__
        # angular momentum about the CM: conserved by the joint damper (internal torques), while
        # the link form is an external torque, dL/dt = −μ_τ Σ θ̇_i
        L0, L1 = _angular_momentum(chain, s0), _angular_momentum(chain, s1)
        if damping == "joint":
            assert L1 == pytest.approx(L0, rel=1e-3)
        else:
            assert L1 < 0.95 * L0


def test_ground_friction_is_one_block_written_on_change() -> None:
    plant = MujocoPlanarPlant(kappa=0.3)
    plant.set_ground_friction(0.5, 3.0)
    assert np.array_equal(plant.model.pair_friction[plant.pairs, :2], np.tile([0.3 * 0.5, 0.3 * 3.0], (10, 1)))
    plant.model.pair_friction[plant.pairs[3], 0] = 9.0
    plant.set_ground_friction(0.5, 3.0)  # unchanged: not rewritten
    assert plant.model.pair_friction[plant.pairs[3], 0] == 9.0
    plant.set_ground_friction(0.4, 3.0)
    assert plant.ground_mu == pytest.approx((0.12, 0.9))


@pytest.mark.parametrize("where", ["qpos", "qvel", "rate", "speed"])
def test_divergence_detected_every_step(where: str) -> None:
    """NaN or an exploding rate / CM speed raises in the step it appears, with the quantity."""
    plant = MujocoChannelPlant()  # no ground: the state keeps what is written
    n, c = plant.n, plant.channel
    s = BookState(np.full(n, np.pi / 2), [c.width / 2, 0.0], np.zeros(n), np.zeros(2))
    plant.reset(s)
    plant.step(np.zeros(n - 1))
    d = plant.data
    if where == "rate":
        plant.reset(BookState(s.theta, s.p, np.r_[np.zeros(n - 1), 1.2e3], s.p_dot))
    elif where == "speed":
        plant.reset(BookState(s.theta, s.p, s.theta_dot, [0.0, 150.0]))
    else:
        getattr(d, where)[plant.v_yaw if where == "qvel" else plant.q_yaw] = math.nan
    t0 = plant.time
    with pytest.raises(SimulationDiverged) as ei:
        plant.step(np.zeros(n - 1))
    quantity = {"qpos": "MuJoCo qpos", "qvel": "MuJoCo q", "rate": "theta_dot", "speed": "p_dot"}[where]
    assert quantity in ei.value.quantity and ei.value.time == pytest.approx(t0 + plant.control_dt)


def test_warnings_counted_since_last_health() -> None:
    """health() reports the warnings since the previous call: none lost at a logging stride."""
    plant = MujocoPlanarPlant()
    plant.reset(BookState.straight(10))
    for _ in range(3):
        plant.step(np.zeros(9))
    plant.data.warning[0].number += 2
    plant.step(np.zeros(9))
    plant.data.warning[1].number += 1
    assert plant.health().warnings == 3
    assert plant.health().warnings == 0


def test_registry_by_robot_kind_and_engine() -> None:
    """The robot specs build, for every robot kind of the catalogue and each of its engines, a
    plant of that kind and engine; only the snakes on flat ground take ground friction."""
    from snake_mj import build
    from snake_mj.robots.spec import robots
    from snake_mj.scenarios import catalog_names, load

    built = set()
    for name in catalog_names():
        sc = load(name)
        for engine in sc.engines:
            if (sc.robot_kind, engine) in built:
                continue
            plant = build.make_plant(sc, engine)
            built.add((sc.robot_kind, engine))
            assert isinstance(plant, Plant) and plant.kind == sc.robot_kind and plant.engine == engine
            assert isinstance(plant, GroundFrictionPlant) == (sc.robot_kind == "planar")
            assert hasattr(plant, "set_ground_friction") == (sc.robot_kind == "planar")
    assert built == {(kind, engine) for kind, spec in robots().items() for engine in spec.plants}
    assert MujocoPlanarPlant.coulomb
