"""The channel under the book's in-channel controller C8 (book §6.2, Figs. 6.5-6.16) on both engines.

Shortened versions of the chapter-6 checks (CI time): the full ones are 60 s over ten seeds and
the book's 300 s from the exact start (``snake-mj study ch6``, the docs' chapter-6 page). On the
plant before the applied wall law and the book's damping, seeds 2, 4 and 9 of channel-v1's
initial heading diverged within 2.2 s on MuJoCo (θ̇ > 1000 rad/s); they are the seeds here.
"""

from __future__ import annotations

import numpy as np
import pytest

from snake_mj import build
from snake_mj.outputs import metrics
from snake_mj.params import ChannelParams
from snake_mj.robots.snake.plant.analytic import AnalyticChannelPlant
from snake_mj.runner import run_loop
from snake_mj.scenarios import load
from snake_mj.state import BookState


def _run(engine: str, overrides: list[str]):
    sc = load("ch6-channel", overrides)
    return run_loop(build.assemble(sc, engine))


@pytest.mark.slow
@pytest.mark.parametrize("physics_dt", [1e-3, 2.5e-4])
@pytest.mark.parametrize("seed", [2, 4, 9])
def test_c8_survives_the_channel_v2_perturbation_on_mujoco(seed: int, physics_dt: float) -> None:
    """C8 on MuJoCo from channel-v3's initial heading (σ = 0.02 rad): past the first wall contacts
    (0.9 s) and the old divergence (2 s), every link inside the channel, no MuJoCo warning."""
    res = _run("mujoco", [f"seed={seed}", f"physics_dt_s={physics_dt}", "duration_s=4.0",
                          "perturb.initial_heading_sd_rad=0.02"])
    assert res.status == "completed", res.reason
    m = metrics.compute(res)
    assert m["all_links_inside"] is True
    assert m["max_wall_penetration_m"] < 0.015
    assert res.totals["warnings"] == 0
    assert float(np.nanmax(np.linalg.norm(res.timeseries["tau"], axis=1))) < 60.0  # no runaway torque


def _pressed_state(model, rng) -> np.ndarray:
    """A wavy snake with several links inside a wall's r_rub layer, moving."""
    n = model.n
    x = np.zeros(2 * n + 4)
    x[:n] = np.pi / 2 + 0.45 * np.sin(1.2 * np.arange(n) + 0.3)
    x[n] = model.channel.width / 2
    x[n + 2 : 2 * n + 2] = rng.normal(scale=0.5, size=n)
    x[2 * n + 2 :] = [0.0, 0.03]
    k = model.wall_contacts(x)
    assert np.sum(np.abs(k["N_l"]) + np.abs(k["N_r"]) > 0.1) >= 2
    return x


def test_ratchet_substeps_are_converged(rng) -> None:
    """The analytic channel's automatic substeps follow the wall law's stiffness: with the ratchet
    law (slope μ|N|/ε_slip) they rise far above the 4 of the book's law, and doubling them changes
    the state after 0.15 s by less than 1e-7 (measured 3e-9); the 4 that serve the book's law are
    off by 4e-4."""
    from snake_mj.analytic import ChannelModel
    from snake_mj.params import channel_robot

    model = ChannelModel(channel_robot(), ChannelParams(wall_law="ratchet"))
    x0 = _pressed_state(model, rng)
    tau = 0.5 * np.sin(np.arange(model.n - 1))
    finals = {}
    for label, scale in (("auto", 1), ("double", 2), ("four", 0)):
        plant = AnalyticChannelPlant(model, 1e-3, kernels="numba")
        plant.reset(BookState.from_vector(x0))
        counts = []
        for _ in range(150):
            if scale == 0:
                plant._substeps = 4
            else:
                plant._substeps *= scale
            counts.append(plant.substeps)
            plant.step(tau)
        finals[label] = plant.observe().to_vector()
        if label == "auto":
            assert max(counts) >= 40, counts[:5]
    assert np.max(np.abs(finals["double"] - finals["auto"])) < 1e-7
    assert np.max(np.abs(finals["four"] - finals["auto"])) > 1e-5


