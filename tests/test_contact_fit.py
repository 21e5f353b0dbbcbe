"""The channel wall fit (book eqs. 6.8-6.10 through MuJoCo's soft contact) is well posed and its
shipped constants are what a refit on any machine gives (issue 16)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from snake_mj.params import ChannelParams
from snake_mj.robots.snake import contact_fit
from snake_mj.robots.snake.contact_fit import (
    FIT_RANGE_M,
    FIT_SPAN_M,
    TABLE_6_1_FIT,
    TABLE_6_1_GATE,
    fit_wall_softness,
    mujoco_static_force,
    target_force,
    wall_fit,
    wall_softness,
)

CONSTANT_RTOL = 1e-6
"""Refit vs the shipped constants (8 digits; a refit moves by about 2e-9 between machines)."""


def _params(f: contact_fit.WallFit) -> np.ndarray:
    return np.array([f.k_per_c, f.d0_ratio, f.width_m])


def test_refit_reproduces_the_shipped_constants() -> None:
    f = fit_wall_softness(*TABLE_6_1_GATE)
    np.testing.assert_allclose(_params(f), _params(TABLE_6_1_FIT), rtol=CONSTANT_RTOL)
    assert f.max_rel_error == pytest.approx(TABLE_6_1_FIT.max_rel_error, abs=1e-4)
    assert f.max_rel_error < 0.03  # the guaranteed range is tested at 10 % against MuJoCo itself


def test_fit_is_unique_under_perturbed_inputs() -> None:
    """Target samples perturbed at 1e-12 relative move the fit only at the optimizer's tolerance
    (measured ≤ 2.3e-9); the old five-parameter fit moved d0 by 2-9 % under the same perturbation."""
    base = _params(fit_wall_softness())
    for seed in range(4):
        noise = 1e-12 * np.random.default_rng(seed).standard_normal(80)
        moved = _params(fit_wall_softness(relative_perturbation=noise))
        np.testing.assert_allclose(moved, base, rtol=1e-7)


def test_fit_jacobian_has_full_rank() -> None:
    """The degeneracy is gone: the log-force sensitivities to (log k, d0/d_max, log width) on the
    fitted span are linearly independent (condition number measured 11)."""
    xs = np.geomspace(*FIT_SPAN_M, 80)
    f = TABLE_6_1_FIT

    def logf(p: np.ndarray) -> np.ndarray:
        fit = replace(f, k_per_c=float(np.exp(p[0])), d0_ratio=float(p[1]), width_m=float(np.exp(p[2])))
        return np.log(mujoco_static_force(xs, fit.k_per_c, fit.solimp))

    p0 = np.array([np.log(f.k_per_c), f.d0_ratio, np.log(f.width_m)])
    J = np.column_stack(
        [(logf(p0 + h * e) - logf(p0 - h * e)) / (2 * h) for e, h in zip(np.eye(3), (1e-6, 1e-7, 1e-6), strict=True)]
    )
    s = np.linalg.svd(J, compute_uv=False)
    assert s[-1] / s[0] > 1e-2


def test_static_force_follows_the_book_law() -> None:
    """k(c) = (k/c) c: the fit holds for any modulus, Poisson ratio and curvature (only the gate
    r_rub, k_con needs a refit); within 2.5 % on 0.2-3 mm."""
    xs = np.geomspace(*FIT_RANGE_M, 30)
    for ch in (ChannelParams(), ChannelParams(modulus=0.2e6, poisson=0.3, a=0.03)):
        (k, _), si = wall_softness(ch, scheduled=False)
        np.testing.assert_allclose(mujoco_static_force(xs, -k, si), target_force(xs, ch), rtol=0.025)


def test_scheduled_plant_needs_no_fit(monkeypatch: pytest.MonkeyPatch) -> None:
    """The default (scheduled) channel builds without fitting, even for another gate; the
    unscheduled option fits once per gate (cached) and the Table 6.1 gate uses the constants."""
    calls = []
    real = contact_fit.fit_wall_softness
    monkeypatch.setattr(contact_fit, "fit_wall_softness", lambda *a, **k: calls.append(a) or real(*a, **k))
    contact_fit._wall_fit_for.cache_clear()
    other = ChannelParams(r_rub=2e-3, k_con=500.0)
    wall_softness(other, scheduled=True)
    wall_softness(ChannelParams(), scheduled=False)
    assert calls == []
    fit = wall_fit(other)
    wall_fit(other)
    assert calls == [(2e-3, 500.0)]
    xs = np.geomspace(*FIT_RANGE_M, 20)
    np.testing.assert_allclose(mujoco_static_force(xs, fit.stiffness(other), fit.solimp), target_force(xs, other),
                               rtol=0.10)
    contact_fit._wall_fit_for.cache_clear()
