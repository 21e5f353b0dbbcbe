"""Integrators for the analytic models.

- :func:`rk4_hold`: classical fixed-step RK4 over one control period with the torque held,
  split into ``substeps`` equal steps (the hot path of the analytic plant).
- :func:`stable_substeps`: the substep count that keeps RK4 stable for a stiffness rate.
- :func:`reference_solution`: adaptive high-accuracy integration (scipy ``solve_ivp``,
  DOP853) used by the tests to measure the fixed-step error.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

Rhs = Callable[[np.ndarray], np.ndarray]

RK4_REAL_AXIS_LIMIT = 2.785
"""Stability limit of classical RK4 on the negative real axis (h·|λ| ≤ 2.785)."""
SUBSTEPS_MAX = 1000
"""Most RK4 substeps per control period, given or picked for stability: 1 µs steps at the 1 ms
control period (the catalog needs at most about 20, the Coulomb law at ε_v = 1e-4 m/s). A model
stiffer than that (friction or wall stiffness many orders above the book's, a tiny ε_v or mass)
would make a 0.1 s run take minutes; it is refused instead."""


def rk4_hold(f: Rhs, x: np.ndarray, dt: float, substeps: int = 1) -> np.ndarray:
    """Advance ẋ = f(x) (inputs held constant) by dt with ``substeps`` RK4 steps.

    Args:
        f: autonomous right-hand side (the torque and friction are captured in it).
        x: state at the start of the period.
        dt: the control period (s).
        substeps: number of equal RK4 steps (≥ 1).
    """
    if substeps < 1:
        raise ValueError(f"substeps = {substeps!r}: must be >= 1")
    h = dt / substeps
    for _ in range(substeps):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


STABLE_SAFETY = 0.7
"""The default safety factor of :func:`stable_substeps` (a fraction of RK4's real-axis limit)."""


def stable_substeps(rate: float, dt: float, safety: float = STABLE_SAFETY) -> int:
    """Smallest substep count with h·rate ≤ safety × 2.785 (RK4's real-axis stability limit).

    The Coulomb friction law is stiff when its regularization ε_v is small (rate ≈ μ_n² g/ε_v,
    about 3.5e4 1/s for μ_n = 0.6 and ε_v = 1e-4 m/s): one step per millisecond would diverge.
    """
    if not (rate >= 0) or not math.isfinite(rate):
        raise ValueError(f"rate = {rate!r}: must be a finite non-negative number")
    return max(1, math.ceil(dt * rate / (safety * RK4_REAL_AXIS_LIMIT)))


def reference_solution(
    f: Callable[[float, np.ndarray], np.ndarray],
    x0: np.ndarray,
    t_eval: np.ndarray,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> np.ndarray:
    """High-accuracy solution of ẋ = f(t, x) at ``t_eval`` with DOP853 (rows = times)."""
    from scipy.integrate import solve_ivp

    sol = solve_ivp(f, (float(t_eval[0]), float(t_eval[-1])), x0, method="DOP853",
                    t_eval=t_eval, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"reference integration failed: {sol.message}")
    return sol.y.T
