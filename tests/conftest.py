"""Shared fixtures: seeded random states for the identity tests, and measurements as the loop hands them;
and the modules' order, the longest first."""

from __future__ import annotations

import numpy as np
import pytest

from snake_mj.protocol import Measurement, Reference

LONGEST_FIRST = ("test_compile_cache.py", "test_wheel.py", "test_executor_ray.py", "test_render.py",
                 "test_runner_cli.py", "test_bad_input.py", "test_docs_site.py", "test_study_claims.py",
                 "test_tdc.py", "test_learn.py", "test_integrators.py", "test_blocks.py", "test_tune.py",
                 "test_claims.py", "test_channel_kernels.py")
"""The modules whose tests take longest, longest first (their tests' own seconds, 61-15 s, in a run
of the test command on 2026-12-25); every other module after them, in collection order."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Runs the longest modules first. xdist hands each worker whole modules (``--dist loadfile``),
    in collection order with ``--no-loadscope-reorder`` (pyproject.toml); its own order (the most
    tests first) put the wheel's module, 4 tests and 65 s, 294 s into a 365 s run, and the other
    worker had nothing left to run for its last 43 s. Within a module the order is kept."""
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))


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
