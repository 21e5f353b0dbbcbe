"""Compiled (numba) kernels for the analytic planar and channel models and the nominal-model terms.

The numpy models in :mod:`snake_mj.analytic` are the reference. This module gives the same
quantities through ``@numba.njit(cache=True)`` kernels (no fastmath) and thin wrappers with the
numpy call signatures, so that a plant or a controller can switch by changing an import. It is
also the fast nominal-model API meant for a user's own controller.

Public API (wrappers; the models are treated as immutable after construction)::

    prepare(model) -> Prepared                       # constant arrays of a model (cached per model)
    planar_rhs(model, x, tau, coef=None) -> ẋ        # = PlanarModel.rhs          (book eq. 1.8)
    rk4_planar(model, x, tau, coef, dt, substeps) -> x(t + dt)
                                                     # = integrate.rk4_hold(PlanarModel.rhs ...)
    channel_rhs(model, x, tau, mu=None) -> ẋ         # = ChannelModel.rhs         (book eqs. 6.23-6.24)
    rk4_channel(model, x, tau, dt, substeps, mu=None) -> x(t + dt)
    constraint_terms(model, gait, theta, theta_dot, p_dot, lam, lam_dot, phi0, phi0_dot,
                     loads=None, coef=None) -> ConstraintTerms        (book eqs. 1.31-1.38)
    body_shape_torque(terms, ops, lam_dot, u_lam, u_phi0, KP=0.0, KD=0.0) -> τ   (book eq. 1.31)
    joint_acceleration_torque(M, bias, ops, phi_ddot) -> τ

The raw kernels (``planar_rhs_kernel``, ``rk4_hold_planar``, ``channel_rhs_kernel``,
``rk4_hold_channel``, ``constraint_kernel``, ``body_shape_kernel``,
``joint_acceleration_kernel``) take float64 arrays and scalars only; ``prepare`` builds their
parameter arrays. Arrays passed in should be float64 and C-contiguous (other layouts work but
compile one more specialization on first use).

How the kernels map to the book's equations (n links, x = (θ, p, θ̇, ṗ), length 2n + 4):

* Link CM velocities ``Ẋ = l Nᵀ Sθ θ̇ + e ṗ_x``, ``Ẏ = −l Nᵀ Cθ θ̇ + e ṗ_y`` in O(n): with
  N = Aᵀ(DDᵀ)⁻¹D one has D Nᵀ = A and eᵀ Nᵀ = 0, so y = Nᵀ w is the zero-mean solution of
  y_{k+1} = y_k − (w_k + w_{k+1}) (a cumulative sum, then the mean removed). Transposing,
  N u = Lᵀ(u − ū) is a suffix sum: (N u)_j = −(S_j + S_{j+1}), S_j = Σ_{k≥j} (u_k − ū).
  V = N Nᵀ, so M = J I + m l² V∘cos(θ_i − θ_j) = J I + m l² (Sθ N Nᵀ Sθ + Cθ N Nᵀ Cθ).
* θ̈ of book eq. 1.8, ``M θ̈ = W θ̇² + l (Sθ N F_x − Cθ N F_y) + τ_e + Dᵀ τ``, in O(n) instead
  of a dense Cholesky: eq. 1.8 is the per-link Newton-Euler system ``m Ẍ = F_x + Dᵀ h_x``,
  ``m Ÿ = F_y + Dᵀ h_y``, ``J θ̈ = τ_e + Dᵀ τ − l Sθ Aᵀ h_x + l Cθ Aᵀ h_y`` with the joint
  constraints ``D X = −l A cos θ``, ``D Y = −l A sin θ`` after the joint forces h were
  eliminated. Keeping h instead: with u_i = (−sin θ_i, cos θ_i), the joint forces solve the
  symmetric positive definite block-tridiagonal system (2×2 blocks, one per joint j)::

      [(2/m) I + (l²/J)(u_j u_jᵀ + u_{j+1} u_{j+1}ᵀ)] h_j
        + [−(1/m) I + (l²/J) u_j u_jᵀ] h_{j−1} + [−(1/m) I + (l²/J) u_{j+1} u_{j+1}ᵀ] h_{j+1}
        = l (θ̇_j² (cos θ_j, sin θ_j) + θ̇_{j+1}² (cos θ_{j+1}, sin θ_{j+1}))
          − (F_j − F_{j+1}) / m − (l/J) (Q_j u_j + Q_{j+1} u_{j+1}),   Q = τ_e + Dᵀ τ,

  (G M⁻¹ Gᵀ for the constraint Jacobian G and the block-diagonal link inertia), solved by
  block Cholesky (block Thomas) in O(n); then ``θ̈_i = (Q_i + l u_i·(h_{i−1} + h_i)) / J``.
  Both forms have the same unique solution, so they agree to rounding (the tests check 1e-9).
  ``p̈ = (1/nm) [eᵀF_x; eᵀF_y]`` as in the book.
* Ground friction (book eqs. 1.6-1.7, viscous; or the Coulomb ellipse) at the CM or at the two
  points ±s, in the same arithmetic order as :class:`~snake_mj.analytic.planar.PlanarModel`.
* RK4 (``rk4_hold_*``): the arithmetic of :func:`snake_mj.integrate.rk4_hold` step by step.
* Constraint terms (book eqs. 1.29, 1.31, 1.33, 1.36-1.37): M, W are built densely (O(n²),
  they are returned); e M H is a prefix sum of e M and H v a suffix sum, so ψ1..ψ3 and
  Ψ4..ψ7 cost O(n) on top.
* Joint-acceleration torque ``τ = (D M⁻¹ Dᵀ)⁻¹ [φ̈ − D M⁻¹ bias]`` without any factorization:
  it is the τ of the unique solution of ``M θ̈ = bias + Dᵀ τ``, ``D θ̈ = φ̈``. With
  θ̈ = H φ̈ + e θ̈_n (D H = I, D e = 0), eᵀ Dᵀ = 0 gives
  ``θ̈_n = (eᵀ bias − eᵀ M H φ̈) / eᵀ M e`` (the ψ1-ψ3 formula of eq. 1.33), then
  r = M θ̈ − bias = Dᵀ τ and τ_k = Σ_{i≤k} r_i. O(n²) (one product with M).
"""

