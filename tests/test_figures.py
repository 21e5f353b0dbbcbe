"""The figures' one-draw save (:func:`snake_mj.outputs.figures._save`) writes the PNG bytes that
matplotlib's own ``tight_layout`` then ``savefig`` write, which draw a figure twice (the layout
engine that ``tight_layout`` leaves makes ``savefig`` draw once without rendering first)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.figure
import matplotlib.pyplot as plt
import numpy as np
import pytest

import snake_mj.outputs.figures as figures


def _two_draw_save(fig, path: Path, **savefig_kw):
    fig.tight_layout()
    assert fig.get_layout_engine() is not None  # what makes savefig draw twice; else the check is void
    fig.savefig(path, **savefig_kw)
    plt.close(fig)
    return path


@pytest.fixture
def draws(monkeypatch) -> list[int]:
    """One entry per matplotlib figure draw from here on."""
    seen: list[int] = []
    real_draw = matplotlib.figure.Figure.draw
    monkeypatch.setattr(matplotlib.figure.Figure, "draw", lambda fig, r: (seen.append(1), real_draw(fig, r))[1])
    return seen


def _pendulum_run() -> dict[str, np.ndarray]:
    t = np.linspace(0.0, 2.0, 201)
    theta = np.stack([0.25 * np.sin(2 * t), np.pi + 0.3 * np.cos(3 * t)], axis=1)
    return {"t": t, "vhc_error": 1e-3 * np.exp(-t) * np.sin(9 * t), "theta": theta,
            "tau": np.stack([2.0 * np.sin(5 * t)], axis=1), "p": np.zeros((t.size, 2))}


@pytest.mark.parametrize("dpi", [None, 110])
def test_one_draw_save_writes_matplotlibs_two_draw_bytes(tmp_path: Path, monkeypatch, draws, dpi) -> None:
    """Every kind of figure the runs write: a time plot with a legend and a reference line (the
    signal plots), and a three-axes book layout (the double pendulum's Figs. 1.3-1.4), at the
    style's dpi and at the board figures' 110."""
    run = _pendulum_run()
    signals = {"vhc_error": {"plot": True, "label": "e [rad]", "unit": "rad", "figure": "gait_frequency"},
               "tau": {"plot": True, "label": "‖τ‖ [N m]", "unit": "N m", "figure": "torque_norm"}}
    meta = {"style": "pendulum", "vhc_amplitude_rad": 0.25}
    if dpi is not None:
        real = figures._save
        monkeypatch.setattr(figures, "_save", lambda fig, path, **kw: real(fig, path, dpi=dpi, **kw))
    one = figures.write_figures([("a", run), ("b", {**run, "tau": 0.5 * run["tau"]})], tmp_path / "one", meta,
                                signals)
    assert len(draws) == len(one)  # one draw a figure
    monkeypatch.setattr(figures, "_save", lambda fig, path, **kw: _two_draw_save(
        fig, path, **({"dpi": dpi} if dpi is not None else {}), **kw))
    two = figures.write_figures([("a", run), ("b", {**run, "tau": 0.5 * run["tau"]})], tmp_path / "two", meta,
                                signals)
    assert len(draws) == 3 * len(one)  # matplotlib's path: two more a figure
    assert [p.name for p in one] == [p.name for p in two] == ["double_pendulum.png", "gait_frequency.png",
                                                              "torque_norm.png"]
    for a, b in zip(one, two, strict=True):
        assert a.read_bytes() == b.read_bytes(), a.name


@pytest.mark.parametrize("user_rc", [{"figure.autolayout": True}, {"figure.constrained_layout.use": True}])
def test_a_users_automatic_layout_does_not_lay_the_figures_out_again(tmp_path: Path, draws, user_rc) -> None:
    """A matplotlibrc asking for an automatic layout engine: the figures are still drawn once, with
    the bytes they have without it (the style turns the engines off)."""
    run = _pendulum_run()
    signals = {"tau": {"plot": True, "label": "‖τ‖ [N m]", "unit": "N m", "figure": "torque_norm"}}
    meta = {"style": "pendulum"}
    plain = figures.write_figures([("", run)], tmp_path / "plain", meta, signals)
    before = len(draws)
    with plt.rc_context(user_rc):
        made = figures.write_figures([("", run)], tmp_path / "user", meta, signals)
    assert len(draws) - before == len(made) == 2
    for a, b in zip(plain, made, strict=True):
        assert a.read_bytes() == b.read_bytes(), a.name
