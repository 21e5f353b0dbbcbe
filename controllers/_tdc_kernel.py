"""The C4/C5 control step (book eqs. 3.10, 3.20, 4.12, 4.21, 4.13, 4.22), numpy and compiled (private).

:func:`tdc_core` is the step written as numpy: called from Python (``kernels = "numpy"``) it
runs with numpy's LAPACK solves and eigenvalues in the outer law (:func:`outer_law`), the
reference. Compiled code that calls it (:func:`tdc_kernel`, ``kernels = "numba"``, with the nominal
terms of :mod:`snake_mj.analytic._constraint_kernels`) gets :func:`_tdc_core_fast`: the same
operations in the same order as :func:`tdc_core` compiled as written, with its temporaries in one
scratch array (``tests/test_tdc.py`` checks the two bit for bit), and the outer law by Cholesky
solves and the extreme eigenvalues by Sturm bisection (:func:`_outer_law_into`,
:mod:`controllers._linalg`), which agree with numpy's to rounding. The controllers and their
parameters are :mod:`controllers.tdc`.
"""

from __future__ import annotations

import numba
import numpy as np
from numba.extending import overload, register_jitable

from controllers._linalg import chol_solve_into, cholesky_into, extreme_eigenvalues, norm2x2, put
from snake_mj.analytic._constraint_kernels import constraint_kernel
from snake_mj.analytic._layout import DDPHI, DPHI, H_DOT, PSI2, PSI3, SHAPE, VT, H


@register_jitable
def sat(x: np.ndarray, delta: float) -> np.ndarray:
    """sat(x) = x/‖x‖ if ‖x‖ > δ, x/δ otherwise (book eqs. 4.12, 4.21)."""
    nx = np.sqrt(np.sum(x * x))
    return x / nx if nx > delta else x / delta


@register_jitable
def dual_rate(eta: float, x: np.ndarray, x_dot: np.ndarray, delta: float, rate1: float, rate2: float) -> float:
    """η̇ of the dual-rate law (book eqs. 4.13, 4.22)::

        η̇ = +η_i ‖x‖  if (η > 0 and xᵀẋ > 0) or η ≤ 0;   −η_i ‖x‖  if η > 0 and xᵀẋ ≤ 0,
        i = 1 if ‖x‖ ≤ δ, 2 otherwise.
    """
    nx = np.sqrt(np.sum(x * x))
    rate = rate1 if nx <= delta else rate2
    if eta <= 0 or np.sum(x * x_dot) > 0:
        return rate * nx
    return -rate * nx


def outer_law(M, w, h_dot, hdd_prev, tau_prev, fphi_prev, Mbar, v, margin):
    """Outer TDC law (book eq. 3.10 / 4.12) and the margin of condition (3.9).

    ``w`` = −Φ'' λ̇² − Φ' u_λ − b u_φ0, ``v`` = K_P h + K_D ḣ (+ η_h sat(s)). Returns
    (τ, f_φ = M_h w, 1 − ‖I − M_h⁻¹ M̄_h‖₂), M_h⁻¹ = D M⁻¹ Dᵀ. ``margin``: 0 skips it (nan),
    1 for M̄_h = m̄ I (I − m̄ M_h⁻¹ is symmetric: its spectral norm is its largest |eigenvalue|),
    2 for any M̄_h (largest singular value).

    This is the reference (numpy's LAPACK solves and eigenvalues); compiled code that calls it
    gets :func:`_outer_law_fast` instead (and the compiled step, :func:`_tdc_core_fast`, calls
    :func:`_outer_law_into` on its own scratch).
    """
    n = M.shape[0]
    Dt = np.zeros((n, n - 1))
    for i in range(n - 1):
        Dt[i, i] = 1.0
        Dt[i + 1, i] = -1.0
    X = np.linalg.solve(M, Dt)
    A = X[: n - 1, :] - X[1:, :]  # D M⁻¹ Dᵀ = M_h⁻¹
    fphi = np.linalg.solve(A, w)
    tau = tau_prev + fphi_prev - Mbar @ hdd_prev - fphi - Mbar @ v
    m = np.nan
    if margin == 1:
        ev = np.linalg.eigvalsh(np.eye(n - 1) - Mbar[0, 0] * A)
        m = 1.0 - max(abs(ev[0]), abs(ev[-1]))
    elif margin == 2:
        m = 1.0 - np.linalg.norm(np.eye(n - 1) - A @ Mbar, 2)
    return tau, fphi, m