from __future__ import annotations

import math
import weakref
from typing import NamedTuple

import numba
import numpy as np

from snake_mj.analytic.chain import ChainModel
from snake_mj.analytic.channel import ChannelModel
from snake_mj.analytic.constraint import ConstraintTerms, Serpenoid
from snake_mj.analytic.operators import Operators
from snake_mj.analytic.planar import PlanarModel

__all__ = [
    "Prepared",
    "body_shape_kernel",
    "body_shape_torque",
    "channel_rhs",
    "channel_rhs_kernel",
    "constraint_kernel",
    "constraint_terms",
    "joint_acceleration_kernel",
    "joint_acceleration_torque",
    "planar_rhs",
    "planar_rhs_kernel",
    "prepare",
    "rk4_channel",
    "rk4_hold_channel",
    "rk4_hold_planar",
    "rk4_planar",
]

_jit = numba.njit(cache=True, fastmath=False, nogil=True)

# ---------------------------------------------------------------------------- parameter layout
# planar prm: [m, l, J, normal_load, eps_v², contact_s (0 = CM), law (0 viscous, 1 coulomb)]
_P_M, _P_L, _P_J, _P_NLOAD, _P_EPS2, _P_S, _P_LAW = range(7)
# channel prm: [m, l, J, a, b, width, r_rub, k_con, hertz_c, mu_fric, k_fric, eps_slip, mu_tau, law]
_C_M, _C_L, _C_J, _C_A, _C_B, _C_W, _C_RRUB, _C_KCON, _C_HERTZ, _C_MU, _C_KFRIC, _C_EPS, _C_MUTAU, _C_LAW = range(14)
_WALL_LAWS = {"book": 0.0, "coulomb": 1.0, "ratchet": 2.0}
_N_WORK = 16  # rows of the per-call workspace (each of length n)


# ============================================================================ O(n) chain pieces
@_jit
def _nt_apply(w: np.ndarray, out: np.ndarray) -> None:
    """out = Nᵀ w in O(n): zero-mean solution of out_{k+1} = out_k − (w_k + w_{k+1})."""
    n = w.shape[0]
    out[0] = 0.0
    acc = 0.0
    for k in range(n - 1):
        out[k + 1] = out[k] - (w[k] + w[k + 1])
    for k in range(n):
        acc += out[k]
    mean = acc / n
    for k in range(n):
        out[k] -= mean


@_jit
def _n_apply(u: np.ndarray, out: np.ndarray) -> None:
    """out = N u in O(n): (N u)_j = −(S_j + S_{j+1}), S_j = Σ_{k≥j} (u_k − ū), S_n = 0."""
    n = u.shape[0]
    acc = 0.0
    for k in range(n):
        acc += u[k]
    mean = acc / n
    s_next = 0.0
    for j in range(n - 1, -1, -1):
        s_j = s_next + (u[j] - mean)
        out[j] = -(s_j + s_next)
        s_next = s_j


@_jit
def _link_velocities(c, s, theta_dot, pdx, pdy, l, Xd, Yd, tmp) -> None:
    """Ẋ = l Nᵀ(Sθ θ̇) + ṗ_x, Ẏ = −l Nᵀ(Cθ θ̇) + ṗ_y (spec 10), O(n)."""
    n = c.shape[0]
    for i in range(n):
        tmp[i] = s[i] * theta_dot[i]
    _nt_apply(tmp, Xd)
    for i in range(n):
        Xd[i] = l * Xd[i] + pdx
        tmp[i] = c[i] * theta_dot[i]
    _nt_apply(tmp, Yd)
    for i in range(n):
        Yd[i] = -l * Yd[i] + pdy


@_jit
def _chain_theta_ddot(c, s, theta_dot, Fx, Fy, Q, m, l, J, out, G, z, lam) -> None:
    """θ̈ of book eq. 1.8 by the O(n) block-tridiagonal joint-force solve (module docstring).

    ``Q`` = τ_e + Dᵀτ (per-link moments); ``G`` (4·(n−1)), ``z``, ``lam`` (2·(n−1)) are work.
    """
    n = c.shape[0]
    nj = n - 1
    im = 1.0 / m
    k = l * l / J
    lJ = l / J
    # previous joint's G = S⁻¹ B and z = S⁻¹ y
    gxx = gxy = gyx = gyy = 0.0
    zx = zy = 0.0
    for j in range(nj):
        uxa, uya = -s[j], c[j]
        uxb, uyb = -s[j + 1], c[j + 1]
        # diagonal block D_j
        sxx = 2.0 * im + k * (uxa * uxa + uxb * uxb)
        sxy = k * (uxa * uya + uxb * uyb)
        syy = 2.0 * im + k * (uya * uya + uyb * uyb)
        # right-hand side r_j
        wa = theta_dot[j] * theta_dot[j]
        wb = theta_dot[j + 1] * theta_dot[j + 1]
        rx = l * (c[j] * wa + c[j + 1] * wb) - (Fx[j] - Fx[j + 1]) * im - lJ * (Q[j] * uxa + Q[j + 1] * uxb)
        ry = l * (s[j] * wa + s[j + 1] * wb) - (Fy[j] - Fy[j + 1]) * im - lJ * (Q[j] * uya + Q[j + 1] * uyb)
        if j > 0:
            # B_{j−1} = −(1/m) I + k u_j u_jᵀ couples joints j−1 and j (shared link j)
            bxx = -im + k * uxa * uxa
            bxy = k * uxa * uya
            byy = -im + k * uya * uya
            sxx -= bxx * gxx + bxy * gyx
            sxy -= bxx * gxy + bxy * gyy
            syy -= bxy * gxy + byy * gyy
            rx -= bxx * zx + bxy * zy
            ry -= bxy * zx + byy * zy
        det = sxx * syy - sxy * sxy
        ixx, ixy, iyy = syy / det, -sxy / det, sxx / det
        zx = ixx * rx + ixy * ry
        zy = ixy * rx + iyy * ry
        z[2 * j] = zx
        z[2 * j + 1] = zy
        if j < nj - 1:
            # B_j = −(1/m) I + k u_{j+1} u_{j+1}ᵀ
            bxx = -im + k * uxb * uxb
            bxy = k * uxb * uyb
            byy = -im + k * uyb * uyb
            gxx = ixx * bxx + ixy * bxy
            gxy = ixx * bxy + ixy * byy
            gyx = ixy * bxx + iyy * bxy
            gyy = ixy * bxy + iyy * byy
            G[4 * j] = gxx
            G[4 * j + 1] = gxy
            G[4 * j + 2] = gyx
            G[4 * j + 3] = gyy
    # back substitution h_j = z_j − G_j h_{j+1}
    hx = hy = 0.0
    for j in range(nj - 1, -1, -1):
        if j == nj - 1:
            hx, hy = z[2 * j], z[2 * j + 1]
        else:
            nx = z[2 * j] - (G[4 * j] * hx + G[4 * j + 1] * hy)
            ny = z[2 * j + 1] - (G[4 * j + 2] * hx + G[4 * j + 3] * hy)
            hx, hy = nx, ny
        lam[2 * j] = hx
        lam[2 * j + 1] = hy
    for i in range(n):
        ax = 0.0
        ay = 0.0
        if i > 0:
            ax += lam[2 * (i - 1)]
            ay += lam[2 * (i - 1) + 1]
        if i < nj:
            ax += lam[2 * i]
            ay += lam[2 * i + 1]
        out[i] = (Q[i] + l * (-s[i] * ax + c[i] * ay)) / J


