"""Shared fixtures: seeded random states for the identity tests."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261212)


def random_state(rng: np.random.Generator, n: int, spread: float = 0.6) -> np.ndarray:
    """A random flat state (θ, p, θ̇, ṗ) with moderate rates."""
    theta = rng.uniform(-np.pi, np.pi) + np.cumsum(rng.uniform(-spread, spread, n))
    return np.concatenate([theta, rng.normal(size=2), rng.normal(scale=0.8, size=n), rng.normal(scale=0.1, size=2)])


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
