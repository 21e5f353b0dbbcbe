"""The VHC controllers' control step as one compiled kernel (``kernels = "numba"``): the constraint
terms (book eqs. 1.29-1.38), f2 (eq. 1.37), the head-angle and velocity inputs, either C1's laws
(1.40, 1.45; ``mode`` 0) or the sliding-mode law of C2/C3 (2.10-2.15; ``mode`` 1), and the
body-shape torque (1.31) in one call, so that a control step crosses from Python to compiled code
once instead of four or more times (the crossings, not the arithmetic, were most of its cost).

The arithmetic of the laws is that of :mod:`controllers.laws`; the constraint terms and the
torque are :func:`snake_mj.analytic._constraint_kernels.constraint_kernel` and
:func:`snake_mj.analytic._constraint_kernels.torque_kernel`. ``tests/test_fast_kernels.py``
checks the kernel against the numpy path of C1 and C8 (1e-9).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from snake_mj.analytic._constraint_kernels import constraint_inline, torque_inline
from snake_mj.analytic._layout import F2, PSI1, PSI2, PSI3, PSI4, PSI5, PSI6, PSI7, SHAPE, VN, VT, H


# error_model numpy: the inlined kernels' (a division by ψ3 = 0 gives inf, then the loop's non-finite
# torque check, instead of an exception)
@numba.njit(cache=True, error_model="numpy")
def c1_kernel(theta, theta_dot, p_dot, prm, lam, lam_dot, phi0, phi0_dot, ref, loads, want_psi, manifold_f2, mode,
              tau_out, h_out):
    """One step. ``prm`` = [c_t, c_n, α, δ, T_e, gains (8), b (n − 1), cst] (:func:`c1_params`);
    (λ, λ̇, φ0, φ̇0) the compensator; ``ref`` = (θ_ref, θ̇_ref, v_ref, v̇_ref, θ̈_ref); ``loads``
    empty (the model's ground friction) or [F_x; F_y; τ_e]; ``gains`` = (ε, k_n, k1, k2, K_z, K_λ,
    K_P, K_D) for ``mode`` 0 (C1), (K_n, K_v, η, φ_b, 0, 0, K_P, K_D) for ``mode`` 1 (sliding mode;
    φ_b = 0: sign(σ)). Writes τ into ``tau_out`` and h into ``h_out`` (n − 1 each) and returns
    (u_λ, u_φ0, ψ3, σ_1, σ_2, λ, λ̇, φ0, φ̇0 advanced over the period) (σ = 0 in mode 0; the
    advance is :meth:`controllers.base.Compensator.advance`, operation for operation). The
    constants travel in one array, the arrays out through buffers the caller allocates: every
    argument of a compiled call costs its unboxing, and boxing a returned array costs more than
    allocating it in Python."""
    n = theta.shape[0]
    ct, cn, alpha, delta, dt = prm[0], prm[1], prm[2], prm[3], prm[4]
    gains = prm[5:13]
    b = prm[13 : 13 + n - 1]
    cst = prm[13 + n - 1 :]
    KP, KD = gains[6], gains[7]
    M, W, v = constraint_inline(theta, theta_dot, p_dot, cst, ct, cn, alpha, delta, lam, lam_dot, phi0, phi0_dot,
                                loads, want_psi)
    psi3, vt, vn, f2 = v[n + PSI3], v[n + VT], v[n + VN], v[n + F2]  # scal = (ψ1, ψ2, ψ3, v_t, v_n, f2, f3)
    thn, thn_dot = theta[n - 1], theta_dot[n - 1]
    if want_psi and manifold_f2:  # eq. 1.37 on the manifold: p̈ = Ψ4 ṗ + ψ5 θ̇_n + ψ6 λ̇ + ψ7 φ̇0
        px = (v[n + PSI4] * p_dot[0] + v[n + PSI4 + 1] * p_dot[1] + v[n + PSI5] * thn_dot
              + v[n + PSI6] * lam_dot + v[n + PSI7] * phi0_dot)
        py = (v[n + PSI4 + 2] * p_dot[0] + v[n + PSI4 + 3] * p_dot[1] + v[n + PSI5 + 1] * thn_dot
              + v[n + PSI6 + 1] * lam_dot + v[n + PSI7 + 1] * phi0_dot)
        f2 = thn_dot * vn + math.cos(thn) * px + math.sin(thn) * py
    th_err = thn - ref[0]
    th_err_dot = thn_dot - ref[1]
    vt_err = vt - ref[2]
    s1 = s2 = 0.0
    if mode == 0:  # C1: head angle (1.40) and velocity (1.45)
        eps, kn, k1, k2, Kz, Klam = gains[0], gains[1], gains[2], gains[3], gains[4], gains[5]
        u_phi0 = -(th_err_dot + kn * th_err) / (eps * psi3) - k1 * phi0 - k2 * phi0_dot
        u_lam = -Kz * (lam_dot + Klam * vt_err) - Klam * (f2 - ref[3])
    else:  # sliding mode (2.10-2.15): u = −g_σ⁻¹ (f_σ + η sw(σ)), g_σ = [[ψ2, ψ3], [1, 0]]
        Kn, Kv, eta, phi_b = gains[0], gains[1], gains[2], gains[3]
        psi1, psi2 = v[n + PSI1], v[n + PSI2]
        s1 = th_err_dot + Kn * th_err
        s2 = lam_dot + Kv * vt_err
        r0 = psi1 - ref[4] + Kn * th_err_dot
        r1 = Kv * (f2 - ref[3])
        for i in range(2):
            si = s1 if i == 0 else s2
            sw = min(max(si / phi_b, -1.0), 1.0) if phi_b > 0 else np.sign(si)
            if i == 0:
                r0 += eta * sw
            else:
                r1 += eta * sw
        # g_σ⁻¹ = [[0, 1], [1/ψ3, −ψ2/ψ3]]
        u_lam = -r1
        u_phi0 = -(r0 - psi2 * r1) / psi3
    no_matrix = np.empty((0, 0))  # scalar K_P, K_D (a local: a global array costs an unpickle per call)
    tau = torque_inline(M, v, b, lam_dot, u_lam, u_phi0, KP, KD, no_matrix, no_matrix, False)
    o = n + SHAPE + H * (n - 1)
    for i in range(n - 1):
        tau_out[i] = tau[i]
        h_out[i] = v[o + i]
    # Compensator.advance: x += ẋ Te + ½ u Te², ẋ += u Te
    lam_n = lam + (lam_dot * dt + 0.5 * u_lam * dt * dt)
    lam_dot_n = lam_dot + u_lam * dt
    phi0_n = phi0 + (phi0_dot * dt + 0.5 * u_phi0 * dt * dt)
    phi0_dot_n = phi0_dot + u_phi0 * dt
    return u_lam, u_phi0, psi3, s1, s2, lam_n, lam_dot_n, phi0_n, phi0_dot_n


GAINS = slice(5, 13)
"""Where the gains sit in ``prm`` (η, switching gain of mode 1, at GAINS.start + 2)."""


def c1_params(ct: float, cn: float, alpha: float, delta: float, dt: float, gains, b: np.ndarray,
              cst: np.ndarray) -> np.ndarray:
    """The constant argument ``prm`` of :func:`c1_kernel`."""
    return np.concatenate(([ct, cn, alpha, delta, dt], np.asarray(gains, dtype=float), np.asarray(b, dtype=float),
                           np.asarray(cst, dtype=float)))


__all__ = ["GAINS", "c1_kernel", "c1_params"]