@_jit
def _add_joint_torque(tau_e, tau, Q) -> None:
    """Q = τ_e + Dᵀ τ, (Dᵀτ)_i = τ_i − τ_{i−1} (τ_{−1} = τ_{n−1} = 0)."""
    n = Q.shape[0]
    for i in range(n):
        d = 0.0
        if i < n - 1:
            d += tau[i]
        if i > 0:
            d -= tau[i - 1]
        Q[i] = tau_e[i] + d


# ============================================================================ planar model
@_jit
def _point_force(vt, vn, a, b, load, law, nload, eps2):
    """(f_t, f_n) of the active law at one contact point (PlanarModel.link_frame_force)."""
    if law == 0:
        return -load * a * vt, -load * b * vn
    N = load * nload
    sq = math.sqrt((a * vt) * (a * vt) + (b * vn) * (b * vn) + eps2)
    return -N * a * a * vt / sq, -N * b * b * vn / sq


@_jit
def _ground_friction(c, s, theta_dot, Xd, Yd, ct, cn, prm, Fx, Fy, tau_e) -> None:
    """Per-link friction force at the CM and moment about it (PlanarModel.ground_friction)."""
    n = c.shape[0]
    law = int(prm[_P_LAW])
    nload = prm[_P_NLOAD]
    eps2 = prm[_P_EPS2]
    sc = prm[_P_S]
    for i in range(n):
        vt = Xd[i] * c[i] + Yd[i] * s[i]
        vn = -Xd[i] * s[i] + Yd[i] * c[i]
        if sc == 0.0:
            ft, fn = _point_force(vt, vn, ct, cn, 1.0, law, nload, eps2)
            tau_e[i] = 0.0
        else:
            ft0, fn0 = _point_force(vt, vn + -sc * theta_dot[i], ct, cn, 0.5, law, nload, eps2)
            ft1, fn1 = _point_force(vt, vn + sc * theta_dot[i], ct, cn, 0.5, law, nload, eps2)
            ft = ft0 + ft1
            fn = fn0 + fn1
            tau_e[i] = -sc * fn0 + sc * fn1
        Fx[i] = ft * c[i] - fn * s[i]
        Fy[i] = ft * s[i] + fn * c[i]


@_jit
def _planar_eval(x, tau, prm, ct, cn, out, work) -> None:
    """out = ẋ of book eq. 1.8 at x (PlanarModel.rhs); ``work`` is a (_N_WORK, n) array."""
    n = tau.shape[0] + 1
    m, l, J = prm[_P_M], prm[_P_L], prm[_P_J]
    theta = x[:n]
    theta_dot = x[n + 2 : 2 * n + 2]
    c, s, Xd, Yd = work[0], work[1], work[2], work[3]
    Fx, Fy, te, Q = work[4], work[5], work[6], work[7]
    tmp = work[8]
    for i in range(n):
        c[i] = math.cos(theta[i])
        s[i] = math.sin(theta[i])
    _link_velocities(c, s, theta_dot, x[2 * n + 2], x[2 * n + 3], l, Xd, Yd, tmp)
    _ground_friction(c, s, theta_dot, Xd, Yd, ct, cn, prm, Fx, Fy, te)
    _add_joint_torque(te, tau, Q)
    _chain_theta_ddot(c, s, theta_dot, Fx, Fy, Q, m, l, J, out[n + 2 : 2 * n + 2], work[9], work[11], work[13])
    sx = 0.0
    sy = 0.0
    for i in range(n):
        sx += Fx[i]
        sy += Fy[i]
        out[i] = theta_dot[i]
    inv_nm = 1.0 / (n * m)
    out[n] = x[2 * n + 2]
    out[n + 1] = x[2 * n + 3]
    out[2 * n + 2] = sx * inv_nm
    out[2 * n + 3] = sy * inv_nm