def _outer_law_fast(M, w, h_dot, hdd_prev, tau_prev, fphi_prev, Mbar, v, margin):
    """:func:`outer_law` with Cholesky solves and the extreme eigenvalues by bisection (compiled only):
    :func:`_outer_law_into` on arrays of its own. Agrees with :func:`outer_law` to rounding."""
    n = M.shape[0]
    nj = n - 1
    tau, fphi = np.empty(nj), np.empty(nj)
    m = _outer_law_into(M, w, hdd_prev, tau_prev, fphi_prev, Mbar, v, margin, np.zeros((n, n)), np.zeros((n, nj)),
                        np.empty((nj, nj)), np.zeros((nj, nj)), np.empty(nj), fphi, tau)
    return tau, fphi, m


@register_jitable(error_model="numpy")
def _outer_law_into(M, w, hdd_prev, tau_prev, fphi_prev, Mbar, v, margin, L, Y, A, LA, y, fphi, tau):
    """:func:`outer_law` into ``tau`` and ``fphi``, returning the margin; ``L`` (n × n), ``Y``
    (n × (n − 1)), ``A``, ``LA`` ((n − 1)²) and ``y`` (n − 1) are its scratch.

    M = L Lᵀ, Y = L⁻¹ Dᵀ, M_h⁻¹ = D M⁻¹ Dᵀ = Yᵀ Y = A (symmetric by construction), f_φ from A's
    Cholesky factor ``LA``; margin 1: the eigenvalues of I − m̄ M_h⁻¹ are 1 − m̄ λ(M_h⁻¹);
    margin 2: ‖B‖₂ = √λ_max(BᵀB), B = I − M_h⁻¹ M̄_h."""
    n = M.shape[0]
    nj = n - 1
    cholesky_into(M, L)
    for c in range(nj):  # column c of Dᵀ is e_c − e_{c+1}: the forward solve starts at row c
        for i in range(c):
            Y[i, c] = 0.0
        for i in range(c, n):
            acc = 1.0 if i == c else (-1.0 if i == c + 1 else 0.0)
            for k in range(c, i):
                acc -= L[i, k] * Y[k, c]
            Y[i, c] = acc / L[i, i]
    for i in range(nj):
        for j in range(i, nj):
            acc = 0.0
            for k in range(n):
                acc += Y[k, i] * Y[k, j]
            A[i, j] = acc
            A[j, i] = acc
    cholesky_into(A, LA)
    chol_solve_into(LA, w, y, fphi)
    for i in range(nj):
        mh = 0.0
        mv = 0.0
        for j in range(nj):
            mh += Mbar[i, j] * hdd_prev[j]
            mv += Mbar[i, j] * v[j]
        tau[i] = tau_prev[i] + fphi_prev[i] - mh - fphi[i] - mv
    m = np.nan
    if margin == 1:
        lo, hi = extreme_eigenvalues(A)
        mb = Mbar[0, 0]
        m = 1.0 - max(abs(1.0 - mb * lo), abs(1.0 - mb * hi))
    elif margin == 2:
        B = np.empty((nj, nj))  # I − M_h⁻¹ M̄_h
        for i in range(nj):
            for j in range(nj):
                acc = 0.0
                for k in range(nj):
                    acc += A[i, k] * Mbar[k, j]
                B[i, j] = (1.0 if i == j else 0.0) - acc
        BtB = np.empty((nj, nj))
        for i in range(nj):
            for j in range(nj):
                acc = 0.0
                for k in range(nj):
                    acc += B[k, i] * B[k, j]
                BtB[i, j] = acc
        lo, hi = extreme_eigenvalues(BtB)
        m = 1.0 - np.sqrt(max(hi, 0.0))
    return m


