"""The wheeled mobile robot of book §5.2: the kinematics (eq. 5.3), the flatness law (eq. 5.15)
by its closed-loop error dynamics (eq. 5.16) and its singular band (eqs. 5.17-5.18), the book's
tracking results (Figs. 5.2-5.7) on both engines, and the engines against each other open loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from controllers.base import ControlContext
from controllers.wmr import WMRFlatController, WMRFlatParams
from snake_mj.api import simulate
from snake_mj.errors import ScenarioError
from snake_mj.outputs.metrics import compute
from snake_mj.robots.wmr.model import (
    PoseReference,
    WMRParams,
    initial_pose,
    pose_reference,
    posture_error,
    saturate_inputs,
    unicycle_step,
    wheel_speeds,
)
from snake_mj.robots.wmr.plant import AnalyticWMRPlant
from snake_mj.robots.wmr.task import SETTLE_BOUND_M
from snake_mj.scenarios import load
from snake_mj.state import BookState

RNG = np.random.default_rng(11)


def _error_rates(ref: PoseReference, e: np.ndarray, v: float, w: float) -> np.ndarray:
    """ė of the posture-error model (book eq. 5.7) with the inputs (v, ω)."""
    ex, ey, eth = e
    return np.array([ref.v * math.cos(eth) - v + ey * w, ref.v * math.sin(eth) - ex * w, ref.omega - w])


def _controller(**kw) -> WMRFlatController:
    return WMRFlatController(ControlContext(None, None, 1e-3, model=WMRParams()), WMRFlatParams(**kw))


def test_flatness_law_gives_the_linear_error_dynamics() -> None:
    """Eq. 5.15 in eq. 5.7: Ḟ = A_c F exactly (eq. 5.16), A_c = −[[2, 3], [−2, 7]] (eigenvalues
    −4, −5), at random errors and references with |F1| ≥ ε."""
    ctrl = _controller()
    Ac = ctrl.params.ac
    assert sorted(np.linalg.eigvals(Ac).real) == pytest.approx([-5.0, -4.0])
    for _ in range(50):
        ref = PoseReference(0.0, 0.0, 0.0, float(RNG.uniform(0.05, 0.5)), float(RNG.uniform(-1, 1)))
        e = np.array([RNG.choice([-1, 1]) * RNG.uniform(1e-3, 0.5), RNG.uniform(-0.5, 0.5), RNG.uniform(-1, 1)])
        v, w, band = ctrl.inputs(ref, *e)
        assert not band
        np.testing.assert_allclose(_error_rates(ref, e, v, w)[:2], Ac @ e[:2], rtol=1e-9, atol=1e-12)


def test_singular_band_inputs_are_the_negative_of_the_reference() -> None:
    """|F1| < ε (eq. 5.17): u_b = −u_r, so that Ḟ = (v_r, v_r sin e_θ) exactly as eq. 5.18 prints
    it, and F1 leaves the band on the side of forward motion whatever e_θ (Ḟ1 = v_r > 0)."""
    ctrl = _controller(eps=5e-4)
    ref = PoseReference(0.0, 0.0, 0.0, 0.3, -0.4)
    for eth in (0.2, 2.5, -3.0):
        e = np.array([2e-4, 0.05, eth])
        v, w, band = ctrl.inputs(ref, *e)
        assert band and v == pytest.approx(0.3 * (math.cos(eth) - 1.0), abs=1e-15)
        assert w == pytest.approx(0.0, abs=1e-15)
        np.testing.assert_allclose(_error_rates(ref, e, v, w)[:2], [0.3, 0.3 * math.sin(eth)], atol=1e-15)


def test_exact_unicycle_step_matches_dop853() -> None:
    """The analytic plant's period (an exact arc) against DOP853 on eq. 5.3."""
    for v, w in ((0.3, 0.0), (0.2, 1.5), (-0.1, -4.0), (0.0, 2.0)):
        x0 = np.array([0.2, -0.1, 0.7])
        sol = solve_ivp(
            lambda t, x, v=v, w=w: [v * math.cos(x[2]), v * math.sin(x[2]), w],
            (0, 0.5),
            x0,
            method="DOP853",
            rtol=1e-12,
            atol=1e-12,
        )
        np.testing.assert_allclose(unicycle_step(x0, v, w, 0.5), sol.y[:, -1], atol=1e-10)


def test_posture_error_inverts_the_initial_pose() -> None:
    """Eq. 5.6 applied to the pose built from F(0) gives F(0) back."""
    for traj in ("circle", "cubic"):
        ref = pose_reference(traj, 0.0)
        s = initial_pose(ref, 0.1, 0.2, 0.3)
        np.testing.assert_allclose(posture_error(ref, s.p, float(s.theta[0])), (0.1, 0.2, 0.3), atol=1e-14)