@_jit
def planar_rhs_kernel(x: np.ndarray, tau: np.ndarray, prm: np.ndarray, ct: float, cn: float) -> np.ndarray:
    """ẋ of book eq. 1.8 on x = (θ, p, θ̇, ṗ) with the torque τ held (= PlanarModel.rhs).

    Args:
        x: flat state, length 2n + 4.
        tau: joint torques, length n − 1.
        prm: ``prepare(model).prm`` of a :class:`PlanarModel`.
        ct, cn: tangential and normal friction coefficients.
    """
    n = tau.shape[0] + 1
    out = np.empty(2 * n + 4)
    work = np.empty((_N_WORK, n))
    _planar_eval(x, tau, prm, ct, cn, out, work)
    return out


@_jit
def rk4_hold_planar(
    x: np.ndarray, tau: np.ndarray, prm: np.ndarray, ct: float, cn: float, dt: float, substeps: int
) -> np.ndarray:
    """One control period of the planar model: ``substeps`` classical RK4 steps, τ held.

    Same arithmetic as :func:`snake_mj.integrate.rk4_hold` with ``PlanarModel.rhs``.
    """
    n = tau.shape[0] + 1
    nx = 2 * n + 4
    work = np.empty((_N_WORK, n))
    k1 = np.empty(nx)
    k2 = np.empty(nx)
    k3 = np.empty(nx)
    k4 = np.empty(nx)
    xt = np.empty(nx)
    xc = x.copy()
    h = dt / substeps
    hh = 0.5 * h
    h6 = h / 6.0
    for _ in range(substeps):
        _planar_eval(xc, tau, prm, ct, cn, k1, work)
        for i in range(nx):
            xt[i] = xc[i] + hh * k1[i]
        _planar_eval(xt, tau, prm, ct, cn, k2, work)
        for i in range(nx):
            xt[i] = xc[i] + hh * k2[i]
        _planar_eval(xt, tau, prm, ct, cn, k3, work)
        for i in range(nx):
            xt[i] = xc[i] + h * k3[i]
        _planar_eval(xt, tau, prm, ct, cn, k4, work)
        for i in range(nx):
            xc[i] = xc[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return xc


# ============================================================================ channel model
@_jit
def _tanh(v):
    return math.tanh(v)


@_jit
def _normal_force(gap, prm):
    """P(δ(g)): gated penetration and Hertz force (ChannelModel.normal_force)."""
    xg = prm[_C_RRUB] - gap
    d = xg * 0.5 * (1.0 + _tanh(prm[_C_KCON] * xg))
    if not d > 0.0:  # np.maximum(·, 0.0) (and NaN propagates as in numpy)
        d = d if d != d else 0.0
    return prm[_C_HERTZ] * d * math.sqrt(d)


@_jit
def _wall_friction(normal, slip, mu, prm):
    """Wall friction along +Y (ChannelModel.wall_friction) for the configured wall law."""
    law = int(prm[_C_LAW])
    k = prm[_C_KFRIC]
    if law == 0:
        return mu * (1.0 - _tanh(k * slip)) * abs(normal)
    if law == 2:
        return -mu * (1.0 - _tanh(k * slip)) * abs(normal) * _tanh(slip / prm[_C_EPS])
    return -mu * abs(normal) * _tanh(k * slip)


@_jit
def _channel_loads(x, prm, mu, c, s, Fx, Fy, te, work) -> None:
    """Wall loads (F_x, F_y, τ_e) plus joint damping in τ_e (ChannelModel.loads)."""
    n = c.shape[0]
    l = prm[_C_L]
    a, b = prm[_C_A], prm[_C_B]
    theta_dot = x[n + 2 : 2 * n + 2]
    X, Y, Yd, tmp = work[0], work[1], work[2], work[3]
    _nt_apply(c, X)
    _nt_apply(s, Y)
    px, py = x[n], x[n + 1]
    for i in range(n):
        X[i] = -l * X[i] + px
        Y[i] = -l * Y[i] + py
        tmp[i] = c[i] * theta_dot[i]
    _nt_apply(tmp, Yd)
    pdy = x[2 * n + 3]
    aa = a * a
    bb = b * b
    mu_tau = prm[_C_MUTAU]
    width = prm[_C_W]
    for i in range(n):
        Yd_i = -l * Yd[i] + pdy
        w = math.sqrt(bb * c[i] * c[i] + aa * s[i] * s[i])
        dy = (aa - bb) * c[i] * s[i] / w
        xl = X[i] - w
        yl = Y[i] + dy
        xr = X[i] + w
        yr = Y[i] - dy
        Nl = _normal_force(xl, prm)
        Nr = -_normal_force(width - xr, prm)
        vl = Yd_i + theta_dot[i] * (xl - X[i])
        vr = Yd_i + theta_dot[i] * (xr - X[i])
        Cl = _wall_friction(Nl, vl, mu, prm)
        Cr = _wall_friction(Nr, vr, mu, prm)
        Fx[i] = Nl + Nr
        Fy[i] = Cl + Cr
        # joint damping −Dᵀ(μ_τ D θ̇), φ̇ = −diff θ̇
        d = 0.0
        if i < n - 1:
            d = d - mu_tau * -(theta_dot[i + 1] - theta_dot[i])
        if i > 0:
            d = d + mu_tau * -(theta_dot[i] - theta_dot[i - 1])
        te[i] = ((xl - X[i]) * Cl - (yl - Y[i]) * Nl + (xr - X[i]) * Cr - (yr - Y[i]) * Nr) + d


@_jit
def _channel_eval(x, tau, prm, mu, out, work) -> None:
    """out = ẋ of book eqs. 6.23-6.24 (ChannelModel.rhs); ``work`` is (_N_WORK, n)."""
    n = tau.shape[0] + 1
    m, l, J = prm[_C_M], prm[_C_L], prm[_C_J]
    theta = x[:n]
    theta_dot = x[n + 2 : 2 * n + 2]
    c, s, Fx, Fy, te, Q = work[0], work[1], work[2], work[3], work[4], work[5]
    for i in range(n):
        c[i] = math.cos(theta[i])
        s[i] = math.sin(theta[i])
    _channel_loads(x, prm, mu, c, s, Fx, Fy, te, work[6:10])
    _add_joint_torque(te, tau, Q)
    _chain_theta_ddot(c, s, theta_dot, Fx, Fy, Q, m, l, J, out[n + 2 : 2 * n + 2], work[10], work[12], work[14])
    sx = 0.0
    sy = 0.0
    for i in range(n):
        sx += Fx[i]
        sy += Fy[i]
        out[i] = theta_dot[i]
    inv_nm = 1.0 / (n * m)
    out[n] = x[2 * n + 2]
    out[n + 1] = x[2 * n + 3]
    out[2 * n + 2] = sx * inv_nm
    out[2 * n + 3] = sy * inv_nm


@_jit
def channel_rhs_kernel(x: np.ndarray, tau: np.ndarray, prm: np.ndarray, mu: float) -> np.ndarray:
    """ẋ of the channel model (book eqs. 6.23-6.24, = ChannelModel.rhs), torque held.

    Args:
        x: flat state (θ, p, θ̇, ṗ), length 2n + 4.
        tau: joint torques, length n − 1.
        prm: ``prepare(model).prm`` of a :class:`ChannelModel`.
        mu: wall friction coefficient.
    """
    n = tau.shape[0] + 1
    out = np.empty(2 * n + 4)
    work = np.empty((_N_WORK, n))
    _channel_eval(x, tau, prm, mu, out, work)
    return out


@_jit
def rk4_hold_channel(
    x: np.ndarray, tau: np.ndarray, prm: np.ndarray, mu: float, dt: float, substeps: int
) -> np.ndarray:
    """One control period of the channel model: ``substeps`` RK4 steps (integrate.rk4_hold)."""
    n = tau.shape[0] + 1
    nx = 2 * n + 4
    work = np.empty((_N_WORK, n))
    k1 = np.empty(nx)
    k2 = np.empty(nx)
    k3 = np.empty(nx)
    k4 = np.empty(nx)
    xt = np.empty(nx)
    xc = x.copy()
    h = dt / substeps
    hh = 0.5 * h
    h6 = h / 6.0
    for _ in range(substeps):
        _channel_eval(xc, tau, prm, mu, k1, work)
        for i in range(nx):
            xt[i] = xc[i] + hh * k1[i]
        _channel_eval(xt, tau, prm, mu, k2, work)
        for i in range(nx):
            xt[i] = xc[i] + hh * k2[i]
        _channel_eval(xt, tau, prm, mu, k3, work)
        for i in range(nx):
            xt[i] = xc[i] + h * k3[i]
        _channel_eval(xt, tau, prm, mu, k4, work)
        for i in range(nx):
            xc[i] = xc[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return xc


# ============================================================================ constraint terms
@_jit
def constraint_kernel(
    theta: np.ndarray,
    theta_dot: np.ndarray,
    p_dot: np.ndarray,
    prm: np.ndarray,
    ml2V: np.ndarray,
    b: np.ndarray,
    ct: float,
    cn: float,
    alpha: float,
    delta: float,
    lam: float,
    lam_dot: float,
    phi0: float,
    phi0_dot: float,
    Fx_in: np.ndarray,
    Fy_in: np.ndarray,
    te_in: np.ndarray,
    want_psi: bool,
):
    """Constraint-system quantities at one measured state (book eqs. 1.29-1.38).

    The loads are the model's ground friction (``prm`` of a PlanarModel, coefficients
    ct, cn) when ``Fx_in`` is empty, else (Fx_in, Fy_in, te_in). ``want_psi`` adds
    Ψ4, ψ5, ψ6, ψ7 (eq. 1.37, viscous friction at the CM: pass it only for that case).

    Returns:
        (M, W, bias, p_ddot, scal, Psi4, psi5, psi6, psi7, g_sigma, h, h_dot, Phi, dPhi,
        ddPhi) with scal = [ψ1, ψ2, ψ3, v_t, v_n, f2, f3]; Psi4..psi7 are empty when not
        wanted.
    """
    n = theta.shape[0]
    m, l, J = prm[_P_M], prm[_P_L], prm[_P_J]
    work = np.empty((_N_WORK, n))
    c, s, Fx, Fy, te, tmp, tmp2, eM = work[0], work[1], work[2], work[3], work[4], work[5], work[6], work[7]
    for i in range(n):
        c[i] = math.cos(theta[i])
        s[i] = math.sin(theta[i])
    # M = J I + m l² V∘cos(θ_i − θ_j), W = m l² V∘sin(θ_j − θ_i)
    M = np.empty((n, n))
    W = np.empty((n, n))
    for i in range(n):
        for j in range(i, n):
            cij = c[i] * c[j] + s[i] * s[j]
            sji = s[j] * c[i] - c[j] * s[i]
            v = ml2V[i, j]
            M[i, j] = v * cij
            M[j, i] = M[i, j]
            W[i, j] = v * sji
            W[j, i] = -W[i, j]
        M[i, i] += J
    if Fx_in.shape[0] == 0:
        _link_velocities(c, s, theta_dot, p_dot[0], p_dot[1], l, work[8], work[9], tmp)
        _ground_friction(c, s, theta_dot, work[8], work[9], ct, cn, prm, Fx, Fy, te)
    else:
        for i in range(n):
            Fx[i] = Fx_in[i]
            Fy[i] = Fy_in[i]
            te[i] = te_in[i]
    # bias = W θ̇² + l (Sθ N Fx − Cθ N Fy) + τ_e
    bias = np.empty(n)
    _n_apply(Fx, tmp)
    _n_apply(Fy, tmp2)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += W[i, j] * (theta_dot[j] * theta_dot[j])
        bias[i] = acc + l * (s[i] * tmp[i] - c[i] * tmp2[i]) + te[i]
    sx = 0.0
    sy = 0.0
    for i in range(n):
        sx += Fx[i]
        sy += Fy[i]
    p_ddot = np.empty(2)
    p_ddot[0] = sx / (n * m)
    p_ddot[1] = sy / (n * m)
    # gait Φ(λ) = α sin(λ + iδ) (eq. 1.28)
    Phi = np.empty(n - 1)
    dPhi = np.empty(n - 1)
    ddPhi = np.empty(n - 1)
    for i in range(n - 1):
        arg = lam + i * delta
        Phi[i] = alpha * math.sin(arg)
        dPhi[i] = alpha * math.cos(arg)
        ddPhi[i] = -Phi[i]
    # ψ1..ψ3 (eq. 1.33): eᵀM (column sums), eᵀMe, eᵀMH (prefix sums)
    for j in range(n):
        acc = 0.0
        for i in range(n):
            acc += M[i, j]
        eM[j] = acc
    eMe = 0.0
    sb = 0.0
    for j in range(n):
        eMe += eM[j]
        sb += bias[j]
    pre = 0.0
    a1 = 0.0
    a2 = 0.0
    a3 = 0.0
    for j in range(n - 1):
        pre += eM[j]
        a1 += pre * ddPhi[j]
        a2 += pre * dPhi[j]
        a3 += pre * b[j]
    scal = np.empty(7)
    psi2 = -a2 / eMe
    psi3 = -a3 / eMe
    scal[0] = (sb - a1 * lam_dot * lam_dot) / eMe
    scal[1] = psi2
    scal[2] = psi3
    if want_psi:
        kk = 1.0 / (n * m)
        sxx = 0.0
        sxy = 0.0
        syy = 0.0
        for i in range(n):
            sxx += ct * c[i] * c[i] + cn * s[i] * s[i]
            syy += ct * s[i] * s[i] + cn * c[i] * c[i]
            sxy += (ct - cn) * s[i] * c[i]
        Psi4 = np.empty((2, 2))
        Psi4[0, 0] = -kk * sxx
        Psi4[0, 1] = -kk * sxy
        Psi4[1, 0] = -kk * sxy
        Psi4[1, 1] = -kk * syy
        psi5 = np.empty(2)
        psi6 = np.empty(2)
        psi7 = np.empty(2)
        wv = work[10]
        vx = work[11]
        vy = work[12]
        for which in range(3):
            # w = e, H Φ', H b (H v: suffix sums, last entry 0)
            if which == 0:
                for i in range(n):
                    wv[i] = 1.0
            else:
                acc = 0.0
                wv[n - 1] = 0.0
                for i in range(n - 2, -1, -1):
                    acc += dPhi[i] if which == 1 else b[i]
                    wv[i] = acc
            for i in range(n):
                tmp[i] = s[i] * wv[i]
                tmp2[i] = c[i] * wv[i]
            _nt_apply(tmp, vx)
            _nt_apply(tmp2, vy)
            qx = 0.0
            qy = 0.0
            for i in range(n):
                xx = ct * c[i] * c[i] + cn * s[i] * s[i]
                yy = ct * s[i] * s[i] + cn * c[i] * c[i]
                xy = (ct - cn) * s[i] * c[i]
                qx += xx * vx[i] + xy * -vy[i]
                qy += xy * vx[i] + yy * -vy[i]
            out = psi5 if which == 0 else (psi6 if which == 1 else psi7)
            out[0] = -kk * l * qx
            out[1] = -kk * l * qy
    else:
        Psi4 = np.empty((0, 0))
        psi5 = np.empty(0)
        psi6 = np.empty(0)
        psi7 = np.empty(0)
    thn = theta[n - 1]
    cu, su = math.cos(thn), math.sin(thn)
    vt = cu * p_dot[0] + su * p_dot[1]
    vn = -su * p_dot[0] + cu * p_dot[1]
    scal[3] = vt
    scal[4] = vn
    scal[5] = theta_dot[n - 1] * vn + (cu * p_ddot[0] + su * p_ddot[1])
    scal[6] = -theta_dot[n - 1] * vt + (-su * p_ddot[0] + cu * p_ddot[1])
    # VHC error (eq. 1.29)
    h = np.empty(n - 1)
    h_dot = np.empty(n - 1)
    for i in range(n - 1):
        h[i] = -(theta[i + 1] - theta[i]) - Phi[i] - b[i] * phi0
        h_dot[i] = -(theta_dot[i + 1] - theta_dot[i]) - dPhi[i] * lam_dot - b[i] * phi0_dot
    g_sigma = np.empty((2, 2))
    g_sigma[0, 0] = psi2
    g_sigma[0, 1] = psi3
    g_sigma[1, 0] = 1.0
    g_sigma[1, 1] = 0.0
    return M, W, bias, p_ddot, scal, Psi4, psi5, psi6, psi7, g_sigma, h, h_dot, Phi, dPhi, ddPhi


@_jit
def joint_acceleration_kernel(M: np.ndarray, bias: np.ndarray, phi_ddot: np.ndarray) -> np.ndarray:
    """τ = (D M⁻¹ Dᵀ)⁻¹ [φ̈ − D M⁻¹ bias] from M θ̈ = bias + Dᵀ τ, D θ̈ = φ̈ (book eq. 1.8).

    No factorization: θ̈ = H φ̈ + e θ̈_n with θ̈_n = (eᵀbias − eᵀMHφ̈)/eᵀMe, then
    τ_k = Σ_{i≤k} (M θ̈ − bias)_i (module docstring). M symmetric positive definite.
    """
    n = bias.shape[0]
    eM = np.empty(n)
    for j in range(n):
        acc = 0.0
        for i in range(n):
            acc += M[i, j]
        eM[j] = acc
    eMe = 0.0
    sb = 0.0
    for j in range(n):
        eMe += eM[j]
        sb += bias[j]
    # H φ̈ (suffix sums) and eᵀ M H φ̈ = Σ_j (prefix eM)_j φ̈_j
    thdd = np.empty(n)
    thdd[n - 1] = 0.0
    acc = 0.0
    for i in range(n - 2, -1, -1):
        acc += phi_ddot[i]
        thdd[i] = acc
    pre = 0.0
    emh = 0.0
    for j in range(n - 1):
        pre += eM[j]
        emh += pre * phi_ddot[j]
    thn = (sb - emh) / eMe
    for i in range(n):
        thdd[i] += thn
    tau = np.empty(n - 1)
    run = 0.0
    for i in range(n - 1):
        acc = 0.0
        for j in range(n):
            acc += M[i, j] * thdd[j]
        run += acc - bias[i]
        tau[i] = run
    return tau


@_jit
def body_shape_kernel(
    M: np.ndarray,
    bias: np.ndarray,
    h: np.ndarray,
    h_dot: np.ndarray,
    dPhi: np.ndarray,
    ddPhi: np.ndarray,
    b: np.ndarray,
    lam_dot: float,
    u_lam: float,
    u_phi0: float,
    kp: float,
    kd: float,
    KP: np.ndarray,
    KD: np.ndarray,
) -> np.ndarray:
    """Body-shape law, book eq. 1.31: the τ giving ḧ = −K_P h − K_D ḣ on the nominal model.

    φ̈ = Φ'' λ̇² + Φ' u_λ + b u_φ0 − K_P h − K_D ḣ, then τ from
    :func:`joint_acceleration_kernel`. The gains are the matrices KP, KD when they are
    (n−1)×(n−1), else the scalars kp, kd (pass empty 2-D arrays).
    """
    nj = h.shape[0]
    phi_ddot = np.empty(nj)
    l2 = lam_dot * lam_dot
    for i in range(nj):
        if KP.shape[0] > 0:
            kph = 0.0
            for j in range(nj):
                kph += KP[i, j] * h[j]
        else:
            kph = kp * h[i]
        if KD.shape[0] > 0:
            kdh = 0.0
            for j in range(nj):
                kdh += KD[i, j] * h_dot[j]
        else:
            kdh = kd * h_dot[i]
        phi_ddot[i] = ddPhi[i] * l2 + dPhi[i] * u_lam + b[i] * u_phi0 - kph - kdh
    return joint_acceleration_kernel(M, bias, phi_ddot)


# ============================================================================ Python wrappers
class Prepared(NamedTuple):
    """Constant arrays of one model for the kernels (see :func:`prepare`).

    Attributes:
        kind: ``"planar"``, ``"channel"`` or ``"chain"`` (any other ChainModel: loads only).
        prm: float64 parameter vector of the kernels.
        coef: default friction (tangential, normal) of a planar model, or (mu_fric, 0) for the
            channel.
        ml2V: m l² V (n×n).
        b: the offset vector (n−1), writeable copy.
        want_psi: Ψ4..ψ7 exist for this model (viscous, CM contact).
    """

    kind: str
    prm: np.ndarray
    coef: tuple[float, float]
    ml2V: np.ndarray
    b: np.ndarray
    want_psi: bool


_CACHE: weakref.WeakKeyDictionary[ChainModel, Prepared] = weakref.WeakKeyDictionary()
_EMPTY1 = np.empty(0)
_EMPTY2 = np.empty((0, 0))


def prepare(model: ChainModel) -> Prepared:
    """Build (once per model object; cached weakly) the kernel parameters of ``model``.

    The model is treated as immutable: change its parameters by building a new model.
    """
    p = _CACHE.get(model)
    if p is not None:
        return p
    m, l, J = float(model.m), float(model.l), float(model.J)
    ml2V = np.ascontiguousarray(m * l**2 * np.asarray(model.ops.V, dtype=np.float64))
    b = np.array(model.ops.b, dtype=np.float64)
    if isinstance(model, PlanarModel):
        s = 0.0 if model.contact_s is None else float(model.contact_s)
        law = 0.0 if model.law == "viscous" else 1.0
        prm = np.array([m, l, J, float(model.normal_load), float(model.friction.eps_v) ** 2, s, law])
        coef = (float(model.coef[0]), float(model.coef[1]))
        p = Prepared("planar", prm, coef, ml2V, b, model.law == "viscous" and model.contact_s is None)
    elif isinstance(model, ChannelModel):
        ch = model.channel
        prm = np.array([
            m, l, J, ch.a, ch.b, ch.width, ch.r_rub, ch.k_con, float(model.hertz_c), ch.mu_fric,
            ch.k_fric, ch.eps_slip, ch.mu_tau, _WALL_LAWS[ch.wall_law],
        ], dtype=np.float64)
        p = Prepared("channel", prm, (float(ch.mu_fric), 0.0), ml2V, b, False)
    else:
        prm = np.array([m, l, J, 0.0, 1.0, 0.0, 0.0])
        p = Prepared("chain", prm, (0.0, 0.0), ml2V, b, False)
    _CACHE[model] = p
    return p


def planar_rhs(model: PlanarModel, x: np.ndarray, tau: np.ndarray,
               coef: tuple[float, float] | None = None) -> np.ndarray:
    """Compiled :meth:`PlanarModel.rhs` (book eq. 1.8): ẋ at x = (θ, p, θ̇, ṗ), torque held."""
    p = _CACHE.get(model) or prepare(model)
    ct, cn = p.coef if coef is None else coef
    return planar_rhs_kernel(x, tau, p.prm, float(ct), float(cn))


def rk4_planar(model: PlanarModel, x: np.ndarray, tau: np.ndarray, coef: tuple[float, float] | None,
               dt: float, substeps: int = 1) -> np.ndarray:
    """Compiled ``integrate.rk4_hold(lambda y: model.rhs(y, tau, coef), x, dt, substeps)``."""
    if substeps < 1:
        raise ValueError(f"substeps = {substeps!r}: must be >= 1")
    p = _CACHE.get(model) or prepare(model)
    ct, cn = p.coef if coef is None else coef
    return rk4_hold_planar(x, tau, p.prm, float(ct), float(cn), float(dt), int(substeps))


def channel_rhs(model: ChannelModel, x: np.ndarray, tau: np.ndarray, mu: float | None = None) -> np.ndarray:
    """Compiled :meth:`ChannelModel.rhs` (book eqs. 6.23-6.24), torque held."""
    p = _CACHE.get(model) or prepare(model)
    return channel_rhs_kernel(x, tau, p.prm, p.coef[0] if mu is None else float(mu))


def rk4_channel(model: ChannelModel, x: np.ndarray, tau: np.ndarray, dt: float, substeps: int = 1,
                mu: float | None = None) -> np.ndarray:
    """Compiled ``integrate.rk4_hold(lambda y: model.rhs(y, tau, mu), x, dt, substeps)``."""
    if substeps < 1:
        raise ValueError(f"substeps = {substeps!r}: must be >= 1")
    p = _CACHE.get(model) or prepare(model)
    return rk4_hold_channel(x, tau, p.prm, p.coef[0] if mu is None else float(mu), float(dt), int(substeps))


def _as_link_array(v: np.ndarray | float, n: int) -> np.ndarray:
    if isinstance(v, np.ndarray) and v.dtype == np.float64 and v.ndim == 1:
        return v
    return np.ascontiguousarray(np.broadcast_to(np.asarray(v, dtype=np.float64), (n,)))


def constraint_terms(
    model: PlanarModel | ChainModel,
    gait: Serpenoid,
    theta: np.ndarray,
    theta_dot: np.ndarray,
    p_dot: np.ndarray,
    lam: float,
    lam_dot: float,
    phi0: float,
    phi0_dot: float,
    loads: tuple[np.ndarray, np.ndarray, np.ndarray | float] | None = None,
    coef: tuple[float, float] | None = None,
) -> ConstraintTerms:
    """Compiled :func:`snake_mj.analytic.constraint.constraint_terms` (book eqs. 1.29-1.38).

    Same arguments and result (a :class:`ConstraintTerms`). Ψ4..ψ7 (eq. 1.37) are filled for a
    viscous PlanarModel with CM contact and ``loads=None``, else None, as in numpy.
    """
    p = _CACHE.get(model) or prepare(model)
    if loads is None:
        if p.kind != "planar":
            raise TypeError("constraint_terms: a model other than PlanarModel must pass loads=")
        ct, cn = p.coef if coef is None else coef
        Fx = Fy = te = _EMPTY1
        want = p.want_psi
    else:
        ct, cn = p.coef if (coef is None or p.kind != "planar") else coef
        n = theta.shape[0]
        Fx, Fy, te = (_as_link_array(v, n) for v in loads)
        want = False
    (M, W, bias, p_ddot, scal, Psi4, psi5, psi6, psi7, g_sigma, h, h_dot, Phi, dPhi,
     ddPhi) = constraint_kernel(theta, theta_dot, p_dot, p.prm, p.ml2V, p.b, float(ct), float(cn),
                                float(gait.alpha), float(gait.delta), float(lam), float(lam_dot),
                                float(phi0), float(phi0_dot), Fx, Fy, te, want)
    psi1, psi2, psi3, vt, vn, f2, f3 = scal.tolist()
    if not want:
        Psi4 = psi5 = psi6 = psi7 = None
    return ConstraintTerms(
        M=M, W=W, bias=bias, p_ddot=p_ddot, psi1=psi1, psi2=psi2, psi3=psi3,
        Psi4=Psi4, psi5=psi5, psi6=psi6, psi7=psi7, vt=vt, vn=vn, f2=f2, f3=f3,
        g_sigma=g_sigma, h=h, h_dot=h_dot, Phi=Phi, dPhi=dPhi, ddPhi=ddPhi,
    )


def _gain(K: np.ndarray | float) -> tuple[float, np.ndarray]:
    if np.ndim(K) == 2:
        return 0.0, np.ascontiguousarray(K, dtype=np.float64)
    return float(K), _EMPTY2


def body_shape_torque(
    terms: ConstraintTerms,
    ops: Operators,
    lam_dot: float,
    u_lam: float,
    u_phi0: float,
    KP: np.ndarray | float = 0.0,
    KD: np.ndarray | float = 0.0,
) -> np.ndarray:
    """Compiled :func:`snake_mj.analytic.constraint.body_shape_torque` (book eq. 1.31).

    τ = (D M⁻¹ Dᵀ)⁻¹ [−D M⁻¹ bias + Φ'' λ̇² + Φ' u_λ + b u_φ0 − K_P h − K_D ḣ]; K_P, K_D
    scalars (times I) or (n−1)×(n−1) matrices.
    """
    kp, KPm = _gain(KP)
    kd, KDm = _gain(KD)
    b = ops.b if ops.b.flags.writeable else _writeable_b(ops)
    return body_shape_kernel(terms.M, terms.bias, terms.h, terms.h_dot, terms.dPhi, terms.ddPhi, b,
                             float(lam_dot), float(u_lam), float(u_phi0), kp, kd, KPm, KDm)


_B_COPIES: dict[int, tuple[Operators, np.ndarray]] = {}


def _writeable_b(ops: Operators) -> np.ndarray:
    """A writeable float64 copy of ops.b (the operators' arrays are read-only; one compiled
    specialization for writeable arrays serves every caller). Operators are lru-cached, so
    this dict stays small."""
    hit = _B_COPIES.get(id(ops))
    if hit is not None and hit[0] is ops:
        return hit[1]
    b = np.array(ops.b, dtype=np.float64)
    _B_COPIES[id(ops)] = (ops, b)
    return b


def joint_acceleration_torque(M: np.ndarray, bias: np.ndarray, ops: Operators, phi_ddot: np.ndarray) -> np.ndarray:
    """Compiled :func:`snake_mj.analytic.constraint.joint_acceleration_torque`::

        τ = (D M⁻¹ Dᵀ)⁻¹ [φ̈ − D M⁻¹ bias]   from M θ̈ = bias + Dᵀ τ (book eq. 1.8).

    ``ops`` is accepted for signature compatibility (D's structure is built in).
    """
    return joint_acceleration_kernel(M, bias, phi_ddot)