@overload(outer_law, jit_options={"error_model": "numpy"})
def _outer_law_jit(M, w, h_dot, hdd_prev, tau_prev, fphi_prev, Mbar, v, margin):
    return _outer_law_fast


@register_jitable
def margin_sigma(psi2: float, psi3: float, g1: np.ndarray) -> float:
    """1 − ‖I − g_σ ḡ1‖₂ with g_σ = [[ψ2, ψ3], [1, 0]] (condition 3.22)."""
    return 1.0 - norm2x2(1.0 - (psi2 * g1[0, 0] + psi3 * g1[1, 0]), -(psi2 * g1[0, 1] + psi3 * g1[1, 1]),
                         -g1[0, 0], 1.0 - g1[0, 1])


# the history vector of one controller: [u_σ(t−γ) (2), σ(t−γ) (2), desired −σ̇ of the last period (2),
# η_h, η_σ, then from VEC: f_φ(t−γ), ḣ(t−γ), desired −ḧ of the last period, s(t−γ) (n−1 each)]
U, SIG, R, ETA_H, ETA_S, VEC = 0, 2, 4, 6, 7, 8
N_CORE = 13
"""Entries of :func:`tdc_core`'s ``prm``; :func:`tdc_kernel`'s appends α, δ, Te and b (:func:`kernel_params`)."""


LOGGED_HEAD = 12
"""The head of the logged form's buffer (a compiled block's C4/C5 law with its signals, for the
logged period after the block: :func:`snake_mj.blocks._laws._tdc_logged`): [written, u_λ,
u_φ0, λ, λ̇, φ0, φ̇0 (the compensator of the period's start), margin 3.9, margin 3.22, ψ3, η_h,
η_σ], then :func:`tdc_kernel`'s ``out`` [τ, h, ξ, s (n − 1 each); σ, ε_σ (2 each)]."""


def logged_size(nj: int) -> int:
    """The length of the logged form's buffer (:data:`LOGGED_HEAD`) for nj joints."""
    return LOGGED_HEAD + 4 * nj + 4


def history_size(nj: int) -> int:
    """The length of the history vector for nj = n − 1 joints."""
    return VEC + 4 * nj


def history_slices(nj: int) -> dict[str, slice]:
    """Where each delayed value sits in the history vector, by name."""
    return dict(u_prev=slice(U, U + 2), sigma_prev=slice(SIG, SIG + 2), r_prev=slice(R, R + 2),
                eta_h=slice(ETA_H, ETA_H + 1), eta_sigma=slice(ETA_S, ETA_S + 1),
                fphi_prev=slice(VEC, VEC + nj), hdot_prev=slice(VEC + nj, VEC + 2 * nj),
                v_prev=slice(VEC + 2 * nj, VEC + 3 * nj), s_prev=slice(VEC + 3 * nj, VEC + 4 * nj))


def kernel_params(core: np.ndarray, alpha: float, delta: float, dt: float, b: np.ndarray) -> np.ndarray:
    """The constant argument ``prm`` of :func:`tdc_kernel`: :func:`tdc_core`'s (``core``, N_CORE
    entries), the gait's α and δ, the control period Te and the offset vector b (n − 1)."""
    return np.concatenate((core, [alpha, delta, dt], b))


@register_jitable
def _store_history(st, robust, u, sigma, r, fphi, h_dot, v, s):
    """This period's values into the history vector ``st`` for the next one (its layout:
    :data:`U`, :data:`SIG`, :data:`R`, then from :data:`VEC` f_φ, ḣ, the desired −ḧ and, for
    C5, s)."""
    nj = h_dot.shape[0]
    if robust:
        put(st, VEC + 3 * nj, s)
    put(st, U, u)
    put(st, SIG, sigma)
    put(st, R, r)
    put(st, VEC, fphi)
    put(st, VEC + nj, h_dot)
    put(st, VEC + 2 * nj, v)


