"""Small compiled helpers of the control loop and the analytic plants (numba, on-disk cache).

They replace a handful of numpy calls on 10-element arrays per control step, whose cost is call
overhead (measured: the loop's per-step bookkeeping took 35 µs in numpy, the state check 20 µs).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from snake_mj.analytic.fast import rk4_hold_chain


@numba.njit(cache=True)
def state_status(x: np.ndarray, n: int, max_rate: float, max_speed: float) -> tuple[int, float]:
    """Check a flat book state (θ, p, θ̇, ṗ): (0, 0) when sound; (1, index) for the first
    non-finite entry; (2, max |θ̇|) over ``max_rate``; (3, |ṗ|) over ``max_speed``."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return 1, float(i)
    rate = 0.0
    for i in range(n + 2, 2 * n + 2):
        rate = max(rate, abs(x[i]))
    if rate > max_rate:
        return 2, rate
    speed = math.hypot(x[2 * n + 2], x[2 * n + 3])
    if speed > max_speed:
        return 3, speed
    return 0, 0.0


@numba.njit(cache=True)
def step_totals(applied: np.ndarray, tau_cmd: np.ndarray, theta_dot: np.ndarray,
                limit: float) -> tuple[float, int, int, float]:
    """Per-step bookkeeping of the loop: (|τ·φ̇| with φ̇ = D θ̇, any joint over the limit, how
    many, ‖τ_applied‖)."""
    power = 0.0
    norm2 = 0.0
    over = 0
    for i in range(applied.shape[0]):
        power += applied[i] * (theta_dot[i] - theta_dot[i + 1])
        norm2 += applied[i] * applied[i]
        if abs(tau_cmd[i]) > limit:
            over += 1
    return abs(power), int(over > 0), over, math.sqrt(norm2)


@numba.njit(cache=True)
def first_nonfinite(a: np.ndarray) -> int:
    """Index of the first non-finite entry of a 1-d array, −1 when all are finite."""
    for i in range(a.shape[0]):
        if not math.isfinite(a[i]):
            return i
    return -1


@numba.njit(cache=True)
def clip(a: np.ndarray, limit: float) -> np.ndarray:
    """min(max(a, −limit), limit) elementwise (NaN stays NaN), a new array."""
    out = np.empty_like(a)
    for i in range(a.shape[0]):
        v = a[i]
        out[i] = -limit if v < -limit else (limit if v > limit else v)
    return out


@numba.njit(cache=True)
def chain_read(qpos: np.ndarray, qvel: np.ndarray, q_phi: np.ndarray, v_phi: np.ndarray, q_root: np.ndarray,
               v_root: np.ndarray, lNt: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The book state (θ, p, θ̇, ṗ) of a MuJoCo snake: θ_i = θ_n + Σ_{j ≥ i} φ_j (hinges), the CM
    from the head link's (book eq. 1.3 inverted). ``q_root``/``v_root``: addresses of x, y, yaw;
    ``lNt``: l times the head's row of Nᵀ."""
    n = lNt.shape[0]
    theta = np.empty(n)
    theta_dot = np.empty(n)
    theta[n - 1] = qpos[q_root[2]]
    theta_dot[n - 1] = qvel[v_root[2]]
    acc = 0.0
    accd = 0.0
    for i in range(n - 2, -1, -1):
        acc += qpos[q_phi[i]]
        accd += qvel[v_phi[i]]
        theta[i] = theta[n - 1] + acc
        theta_dot[i] = theta_dot[n - 1] + accd
    sx = sy = svx = svy = 0.0
    for i in range(n):
        c, s = math.cos(theta[i]), math.sin(theta[i])
        sx += lNt[i] * c
        sy += lNt[i] * s
        svx += lNt[i] * s * theta_dot[i]
        svy += lNt[i] * c * theta_dot[i]
    p = np.array([qpos[q_root[0]] + sx, qpos[q_root[1]] + sy])
    p_dot = np.array([qvel[v_root[0]] - svx, qvel[v_root[1]] + svy])
    return theta, p, theta_dot, p_dot


@numba.njit(cache=True)
def weighted_bound(qpos: np.ndarray, qvel: np.ndarray, w: np.ndarray) -> bool:
    """Σ w_i |q̇_i| < 0.5 and Σ |q_i| finite (a sufficient test that a MuJoCo state is sound)."""
    s = 0.0
    for i in range(qvel.shape[0]):
        s += w[i] * abs(qvel[i])
    q = 0.0
    for i in range(qpos.shape[0]):
        q += abs(qpos[i])
    return s < 0.5 and q < 1e300


@numba.njit(cache=True)
def advance_checked(x: np.ndarray, tau: np.ndarray, limit: float, prm: np.ndarray, c1: float, c2: float, dt: float,
                    substeps: int, max_rate: float, max_speed: float):
    """One analytic-plant period in one call: saturate τ, the compiled RK4 of
    :func:`snake_mj.analytic.fast.rk4_hold_chain`, then :func:`state_status`.
    Returns (x(t + dt), τ applied, status code, value)."""
    t = clip(tau, limit)
    xn = rk4_hold_chain(x, t, prm, c1, c2, dt, substeps)
    code, v = state_status(xn, t.shape[0] + 1, max_rate, max_speed)
    return xn, t, code, v


__all__ = ["advance_checked", "chain_read", "weighted_bound", "clip", "first_nonfinite", "state_status", "step_totals"]
