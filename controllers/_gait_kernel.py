"""The fixed-gait PD step as one compiled call (``kernels = "numba"``, ``torque_mode = "pd"``): the
serpenoid reference with its ramp and τ = kp_t (φ_ref − φ) + kd_t (φ̇_ref − φ̇) with φ = −D θ,
the operations of :meth:`controllers.gait.GaitController.reference` and its ``step`` in their
order. About twenty numpy calls on nine-element arrays were the whole cost of the step (their call
overhead, not their arithmetic: 28-33 µs a step measured by the bench); ``tests/test_fast_kernels.py``
checks the kernel against the numpy path."""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def gait_pd_kernel(t: float, theta: np.ndarray, theta_dot: np.ndarray, prm: np.ndarray, tau_out: np.ndarray,
                   h_out: np.ndarray, ref_out: np.ndarray) -> None:
    """``prm`` = [ω, δ, α, offset, ramp_s, kp_t, kd_t]; writes τ, h = φ − φ_ref and φ_ref (n − 1 each)."""
    w, delta, alpha, offset, ramp, kp, kd = prm[0], prm[1], prm[2], prm[3], prm[4], prm[5], prm[6]
    if ramp > 0 and t < ramp:
        a, a_dot = t / ramp, 1.0 / ramp
    else:
        a, a_dot = 1.0, 0.0
    for i in range(theta.shape[0] - 1):
        arg = w * t + i * delta
        s, c = alpha * math.sin(arg), alpha * math.cos(arg)
        ref = a * s + offset
        ref_dot = a * w * c + a_dot * s
        err = ref - (theta[i] - theta[i + 1])  # φ_i = −(θ_{i+1} − θ_i)
        err_dot = ref_dot - (theta_dot[i] - theta_dot[i + 1])
        tau_out[i] = kp * err + kd * err_dot
        h_out[i] = -err
        ref_out[i] = ref


__all__ = ["gait_pd_kernel"]