def tdc_core(M, h, h_dot, dPhi, ddPhi, b, vt, psi2, psi3, thn, thn_dot, lam_dot, ref, prm, Mbar, g1, st,
              tau_applied, first, robust, margin, dt):
    """One step of C4 (``robust`` False) or C5 after the nominal terms (eqs. 3.10, 3.20, 4.12, 4.21,
    4.13, 4.22). ``ref`` = (θ_ref, θ̇_ref, v_ref, v̇_ref, θ̈_ref); ``prm`` = (K_P, K_D, K_n, K_v, K,
    δ_h, η_h1, η_h2, δ_σ, η_σ1, η_σ2, Γ12, Γ22); ``st`` the history vector, advanced in place.
    Returns (τ, u_λ, u_φ0, σ, margin 3.9, margin 3.22, ξ, ε_σ, s, η_h, η_σ) (ξ, ε_σ of the last
    period; η of this one). This is the numpy reference; compiled code that calls it
    (:func:`tdc_kernel`) gets :func:`_tdc_core_fast`, the same operations in the same order.
    """
    nj = h.shape[0]
    KP, KD, Kn, Kv, K = prm[0], prm[1], prm[2], prm[3], prm[4]
    fphi_prev = st[VEC: VEC + nj]
    hdot_prev = st[VEC + nj: VEC + 2 * nj]
    v_prev = st[VEC + 2 * nj: VEC + 3 * nj]
    s_prev = st[VEC + 3 * nj: VEC + 4 * nj]
    sigma = np.empty(2)
    sigma[0] = (thn_dot - ref[1]) + Kn * (thn - ref[0])
    sigma[1] = lam_dot + Kv * (vt - ref[2])
    if first:  # no history: the delayed values are zero, the robot at rest
        hdd_p, sdot_p, tau_p = np.zeros(nj), np.zeros(2), np.zeros(nj)
    else:  # backward differences over the last period, paired with its applied torque
        hdd_p = (h_dot - hdot_prev) / dt
        sdot_p = (sigma - st[SIG: SIG + 2]) / dt
        tau_p = tau_applied
    xi = hdd_p + v_prev  # TDE errors of the last period (Fig. 3.9): achieved minus desired
    eps = sdot_p + st[R: R + 2]
    eta_h, eta_s = st[ETA_H], st[ETA_S]
    s = np.zeros(nj)
    rh = np.zeros(nj)
    rs = np.zeros(2)
    if robust:
        s = prm[11] * h + prm[12] * h_dot  # Bᵀ Γ h̄ (eq. 4.12)
        rh = eta_h * sat(s, prm[5])
        rs = eta_s * sat(sigma, prm[8])
    r = K * sigma + rs
    u = st[U: U + 2] - g1 @ (r + sdot_p)  # eq. 3.20 / 4.21
    w = -(ddPhi * lam_dot * lam_dot + dPhi * u[0] + b * u[1])
    v = KP * h + KD * h_dot + rh
    tau, fphi, m_h = outer_law(M, w, h_dot, hdd_p, tau_p, fphi_prev, Mbar, v, margin)  # eq. 3.10 / 4.12
    m_s = margin_sigma(psi2, psi3, g1)
    if robust:  # dual-rate gains (4.13, 4.22), explicit Euler over the period
        s_dot = np.zeros(nj) if first else (s - s_prev) / dt
        st[ETA_H] = eta_h + dual_rate(eta_h, s, s_dot, prm[5], prm[6], prm[7]) * dt
        st[ETA_S] = eta_s + dual_rate(eta_s, sigma, sdot_p, prm[8], prm[9], prm[10]) * dt
    _store_history(st, robust, u, sigma, r, fphi, h_dot, v, s)
    return tau, u[0], u[1], sigma, m_h, m_s, xi, eps, s, eta_h, eta_s


@register_jitable
def _sum_of_products(x, y, tmp):
    """np.sum(x * y) with the products in ``tmp`` (x's length): numba's sum of the same array."""
    for i in range(x.shape[0]):
        tmp[i] = x[i] * y[i]
    return np.sum(tmp)


@register_jitable(error_model="numpy")
def _sat_into(x, delta, scale, tmp, out):
    """out = scale · sat(x, δ) (:func:`sat`), ``tmp`` x's length."""
    nx = np.sqrt(_sum_of_products(x, x, tmp))
    for i in range(x.shape[0]):
        out[i] = scale * (x[i] / nx if nx > delta else x[i] / delta)