def test_book_law_needs_few_substeps_where_the_ratchet_needs_many(rng) -> None:
    """The book's wall law is mild (slope μ k_fric |N|): a few substeps per millisecond at pressed
    states (4 and 64 give the same 10 s run of C8 to 1e-10 m, measured), where the ratchet law
    (slope μ|N|/ε_slip) needs tens to hundreds."""
    from snake_mj.analytic import ChannelModel
    from snake_mj.params import channel_robot

    book = ChannelModel(channel_robot(), ChannelParams())
    ratchet = ChannelModel(channel_robot(), ChannelParams(wall_law="ratchet"))
    for _ in range(5):
        x = _pressed_state(book, rng)
        counts = []
        for model in (book, ratchet):
            plant = AnalyticChannelPlant(model, 1e-3)
            plant.reset(BookState.from_vector(x))
            counts.append(plant.substeps)
        assert 4 <= counts[0] <= 8 and counts[1] >= 10 * counts[0], counts


def _body_shape_loop_max_real(form: str, dmu: float, kp: float, kd: float) -> float:
    """Largest real part of the linearized body-shape error dynamics on the VHC manifold with a
    nominal damping μ̂_τ = μ_τ + Δμ (the law cancels Δμ too much): ḧ = −K_P h − K_D ḣ + Δμ D M⁻¹ B θ̇,
    B = I (link form, eq. 6.22) or DᵀD (joint form), θ̇ = (H + e c) ḣ with the head rate of zero
    angular momentum c = −eᵀMH/eᵀMe, at a serpenoid posture of the channel gait."""
    from snake_mj.analytic import ChannelModel

    m = ChannelModel()
    n, ops = m.n, m.ops
    theta = np.pi / 2 + 0.35 * np.sin(1.048 * np.arange(n))
    M = m.mass_matrix(theta)
    T = ops.H + np.outer(ops.e, -(ops.e @ M @ ops.H) / (ops.e @ M @ ops.e))
    B = np.eye(n) if form == "link" else ops.D.T @ ops.D
    A = ops.D @ np.linalg.solve(M, B @ T)
    z, one = np.zeros((n - 1, n - 1)), np.eye(n - 1)
    return float(np.max(np.linalg.eigvals(np.block([[z, one], [-kp * one, -kd * one + dmu * A]])).real))


def test_overestimated_damping_destabilizes_c8_in_both_forms_and_c9_only_in_the_joint_form() -> None:
    """The mechanism of Table 6.3's μ̂_τ = 0.45 against 0.4 (measured one parameter at a time, 60 s:
    C8 runs away with it alone on both engines, Ê, ν̂ or μ̂_fric alone do not; C9 runs with the
    book's damping and diverged with the joint form): the over-cancelled damping is a negative
    damping Δμ D M⁻¹ B on the body modes, whose fastest rate is about 18 1/s with the book's link
    form and 67 1/s with the joint form. C8's body-shape loop (K_P = K_D = 10, Table 6.2) has
    10 1/s of damping, C9's filtered outputs (K_a1 = K_a2 = 20, Table 6.4) 40 1/s."""
    c8, c9 = (10.0, 10.0), (400.0, 40.0)
    assert _body_shape_loop_max_real("link", 0.05, *c8) > 0 and _body_shape_loop_max_real("joint", 0.05, *c8) > 0
    assert _body_shape_loop_max_real("link", 0.05, *c9) < 0 < _body_shape_loop_max_real("joint", 0.05, *c9)
    for form in ("link", "joint"):  # an underestimate only adds damping
        assert _body_shape_loop_max_real(form, -0.05, *c8) < 0 and _body_shape_loop_max_real(form, -0.05, *c9) < 0
