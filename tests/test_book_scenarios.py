"""The book's scenarios on the analytic engine reproduce the book (issue 5).

- ``ch2-baseline`` for 300 s: the "existing method" of Figs. 2.4-2.11 — the CM path ends near
  (3.1, −1.1) m, ṽ_t settles near −0.04 m/s, λ̇ ≈ 0.45-0.5 rad/s, ‖h(0)‖ = 1.06 rad.
- ``ch6-channel`` for 60 s against Figs. 6.5-6.16 and an independent implementation of the channel model: the snake
  advances, stays between the walls, the CM follows a limit cycle of about 13 mm, λ̇ settles at
  k_λ |ṽ_t| (the velocity loop's steady error), ‖h‖ of 1e-2 to 5e-2 rad, torques of 12-21 N m.

Both long runs start together in two processes (module fixture) to halve the wall time.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from snake_mj.analytic import ChannelModel
from snake_mj.api import simulate
from snake_mj.scenarios import load


def _run(args: tuple[str, float]) -> dict[str, np.ndarray]:
    name, duration = args
    res = simulate(load(name, [f"duration_s={duration}"]), "analytic")
    assert res.status == "completed", res.reason
    return res.timeseries


@pytest.fixture(scope="module")
def book_runs() -> dict[str, dict[str, np.ndarray]]:
    jobs = [("ch2-baseline", 300.0), ("ch6-channel", 60.0)]
    with ProcessPoolExecutor(max_workers=2) as pool:
        return dict(zip([j[0] for j in jobs], pool.map(_run, jobs), strict=True))


@pytest.mark.slow
def test_ch2_baseline_reproduces_figs_2_4_to_2_11(book_runs) -> None:
    ts = book_runs["ch2-baseline"]
    t, p = ts["t"], ts["p"]
    settle = t >= 20.0
    assert np.linalg.norm(ts["h"][0]) == pytest.approx(1.06, abs=0.005)  # θ = 0 start, book Fig. 2.5
    assert p[-1, 0] == pytest.approx(3.1, abs=0.15)  # Fig. 2.4
    assert p[-1, 1] == pytest.approx(-1.1, abs=0.15)
    assert float(np.mean(ts["vt_error"][settle])) == pytest.approx(-0.04, abs=0.005)  # Fig. 2.7
    assert 0.45 <= float(np.nanmean(ts["lam_dot"][settle])) <= 0.50  # Fig. 2.8
    # heading is held (Fig. 2.9) while φ0 oscillates at the gait frequency and its mean decays (Fig. 2.10)
    assert float(np.sqrt(np.mean(ts["head_angle_error"][settle] ** 2))) < 0.02
    early, late = np.nanmean(ts["phi0"][(t >= 20) & (t < 100)]), np.nanmean(ts["phi0"][t >= 200])
    assert abs(late) < abs(early)


@pytest.mark.slow
def test_ch6_channel_advances_between_the_walls(book_runs) -> None:
    ts = book_runs["ch6-channel"]
    t, p = ts["t"], ts["p"]
    sc = load("ch6-channel")
    model = ChannelModel()
    d = sc["channel"]["width_m"]
    settle = t >= 20.0
    assert p[-1, 1] - p[0, 1] > 1.5  # advances along +Y
    gaps = []
    for th, pp in zip(ts["theta"][::10], p[::10], strict=True):
        Xl, Yl = model.link_positions(th, pp)
        xl, _, xr, _ = model.extreme_points(th, Xl, Yl)
        gaps.append(min(xl.min(), d - xr.max()))
    assert min(gaps) > -0.010  # virtual penetration of the soft walls stays under 10 mm
    vt = float(np.mean(ts["vt"][settle]))
    assert 0.02 < vt < 0.05  # an independent implementation: about 0.035 m/s (the book's v_ref = 0.07 is not reached)
    lam_dot = float(np.nanmean(ts["lam_dot"][settle]))
    assert lam_dot == pytest.approx(15.0 * abs(vt - 0.07), rel=0.1)  # λ̇ settles at k_λ |ṽ_t|
    amp = 0.5 * float(np.ptp(p[settle, 0]))
    assert 0.010 < amp < 0.016  # CM limit cycle across the channel: book 13 mm
    h = np.linalg.norm(ts["h"][settle], axis=1)
    assert 1e-2 < float(np.sqrt(np.nanmean(h**2))) < 5e-2
    tau = np.linalg.norm(ts["tau"][settle], axis=1)
    assert 12.0 < float(np.nanmean(tau)) < 21.0
    assert abs(float(np.mean(ts["head_angle_error"][settle]))) < 0.01