@register_jitable
def _dual_rate_fast(eta, x, x_dot, delta, rate1, rate2, tmp):
    """:func:`dual_rate` with its products in ``tmp`` (x's length)."""
    nx = np.sqrt(_sum_of_products(x, x, tmp))
    rate = rate1 if nx <= delta else rate2
    if eta <= 0 or _sum_of_products(x, x_dot, tmp) > 0:
        return rate * nx
    return -rate * nx


def _tdc_core_fast(M, h, h_dot, dPhi, ddPhi, b, vt, psi2, psi3, thn, thn_dot, lam_dot, ref, prm, Mbar, g1, st,
                   tau_applied, first, robust, margin, dt):
    """:func:`tdc_core` compiled with one allocation in margin mode 0 (the margins' eigenvalues
    allocate their own; compiled only): its array expressions written
    as loops into one scratch array, the outer law :func:`_outer_law_into`. Each value is computed
    by the same operations in the same order (numba's ``np.sum`` of the same products, ``g1 @ x``
    as the same BLAS call), so the two agree bit for bit. Compiled as written it made about 40
    small arrays a call: :func:`tdc_kernel` took 4.3 µs on C5's states at n = 10 (warm, margin
    mode 0), 3.7 µs with this form."""
    nj = h.shape[0]
    n = nj + 1
    ws = np.empty(18 + 12 * nj + n * n + n * nj + 2 * nj * nj)
    sigma, sdot_p, eps, rs, r, u, y2, gy = ws[0:2], ws[2:4], ws[4:6], ws[6:8], ws[8:10], ws[10:12], ws[12:14], ws[14:16]
    tmp2 = ws[16:18]  # σ's products (tmp has n − 1 entries, one for a 2-link robot)
    vecs = ws[18:18 + 12 * nj]
    hdd_p, tau_p, xi, s, rh, w = vecs[0:nj], vecs[nj:2 * nj], vecs[2 * nj:3 * nj], vecs[3 * nj:4 * nj], \
        vecs[4 * nj:5 * nj], vecs[5 * nj:6 * nj]
    v, tmp, fphi, y, tau, s_dot = vecs[6 * nj:7 * nj], vecs[7 * nj:8 * nj], vecs[8 * nj:9 * nj], \
        vecs[9 * nj:10 * nj], vecs[10 * nj:11 * nj], vecs[11 * nj:12 * nj]
    o = 18 + 12 * nj
    L = ws[o:o + n * n].reshape((n, n))
    o += n * n
    Y = ws[o:o + n * nj].reshape((n, nj))
    o += n * nj
    A = ws[o:o + nj * nj].reshape((nj, nj))
    LA = ws[o + nj * nj:o + 2 * nj * nj].reshape((nj, nj))
    KP, KD, Kn, Kv, K = prm[0], prm[1], prm[2], prm[3], prm[4]
    sigma[0] = (thn_dot - ref[1]) + Kn * (thn - ref[0])
    sigma[1] = lam_dot + Kv * (vt - ref[2])
    for i in range(nj):
        if first:
            hdd_p[i] = 0.0
            tau_p[i] = 0.0
        else:
            hdd_p[i] = (h_dot[i] - st[VEC + nj + i]) / dt
            tau_p[i] = tau_applied[i]
        xi[i] = hdd_p[i] + st[VEC + 2 * nj + i]
    for i in range(2):
        sdot_p[i] = 0.0 if first else (sigma[i] - st[SIG + i]) / dt
        eps[i] = sdot_p[i] + st[R + i]
    eta_h, eta_s = st[ETA_H], st[ETA_S]
    if robust:
        for i in range(nj):
            s[i] = prm[11] * h[i] + prm[12] * h_dot[i]
        _sat_into(s, prm[5], eta_h, tmp, rh)
        _sat_into(sigma, prm[8], eta_s, tmp2, rs)
    else:
        for i in range(nj):
            s[i] = 0.0
            rh[i] = 0.0
        rs[0] = rs[1] = 0.0
    for i in range(2):
        r[i] = K * sigma[i] + rs[i]
        y2[i] = r[i] + sdot_p[i]
    np.dot(g1, y2, gy)
    for i in range(2):
        u[i] = st[U + i] - gy[i]
    for i in range(nj):
        w[i] = -(ddPhi[i] * lam_dot * lam_dot + dPhi[i] * u[0] + b[i] * u[1])
        v[i] = KP * h[i] + KD * h_dot[i] + rh[i]
    m_h = _outer_law_into(M, w, hdd_p, tau_p, st[VEC:VEC + nj], Mbar, v, margin, L, Y, A, LA, y, fphi, tau)
    m_s = margin_sigma(psi2, psi3, g1)
    if robust:
        for i in range(nj):
            s_dot[i] = 0.0 if first else (s[i] - st[VEC + 3 * nj + i]) / dt
        st[ETA_H] = eta_h + _dual_rate_fast(eta_h, s, s_dot, prm[5], prm[6], prm[7], tmp) * dt
        st[ETA_S] = eta_s + _dual_rate_fast(eta_s, sigma, sdot_p, prm[8], prm[9], prm[10], tmp2) * dt
    _store_history(st, robust, u, sigma, r, fphi, h_dot, v, s)
    return tau, u[0], u[1], sigma, m_h, m_s, xi, eps, s, eta_h, eta_s


