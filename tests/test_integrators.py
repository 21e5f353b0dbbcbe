"""Fixed-step RK4 against DOP853 (scipy solve_ivp), for held-torque gaits (book eq. 1.8)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from snake_mj.analytic import PlanarModel, fast
from snake_mj.integrate import rk4_hold, stable_substeps
from snake_mj.params import GroundFriction, RobotParams
from snake_mj.robots.snake.plant.analytic import AnalyticPlanarPlant, AnalyticPlant
from snake_mj.state import BookState

DT = 1e-3


def pd_serpenoid(t: float, x: np.ndarray, n: int, kp: float = 20.0, kd: float = 0.5) -> np.ndarray:
    """Joint PD on α = 30°, δ = 72°, ω = 1 rad/s with a 2 s ramp, saturated at 7 N m."""
    i = np.arange(n - 1)
    ramp = min(t / 2.0, 1.0)
    ref = ramp * np.radians(30) * np.sin(t + i * np.radians(72))
    ref_dot = ramp * np.radians(30) * np.cos(t + i * np.radians(72))
    phi, phi_dot = -np.diff(x[:n]), -np.diff(x[n + 2 : 2 * n + 2])
    return np.clip(kp * (ref - phi) + kd * (ref_dot - phi_dot), -7, 7)


def run_fixed(plant: AnalyticPlant, seconds: float) -> tuple[np.ndarray, list[np.ndarray]]:
    n = plant.n
    plant.reset(BookState.straight(n))
    taus, cm = [], []
    for k in range(int(round(seconds / DT))):
        x = plant.observe().to_vector()
        taus.append(plant.step(pd_serpenoid(k * DT, x, n)))
        cm.append(plant.observe().p)
    return np.array(cm), taus


def replay_dop853(model: PlanarModel, taus, coef=None) -> np.ndarray:
    """Integrate the same held-torque sequence period by period with DOP853 at rtol 1e-10, on the
    compiled right-hand side (``fast.planar_rhs``, 30× cheaper than the numpy one per call); every
    100th period it is checked against the numpy model's ``rhs`` (book eq. 1.8) at that state, to
    1e-10 of its largest component, so that the reference is still the numpy model's."""
    x = BookState.straight(model.n).to_vector()
    n, cm = model.n, []
    for k, tau in enumerate(taus):
        if k % 100 == 0:
            want = model.rhs(x, tau, coef)
            gap = np.max(np.abs(fast.planar_rhs(model, x, tau, coef=coef) - want)) / (np.max(np.abs(want)) or 1.0)
            assert gap < 1e-10, (k, gap)  # measured ≤ 5.7e-12 (the stiff Coulomb law amplifies rounding)
        sol = solve_ivp(lambda t, y, tau=tau: fast.planar_rhs(model, y, tau, coef=coef), (0.0, DT), x,
                        method="DOP853", rtol=1e-10, atol=1e-12, first_step=DT)
        x = sol.y[:, -1]
        cm.append(x[n : n + 2].copy())
    return np.array(cm)


@pytest.mark.slow
def test_viscous_rk4_one_step_per_period_matches_dop853() -> None:
    """20 s of a held-torque serpenoid: RK4 (1 step / 1 ms) CM error < 1e-4 m vs DOP853."""
    model = PlanarModel(RobotParams(), GroundFriction(ct=0.5, cn=3.0))
    plant = AnalyticPlanarPlant(model, DT, substeps=1)
    cm, taus = run_fixed(plant, 20.0)
    ref = replay_dop853(model, taus)
    assert np.linalg.norm(ref[-1]) > 0.3  # the gait really moves the snake
    err = np.max(np.linalg.norm(cm - ref, axis=1))
    assert err < 1e-4


def test_substeps_for_stiff_coulomb() -> None:
    """The Coulomb rate μ_n² g / ε_v (≈ 3.5e4 1/s) needs ~19 RK4 substeps per ms."""
    model = PlanarModel(RobotParams(), GroundFriction(law="coulomb", mu_t=0.1, mu_n=0.6, eps_v=1e-4))
    rate = model.stiffness_rate()
    assert rate == pytest.approx(0.6**2 * 9.81 / 1e-4)
    assert stable_substeps(rate, DT) == 19
    assert AnalyticPlanarPlant(model, DT).substeps == 19


@pytest.mark.slow
def test_coulomb_auto_substeps_stable_and_accurate() -> None:
    """With auto substeps, RK4 on the stiff Coulomb law tracks DOP853; with one step per period
    it is unstable near stick (h·rate ≈ 35 ≫ 2.8) and ends in a bounded chatter far from the
    reference (measured: 4.5 mm CM error after 1.5 s against 1.6 cm travelled)."""
    model = PlanarModel(RobotParams(), GroundFriction(law="coulomb", eps_v=1e-4))
    coef = (0.1, 0.6)
    plant = AnalyticPlanarPlant(model, DT)
    plant.set_ground_friction(0.5, 3.0)  # κ = 0.2 → μ = (0.1, 0.6)
    assert plant.coefficients == pytest.approx(coef)
    cm, taus = run_fixed(plant, 1.5)
    ref = replay_dop853(model, taus, coef)
    assert np.linalg.norm(ref[-1]) > 1e-3
    assert np.max(np.linalg.norm(cm - ref, axis=1)) < 1e-5
    one = AnalyticPlanarPlant(model, DT, substeps=1)
    one.set_ground_friction(0.5, 3.0)
    cm1, taus1 = run_fixed(one, 1.5)
    ref1 = replay_dop853(model, taus1, coef)
    assert np.max(np.linalg.norm(cm1 - ref1, axis=1)) > 0.1 * np.linalg.norm(ref1[-1])


def test_rk4_is_fourth_order() -> None:
    """Halving the step reduces the one-period error by ≈ 16 (linear test ẋ = A x)."""
    A = np.array([[0.0, 1.0], [-40.0, -0.5]])
    def exact(t):
        return solve_ivp(lambda s, y: A @ y, (0, t), [1.0, 0.0], method="DOP853", rtol=1e-13, atol=1e-14).y[:, -1]
    e = [np.linalg.norm(rk4_hold(lambda y: A @ y, np.array([1.0, 0.0]), 0.2, k) - exact(0.2)) for k in (16, 32)]
    assert 14 < e[0] / e[1] < 19
