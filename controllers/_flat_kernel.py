"""The flatness controllers' control step as one compiled kernel (``kernels = "numba"``): C6
(book eq. 5.38), C7 (eqs. 5.45-5.54) and C9 (C7 with the nominal channel loads, ch. 6).

One call evaluates the constraint terms (book eqs. 1.29-1.38,
:func:`snake_mj.analytic._constraint_kernels.constraint_kernel`; C9: with the nominal wall loads
and joint damping of eqs. 6.2-6.22 passed in, computed by numpy as C8 does, because a compiled
wall-load kernel agrees only to rounding and C9's runs on MuJoCo are chaotic enough for that to
move its divergence time), f2 (eq. 1.37, state or manifold form), the flat outputs (5.33-5.37),
the linear (5.38) or robust (5.52) law with the η0 adaptation (5.54), the two scalar rows of g_F
and the joint-acceleration torque τ = (D M⁻¹ Dᵀ)⁻¹ [φ̈ − D M⁻¹ bias]
(:func:`snake_mj.analytic._constraint_kernels.torque_kernel`), so that a control step crosses
from Python to compiled code once instead of three times with the Python laws in between (the
crossings, not the arithmetic, were most of the step's cost).

The arithmetic is that of :class:`controllers.flat.FlatController` line by line (the same
operations in the same order, bit for bit in the runs measured), except ‖F‖ and FᵀḞ, summed in
index order here (numpy's BLAS may block them): agreement to rounding. ``tests/test_flat.py``
checks the kernel against the numpy path (1e-9).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from snake_mj.analytic._constraint_kernels import constraint_kernel, torque_kernel
from snake_mj.analytic._layout import DDPHI, DPHI, F2, H_DOT, PSI1, PSI2, PSI3, PSI4, PSI5, PSI6, PSI7, SHAPE, VN, VT, H

# prm layout: [Ka1, Ka2, Kn1, Kn2, Kn+1, Kv, eps_F, delta, eta_bar1, eta_bar2, Te, c_t, c_n, α, δ, robust,
# manifold f2, want Ψ, (unused); b (n − 1); cst]
_NSCAL = 19


def flat_params(gains, dt: float, coef, alpha: float, delta: float, robust: bool, manifold: bool, want_psi: bool,
                b: np.ndarray, cst: np.ndarray) -> np.ndarray:
    """The constant argument ``prm`` of :func:`flat_kernel`. ``gains`` = (K_a1, K_a2, K_n1, K_n2,
    K_{n+1}, K_v, ε_F, δ, η̄_{0,1}, η̄_{0,2}) (the last four unused by C6)."""
    head = [*map(float, gains), float(dt), float(coef[0]), float(coef[1]), float(alpha), float(delta),
            float(robust), float(manifold), float(want_psi), 0.0]
    assert len(head) == _NSCAL
    return np.concatenate((np.array(head), np.asarray(b, dtype=float), np.asarray(cst, dtype=float)))


@numba.njit(cache=True)
def flat_kernel(theta, theta_dot, p_dot, prm, comp, ref, eta0, F_prev, has_prev, loads, out):
    """One step. ``comp`` = (λ, λ̇, φ0, φ̇0, λ̇²) (λ̇² from the caller: Python's ``**`` calls the C
    library's pow, which is not always the rounded product that compiled code uses);
    ``ref`` = (θ_ref, θ̇_ref, v_ref, v̇_ref, θ̈_ref);
    ``eta0`` and ``F_prev`` (n + 1; ``has_prev`` False on the first step: Ḟ = 0) the C7/C9
    adaptation state; ``loads`` empty (the planar model's ground friction) or C9's nominal
    [F_x; F_y; τ_e] (3n). Writes [τ (n − 1), h (n − 1), F (n + 1)] into ``out`` and returns
    (u_λ, u_φ0, ψ3, F_{n+1}, η0 of the next period)."""
    n = theta.shape[0]
    nj = n - 1
    Ka1, Ka2, Kn1, Kn2, Knp1, Kv = prm[0], prm[1], prm[2], prm[3], prm[4], prm[5]
    eps_F, dlt, eb1, eb2, dt = prm[6], prm[7], prm[8], prm[9], prm[10]
    ct, cn, alpha, delta = prm[11], prm[12], prm[13], prm[14]
    robust, manifold, want_psi = prm[15] != 0.0, prm[16] != 0.0, prm[17] != 0.0
    o = _NSCAL
    b = prm[o: o + nj]
    cst = prm[o + nj:]
    lam, lam_dot, phi0, phi0_dot = comp[0], comp[1], comp[2], comp[3]
    M, W, v = constraint_kernel(theta, theta_dot, p_dot, cst, ct, cn, alpha, delta, lam, lam_dot, phi0, phi0_dot,
                                loads, want_psi)
    psi1, psi2, psi3, vt, vn, f2 = v[n + PSI1], v[n + PSI2], v[n + PSI3], v[n + VT], v[n + VN], v[n + F2]
    thn, thn_dot = theta[nj], theta_dot[nj]
    if want_psi and manifold:  # eq. 1.37 on the manifold (as controllers.baseline.f2_of)
        px = (v[n + PSI4] * p_dot[0] + v[n + PSI4 + 1] * p_dot[1] + v[n + PSI5] * thn_dot
              + v[n + PSI6] * lam_dot + v[n + PSI7] * phi0_dot)
        py = (v[n + PSI4 + 2] * p_dot[0] + v[n + PSI4 + 3] * p_dot[1] + v[n + PSI5 + 1] * thn_dot
              + v[n + PSI6 + 1] * lam_dot + v[n + PSI7 + 1] * phi0_dot)
        f2 = thn_dot * vn + (math.cos(thn) * px + math.sin(thn) * py)
    oh = n + SHAPE
    h = v[oh + H * nj: oh + (H + 1) * nj]
    hd = v[oh + H_DOT * nj: oh + (H_DOT + 1) * nj]
    dPhi = v[oh + DPHI * nj: oh + (DPHI + 1) * nj]
    ddPhi = v[oh + DDPHI * nj: oh + (DDPHI + 1) * nj]
    # flat outputs (5.33-5.37)
    Fn = thn - ref[0]
    dFn = thn_dot - ref[1]
    Fv = Kv * (vt - ref[2]) + lam_dot
    F = out[2 * nj: 2 * nj + n + 1]
    want_h = np.empty(nj)
    eta_next = eta0
    if not robust:  # eq. 5.38
        for i in range(nj):
            want_h[i] = -Ka2 * h[i] - Ka1 * hd[i]
            F[i] = h[i]
        want_n = -Kn2 * Fn - Kn1 * dFn
        want_v = -Knp1 * Fv
        F[nj] = Fn
        F[n] = Fv
    else:  # eq. 5.52 on the filtered outputs, η0 by eq. 5.54
        for i in range(nj):
            F[i] = hd[i] + Ka1 * h[i]
        F[nj] = dFn + Kn1 * Fn
        F[n] = Fv
        sq = 0.0
        for i in range(n + 1):
            sq += F[i] * F[i]
        nF = math.sqrt(sq)
        den = nF if nF >= eps_F else eps_F  # sat(F) = F/‖F‖ or F/ε_F
        for i in range(nj):
            want_h[i] = (-(Ka2 * F[i]) - eta0 * (F[i] / den)) - Ka1 * hd[i]
        want_n = (-(Kn2 * F[nj]) - eta0 * (F[nj] / den)) - Kn1 * dFn
        want_v = -(Knp1 * F[n]) - eta0 * (F[n] / den)
        fdf = 0.0
        if has_prev:
            for i in range(n + 1):
                fdf += F[i] * ((F[i] - F_prev[i]) / dt)
        rate = eb1 if nF <= dlt else eb2
        if eta0 <= 0 or fdf > 0:
            eta_next = eta0 + rate * nF * dt
        else:
            eta_next = eta0 + -0.5 * rate * nF * dt
    # rows 3 and 2 of g_F (solve_flat), then row 1: φ̈ = Φ'' λ̇² + Φ' u_λ + b u_φ0 + want_h
    u_lam = want_v - Kv * (f2 - ref[3])
    u_phi0 = (want_n - (psi1 - ref[4]) - psi2 * u_lam) / psi3
    l2 = comp[4]
    bv = np.empty(n + nj)  # [bias; φ̈] for the joint-acceleration torque
    for i in range(n):
        bv[i] = v[i]
    for i in range(nj):
        bv[n + i] = ddPhi[i] * l2 + dPhi[i] * u_lam + b[i] * u_phi0 + want_h[i]
    no_matrix = np.empty((0, 0))
    tau = torque_kernel(M, bv, b, 0.0, 0.0, 0.0, 0.0, 0.0, no_matrix, no_matrix, True)
    for i in range(nj):
        out[i] = tau[i]
        out[nj + i] = h[i]
    return u_lam, u_phi0, psi3, Fv, eta_next


__all__ = ["flat_kernel", "flat_params"]