@overload(tdc_core, jit_options={"error_model": "numpy"})
def _tdc_core_jit(M, h, h_dot, dPhi, ddPhi, b, vt, psi2, psi3, thn, thn_dot, lam_dot, ref, prm, Mbar, g1, st,
                  tau_applied, first, robust, margin, dt):
    return _tdc_core_fast


@numba.njit(cache=True)
def tdc_kernel(theta, theta_dot, p_dot, cst, prm, Mbar, g1, comp, ref, st, tau_applied, first, robust, margin, loads,
               out):
    """The whole C4/C5 step compiled: the nominal terms
    (:func:`snake_mj.analytic._constraint_kernels.constraint_kernel`, inertia only: ``loads`` zero)
    and :func:`tdc_core`. ``prm``: :func:`kernel_params`. Writes
    [τ, h, ξ, s (n − 1 each); σ, ε_σ (2 each)] into ``out`` and returns (u_λ, u_φ0, margin 3.9,
    margin 3.22, ψ3, η_h, η_σ): boxing a returned array costs more than the caller allocating the
    buffer."""
    n = theta.shape[0]
    nj = n - 1
    alpha, delta, dt = prm[N_CORE], prm[N_CORE + 1], prm[N_CORE + 2]
    b = prm[N_CORE + 3: N_CORE + 3 + nj]
    M, W, vec = constraint_kernel(theta, theta_dot, p_dot, cst, 0.0, 0.0, alpha, delta, comp[0], comp[1], comp[2],
                                  comp[3], loads, False)
    o = n + SHAPE
    h, h_dot = vec[o + H * nj: o + (H + 1) * nj], vec[o + H_DOT * nj: o + (H_DOT + 1) * nj]
    dPhi, ddPhi = vec[o + DPHI * nj: o + (DPHI + 1) * nj], vec[o + DDPHI * nj: o + (DDPHI + 1) * nj]
    psi2, psi3, vt = vec[n + PSI2], vec[n + PSI3], vec[n + VT]
    tau, u_lam, u_phi0, sigma, m_h, m_s, xi, eps, s, eta_h, eta_s = tdc_core(
        M, h, h_dot, dPhi, ddPhi, b, vt, psi2, psi3, theta[n - 1], theta_dot[n - 1], comp[1], ref, prm[:N_CORE], Mbar,
        g1, st, tau_applied, first, robust, margin, dt)
    for i in range(nj):
        out[i] = tau[i]
        out[nj + i] = h[i]
        out[2 * nj + i] = xi[i]
        out[3 * nj + i] = s[i]
    for i in range(2):
        out[4 * nj + i] = sigma[i]
        out[4 * nj + 2 + i] = eps[i]
    return u_lam, u_phi0, m_h, m_s, psi3, eta_h, eta_s
