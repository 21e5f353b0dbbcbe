"""The constraint-system terms and the body-shape torque, compiled (private).

Book eqs. 1.29-1.38 (:func:`constraint_kernel`) and eqs. 1.8, 1.31 (:func:`torque_kernel`); the
numpy reference is :mod:`snake_mj.analytic.constraint`. The constraint vector's layout is
:mod:`snake_mj.analytic._layout`'s.
"""

from __future__ import annotations

import math

import numpy as np

from snake_mj.analytic._chain_kernels import n_apply, nt_apply, planar_loads
from snake_mj.analytic._compile import jit, jit_inline, jit_inner
from snake_mj.analytic._layout import (
    DDPHI,
    DPHI,
    F2,
    F3,
    G_SIGMA,
    H_DOT,
    N_WORK,
    P_J,
    P_L,
    P_M,
    PDD,
    PHI,
    PSI1,
    PSI2,
    PSI3,
    PSI4,
    PSI5,
    SHAPE,
    VN,
    VT,
    H,
    vec_size,
)


def constraint_kernel(
    theta: np.ndarray,
    theta_dot: np.ndarray,
    p_dot: np.ndarray,
    cst: np.ndarray,
    ct: float,
    cn: float,
    alpha: float,
    delta: float,
    lam: float,
    lam_dot: float,
    phi0: float,
    phi0_dot: float,
    loads: np.ndarray,
    want_psi: bool,
):
    """Constraint-system quantities at one measured state (book eqs. 1.29-1.38).

    ``cst`` = ``prepare(model).cst``: [m l² V (n², row-major); b (n − 1); prm]. The loads are
    the ground friction of that PlanarModel (coefficients ct, cn) when ``loads`` is empty, else
    ``loads`` = [F_x; F_y; τ_e] (3n). ``want_psi`` adds Ψ4, ψ5, ψ6, ψ7 (eq. 1.37, viscous
    friction at the CM: pass it only for that case).

    Returns:
        (M, W, vec): M, W (n×n) and one flat vector, in this order: bias (n), p̈ (2),
        [ψ1, ψ2, ψ3, v_t, v_n, f2, f3] (7), g_sigma (4, row-major), Ψ4 (4, row-major), ψ5,
        ψ6, ψ7 (2 each), h, ḣ, Φ, Φ', Φ'' (n − 1 each). See :func:`vec_layout`.
    """
    n = theta.shape[0]
    nj = n - 1
    b = cst[n * n : n * n + nj]
    prm = cst[n * n + nj :]
    m = prm[P_M]
    l = prm[P_L]
    J = prm[P_J]
    work = np.empty(N_WORK * n)
    vec = np.empty(vec_size(n))
    c = work[0:n]
    s = work[n : 2 * n]
    Fx = work[2 * n : 3 * n]
    Fy = work[3 * n : 4 * n]
    te = work[4 * n : 5 * n]
    tmp = work[5 * n : 6 * n]
    tmp2 = work[6 * n : 7 * n]
    eM = work[7 * n : 8 * n]
    wv = work[8 * n : 9 * n]
    for i in range(n):
        c[i] = math.cos(theta[i])
        s[i] = math.sin(theta[i])
    # M = J I + m l² V∘cos(θ_i − θ_j), W = m l² V∘sin(θ_j − θ_i) (book eq. 1.8)
    M = np.empty((n, n))
    W = np.empty((n, n))
    for i in range(n):
        for j in range(i, n):
            v = cst[i * n + j]
            mij = v * (c[i] * c[j] + s[i] * s[j])
            wij = v * (s[j] * c[i] - c[j] * s[i])
            M[i, j] = mij
            M[j, i] = mij
            W[i, j] = wij
            W[j, i] = -wij
        M[i, i] += J
    if loads.shape[0] == 0:
        # θ̇ through a writable copy: the RK4's call of planar_loads passes one, and equal argument
        # types share one compiled specialization (a read-only θ̇ compiled a second one: 0.7 s)
        tdw = work[13 * n : 14 * n]
        for i in range(n):
            tdw[i] = theta_dot[i]
        planar_loads(c, s, tdw, p_dot[0], p_dot[1], ct, cn, prm, Fx, Fy, te, work[9 * n : 12 * n])
    else:
        for i in range(n):
            Fx[i] = loads[i]
            Fy[i] = loads[n + i]
            te[i] = loads[2 * n + i]
    # bias = W θ̇² + l (Sθ N F_x − Cθ N F_y) + τ_e
    n_apply(Fx, tmp)
    n_apply(Fy, tmp2)
    sx = 0.0
    sy = 0.0
    sb = 0.0
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += W[i, j] * (theta_dot[j] * theta_dot[j])
        bi = acc + l * (s[i] * tmp[i] - c[i] * tmp2[i]) + te[i]
        vec[i] = bi
        sb += bi
        sx += Fx[i]
        sy += Fy[i]
    pddx = sx / (n * m)
    pddy = sy / (n * m)
    vec[n + PDD] = pddx
    vec[n + PDD + 1] = pddy
    # gait Φ(λ) = α sin(λ + iδ) (eq. 1.28), stored at the end
    oh = n + SHAPE + H * nj
    ohd = n + SHAPE + H_DOT * nj
    oP = n + SHAPE + PHI * nj
    odP = n + SHAPE + DPHI * nj
    oddP = n + SHAPE + DDPHI * nj
    for i in range(nj):
        arg = lam + i * delta
        ph = alpha * math.sin(arg)
        dph = alpha * math.cos(arg)
        vec[oP + i] = ph
        vec[odP + i] = dph
        vec[oddP + i] = -ph
        # VHC error (eq. 1.29)
        vec[oh + i] = -(theta[i + 1] - theta[i]) - ph - b[i] * phi0
        vec[ohd + i] = -(theta_dot[i + 1] - theta_dot[i]) - dph * lam_dot - b[i] * phi0_dot
    # ψ1..ψ3 (eq. 1.33): eᵀM (column sums), eᵀMe, eᵀMH (prefix sums)
    for j in range(n):
        acc = 0.0
        for i in range(n):
            acc += M[i, j]
        eM[j] = acc
    eMe = 0.0
    for j in range(n):
        eMe += eM[j]
    pre = 0.0
    a1 = 0.0
    a2 = 0.0
    a3 = 0.0
    for j in range(nj):
        pre += eM[j]
        a1 += pre * vec[oddP + j]
        a2 += pre * vec[odP + j]
        a3 += pre * b[j]
    psi2 = -a2 / eMe
    psi3 = -a3 / eMe
    vec[n + PSI1] = (sb - a1 * (lam_dot * lam_dot)) / eMe
    vec[n + PSI2] = psi2
    vec[n + PSI3] = psi3
    # head-frame CM velocity and its rates (eqs. 1.36-1.37)
    thn = theta[nj]
    cu = math.cos(thn)
    su = math.sin(thn)
    vt = cu * p_dot[0] + su * p_dot[1]
    vn = -su * p_dot[0] + cu * p_dot[1]
    vec[n + VT] = vt
    vec[n + VN] = vn
    vec[n + F2] = theta_dot[nj] * vn + (cu * pddx + su * pddy)
    vec[n + F3] = -theta_dot[nj] * vt + (-su * pddx + cu * pddy)
    o = n + G_SIGMA  # g_σ = [[ψ2, ψ3], [1, 0]]
    vec[o] = psi2
    vec[o + 1] = psi3
    vec[o + 2] = 1.0
    vec[o + 3] = 0.0
    o = n + PSI4  # Ψ4 (4), then ψ5, ψ6, ψ7 (2 each): NaN unless want_psi
    for i in range(SHAPE - PSI4):
        vec[o + i] = math.nan
    if want_psi:
        # Ψ4, ψ5..ψ7 (eq. 1.37): −(1/nm) Eᵀ Q̄θ [...] for viscous friction at the CM
        kk = 1.0 / (n * m)
        qxx = work[10 * n : 11 * n]
        qyy = work[11 * n : 12 * n]
        qxy = work[12 * n : 13 * n]
        sxx = 0.0
        sxy = 0.0
        syy = 0.0
        for i in range(n):
            ci = c[i]
            si = s[i]
            qxx[i] = ct * ci * ci + cn * si * si
            qyy[i] = ct * si * si + cn * ci * ci
            qxy[i] = (ct - cn) * si * ci
            sxx += qxx[i]
            syy += qyy[i]
            sxy += qxy[i]
        vec[o] = -kk * sxx
        vec[o + 1] = -kk * sxy
        vec[o + 2] = -kk * sxy
        vec[o + 3] = -kk * syy
        for which in range(3):
            # Eᵀ Q̄θ SCθ w with SCθ w = [Nᵀ(Sθ w); −Nᵀ(Cθ w)], w = e, H Φ', H b (H v: suffix sums)
            acc = 0.0
            wv[nj] = 1.0 if which == 0 else 0.0
            for i in range(nj - 1, -1, -1):
                if which == 0:
                    wv[i] = 1.0
                else:
                    acc += vec[odP + i] if which == 1 else b[i]
                    wv[i] = acc
            for i in range(n):
                tmp[i] = s[i] * wv[i]
                tmp2[i] = c[i] * wv[i]
            nt_apply(tmp, Fx)  # Fx, Fy are free now
            nt_apply(tmp2, Fy)
            qx = 0.0
            qy = 0.0
            for i in range(n):
                qx += qxx[i] * Fx[i] + qxy[i] * -Fy[i]
                qy += qxy[i] * Fx[i] + qyy[i] * -Fy[i]
            vec[n + PSI5 + 2 * which] = -kk * l * qx
            vec[n + PSI5 + 1 + 2 * which] = -kk * l * qy
    return M, W, vec