def test_reference_inputs_are_the_trajectory_derivatives() -> None:
    """v_r, ω_r against finite differences of (x_r, y_r) and θ_r (circle: v_r = 0.4, ω_r = −0.4)."""
    r = pose_reference("circle", 3.0)
    assert (r.v, r.omega) == pytest.approx((0.4, -0.4))
    h = 1e-5
    for t in (1.0, 7.5, 13.0):
        a, b, c = (pose_reference("cubic", t + d) for d in (-h, 0.0, h))
        assert b.v == pytest.approx(math.hypot(c.x - a.x, c.y - a.y) / (2 * h), rel=1e-7)
        assert b.omega == pytest.approx(math.remainder(c.theta - a.theta, 2 * math.pi) / (2 * h), rel=1e-5)


def test_wheel_speed_limit_keeps_what_the_wheels_can_do() -> None:
    p = WMRParams(max_wheel_speed=20.0)
    u = np.array([0.3, 1.0])  # wheels (12.5, 7.5) rad/s: inside the limit, unchanged
    assert np.array_equal(saturate_inputs(p, u), u)
    sat = saturate_inputs(p, np.array([1.0, 4.0]))  # wheels (43.3, 23.3): the right one clips at 20
    assert wheel_speeds(p, *sat) == pytest.approx((20.0, 20.0))


@pytest.mark.parametrize("traj", ["circle", "cubic"])
def test_figs_5_2_to_5_7_errors_converge_on_the_analytic_model(traj: str) -> None:
    """Book Figs. 5.3-5.7: from F(0) = (0.1, 0.2) the errors converge to a small bound (UUB:
    the band ±ε keeps them from zero); below 0.02 m within 20 s, as the issue asks."""
    m = compute(simulate(load(f"ex-wmr-{traj}"), "analytic"))
    assert m["status"] == "completed"
    assert m["final_position_error_m"] < SETTLE_BOUND_M
    assert m["max_position_error_after_settle_m"] < SETTLE_BOUND_M
    assert m["position_settle_time_s"] < 5.0
    # e_θ is not a flat output; the band's u_b = −u_r (eq. 5.18 as printed) leaves F1 on the side of
    # forward motion, so the robot faces its direction of travel on both references
    assert m["final_abs_heading_error_rad"] < 0.01 and m["max_abs_heading_error_after_settle_rad"] < 0.01


@pytest.mark.parametrize("traj", ["circle", "cubic"])
def test_mujoco_robot_tracks_too(traj: str) -> None:
    """On MuJoCo (servo lag, torque limit, slip) the same law still ends below the bound after
    its longer transient (measured: settled at 1.6 s circle, 4.9 s cubic)."""
    m = compute(simulate(load(f"ex-wmr-{traj}"), "mujoco"))
    assert m["status"] == "completed" and m["mujoco_warnings"] == 0
    assert m["final_position_error_m"] < SETTLE_BOUND_M


def test_engines_open_loop() -> None:
    """The MuJoCo robot against eq. 5.3 with the same held (v, ω) for 1 s: the speed is the
    commanded one within 2 % after the servo's start-up; the turn rate falls short by a few
    per cent (the wheels' contact patches scrub when turning: the servos hold their speed only
    to k_v (ω_cmd − ω) = the scrub torque) and the pose gap stays below 2 cm."""
    from snake_mj.robots.wmr.mujoco import MujocoWMRPlant

    p = WMRParams()
    s0 = BookState(np.array([0.3]), np.array([0.1, -0.2]), np.zeros(1), np.zeros(2))
    for u in ((0.2, 0.5), (0.4, -0.4)):
        a, m = AnalyticWMRPlant(p), MujocoWMRPlant(p)
        a.reset(s0)
        m.reset(s0)
        for _ in range(1000):
            a.step(np.array(u))
            m.step(np.array(u))
        sa, sm = a.observe(), m.observe()
        assert np.linalg.norm(sm.p_dot) == pytest.approx(u[0], rel=0.02)
        assert 0.85 * abs(u[1]) < abs(sm.theta_dot[0]) < abs(u[1])
        assert np.linalg.norm(sa.p - sm.p) < 0.02


@pytest.mark.parametrize("override,key", [("controller.a4=-7", "controller.a1..a4"),
                                          ("controller.eps=0", "controller.eps"),
                                          ("reference.trajectory=spiral", "reference.trajectory"),
                                          ("robot.track_m=-0.1", "robot.track_m"),
                                          ("initial.error_m=[0.1]", "initial.error_m")])
def test_bad_input_names_the_key(override: str, key: str) -> None:
    with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
        simulate(load("ex-wmr-circle", [override]), "analytic", duration_s=0.01)
