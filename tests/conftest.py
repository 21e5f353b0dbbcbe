"""Shared fixtures: seeded random states for the identity tests, and measurements as the loop hands them."""

from __future__ import annotations

import numpy as np
import pytest

from snake_mj.protocol import Measurement, Reference


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261212)


def random_state(rng: np.random.Generator, n: int, spread: float = 0.6) -> np.ndarray:
    """A random flat state (θ, p, θ̇, ṗ) with moderate rates."""
    theta = rng.uniform(-np.pi, np.pi) + np.cumsum(rng.uniform(-spread, spread, n))
    return np.concatenate([theta, rng.normal(size=2), rng.normal(scale=0.8, size=n), rng.normal(scale=0.1, size=2)])


def loop_measurement(t: float, theta, theta_dot, p, p_dot, tau_applied=None,
                     reference: Reference | None = None) -> Measurement:
    """A :class:`Measurement` as :func:`snake_mj.runner.run_loop` hands it to a controller: its state
    arrays read-only (copies), as the snake plants' observed state is (views of one read-only flat
    state on both engines). A compiled step then runs the argument types of a run, which
    ``snake-mj compile`` caches, instead of compiling its own for writable arrays (C4's
    ``tdc_kernel`` alone: 14 s on a fresh clone)."""
    def ro(a):
        a = np.array(a, dtype=float)
        a.setflags(write=False)
        return a

    return Measurement(t, ro(theta), ro(theta_dot), ro(p), ro(p_dot), tau_applied, reference)


@pytest.fixture
def failing_controller(tmp_path):
    """A user controller file whose ``step`` raises (``str(path) + ":Bad"`` is its kind)."""
    path = tmp_path / "bad.py"
    path.write_text("""
from dataclasses import dataclass
from controllers import Controller

@dataclass(frozen=True)
class P:
    pass

class Bad(Controller):
    kind = "bad"
    Params = P
    def reset(self):
        pass
    def step(self, meas):
        raise ValueError("broken on purpose")
""")
    return path