constraint_inline = jit_inline(constraint_kernel)
constraint_kernel = jit(constraint_kernel)


@jit_inner
def _gain_row(K: np.ndarray, k: float, x: np.ndarray, i: int) -> float:
    """(K x)_i for a gain matrix K, or k x_i when K is empty (a scalar gain times I)."""
    if K.shape[0] > 0:
        acc = 0.0
        for j in range(x.shape[0]):
            acc += K[i, j] * x[j]
        return acc
    return k * x[i]


def torque_kernel(
    M: np.ndarray,
    v: np.ndarray,
    b: np.ndarray,
    lam_dot: float,
    u_lam: float,
    u_phi0: float,
    kp: float,
    kd: float,
    KP: np.ndarray,
    KD: np.ndarray,
    given: bool,
) -> np.ndarray:
    """Joint torque giving joint accelerations φ̈ on the model (book eqs. 1.8, 1.31).

    ``τ = (D M⁻¹ Dᵀ)⁻¹ [φ̈ − D M⁻¹ bias]`` from ``M θ̈ = bias + Dᵀ τ``, ``D θ̈ = φ̈``, without
    a factorization (module docstring): θ̈ = H φ̈ + e θ̈_n with
    θ̈_n = (eᵀbias − eᵀMHφ̈)/eᵀMe, then τ_k = Σ_{i≤k} (M θ̈ − bias)_i. M symmetric positive
    definite.

    ``given``: v = [bias (n); φ̈ (n − 1)] (joint_acceleration_torque). Otherwise v is the
    vector of :func:`constraint_kernel` (bias, h, ḣ, Φ', Φ'' at :func:`vec_layout`) and φ̈ is
    the body-shape law of eq. 1.31, φ̈ = Φ'' λ̇² + Φ' u_λ + b u_φ0 − K_P h − K_D ḣ, with the
    matrices KP, KD when they are (n−1)×(n−1), else the scalars kp, kd (pass empty 2-D arrays).
    """
    n = M.shape[0]
    nj = n - 1
    bias = v[:n]
    pdd = np.empty(nj)
    if given:
        for i in range(nj):
            pdd[i] = v[n + i]
    else:
        oh = n + SHAPE
        h = v[oh + H * nj : oh + (H + 1) * nj]
        h_dot = v[oh + H_DOT * nj : oh + (H_DOT + 1) * nj]
        dPhi = v[oh + DPHI * nj : oh + (DPHI + 1) * nj]
        ddPhi = v[oh + DDPHI * nj : oh + (DDPHI + 1) * nj]
        l2 = lam_dot * lam_dot
        for i in range(nj):
            pdd[i] = (ddPhi[i] * l2 + dPhi[i] * u_lam + b[i] * u_phi0 - _gain_row(KP, kp, h, i)
                      - _gain_row(KD, kd, h_dot, i))
    # eᵀM, eᵀMe, eᵀbias, eᵀ M H φ̈ = Σ_j (prefix eM)_j φ̈_j
    eMe = 0.0
    sb = 0.0
    pre = 0.0
    emh = 0.0
    for j in range(n):
        acc = 0.0
        for i in range(n):
            acc += M[i, j]
        eMe += acc
        sb += bias[j]
        if j < nj:
            pre += acc
            emh += pre * pdd[j]
    thn = (sb - emh) / eMe
    # θ̈ = H φ̈ + e θ̈_n (H φ̈: suffix sums)
    thdd = np.empty(n)
    thdd[nj] = thn
    acc = 0.0
    for i in range(nj - 1, -1, -1):
        acc += pdd[i]
        thdd[i] = acc + thn
    tau = np.empty(nj)
    run = 0.0
    for i in range(nj):
        acc = 0.0
        for j in range(n):
            acc += M[i, j] * thdd[j]
        run += acc - bias[i]
        tau[i] = run
    return tau


torque_inline = jit_inline(torque_kernel)
torque_kernel = jit(torque_kernel)
