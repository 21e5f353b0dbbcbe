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
    channel_loads(model, x, mu=None) -> [F_x; F_y; τ_e]  # = ChannelModel.loads, flat (eqs. 6.2-6.22)
    rk4_channel(model, x, tau, dt, substeps, mu=None) -> x(t + dt)
    constraint_terms(model, gait, theta, theta_dot, p_dot, lam, lam_dot, phi0, phi0_dot,
                     loads=None, coef=None) -> ConstraintTerms        (book eqs. 1.29-1.38)
    body_shape_torque(terms, ops, lam_dot, u_lam, u_phi0, KP=0.0, KD=0.0) -> τ   (book eq. 1.31)
    joint_acceleration_torque(M, bias, ops, phi_ddot) -> τ

Example (one control step of a user's controller and of the analytic plant)::

    from snake_mj.analytic import fast
    terms = fast.constraint_terms(nominal, gait, theta, theta_dot, p_dot, lam, lam_dot, phi0, phi0_dot)
    tau = fast.body_shape_torque(terms, nominal.ops, lam_dot, u_lam, u_phi0, KP, KD)
    x = fast.rk4_planar(plant_model, x, tau, coef, dt, substeps)

The compiled kernels (callable from a user's own ``numba.njit`` code too) take float64 arrays
and scalars only; ``prepare(model)`` builds their constant arrays once per model::

    rk4_hold_chain(x, tau, prm, c1, c2, dt, substeps) -> x(t + dt), or ẋ when substeps = 0
        planar: prm = prepare(m).prm, (c1, c2) = (c_t, c_n); channel: (c1, c2) = (μ, 0).
        ``rk4_hold_planar`` is the same kernel. One kernel serves both models so that the RK4
        driver and the O(n) chain solve compile once.
    constraint_kernel(theta, theta_dot, p_dot, cst, ct, cn, alpha, delta, lam, lam_dot, phi0,
                      phi0_dot, loads, want_psi) -> (M, W, vec)   (vec sliced by vec_layout(n))
    torque_kernel(M, v, b, lam_dot, u_lam, u_phi0, kp, kd, KP, KD, given) -> τ
        body-shape law from constraint_kernel's vec v, or (given) v = [bias; φ̈]
    constraint_inline, torque_inline, rk4_hold_inline
        the same three kernels for a compiled caller to inline (numba ``inline="always"``; the
        caller should use ``error_model="numpy"``, theirs): compiled once with the caller
        instead of alone and again inside it (what the C1 step and the analytic plant do)

Arrays should be float64 and C-contiguous (other layouts or dtypes work but compile one more
specialization on first use). Kernels compile lazily on first use and are cached on disk
(numba's ``__pycache__`` next to this file, or ``NUMBA_CACHE_DIR``); no fastmath, and
``error_model="numpy"`` (division by zero gives inf/nan as in numpy, no exception checks).

How the kernels map to the book's equations (n links, x = (θ, p, θ̇, ṗ), length 2n + 4):

* Link CM velocities ``Ẋ = l Nᵀ Sθ θ̇ + e ṗ_x``, ``Ẏ = −l Nᵀ Cθ θ̇ + e ṗ_y`` (book eq. 1.4)
  and positions (eq. 1.3) in O(n): with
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
* Channel loads (book eqs. 6.2-6.22 as read in :mod:`snake_mj.analytic.channel`): extreme
  points, gated Hertz force, wall friction law, exact moment arms, joint damping.
* RK4: the arithmetic of :func:`snake_mj.integrate.rk4_hold` step by step (stage states
  x + (h/2) k, final x + (h/6)(k1 + 2 k2 + 2 k3 + k4)).
* Constraint terms (book eqs. 1.29, 1.31, 1.33, 1.36-1.37): M, W are built densely (O(n²),
  they are returned) with cos(θ_i − θ_j) = cos θ_i cos θ_j + sin θ_i sin θ_j; eᵀ M H is a
  prefix sum of eᵀ M and H v a suffix sum, so ψ1..ψ3 and Ψ4..ψ7 cost O(n) on top.
* Joint-acceleration torque ``τ = (D M⁻¹ Dᵀ)⁻¹ [φ̈ − D M⁻¹ bias]`` without any factorization:
  it is the τ of the unique solution of ``M θ̈ = bias + Dᵀ τ``, ``D θ̈ = φ̈``. With
  θ̈ = H φ̈ + e θ̈_n (D H = I, D e = 0), eᵀ Dᵀ = 0 gives
  ``θ̈_n = (eᵀ bias − eᵀ M H φ̈) / eᵀ M e`` (the ψ1-ψ3 formula of eq. 1.33), then
  r = M θ̈ − bias = Dᵀ τ and τ_k = Σ_{i≤k} r_i. O(n²) (one product with M).
"""

from __future__ import annotations

import dataclasses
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
    "ChannelLoads",
    "Prepared",
    "body_shape_torque",
    "channel_loads",
    "channel_loads_kernel",
    "channel_rate_kernel",
    "channel_rhs",
    "constraint_inline",
    "constraint_kernel",
    "constraint_terms",
    "joint_acceleration_torque",
    "planar_rhs",
    "prepare",
    "rk4_channel",
    "rk4_hold_chain",
    "rk4_hold_inline",
    "rk4_hold_planar",
    "rk4_planar",
    "torque_inline",
    "torque_kernel",
    "vec_layout",
]

_jit = numba.njit(cache=True, fastmath=False, error_model="numpy")
# internal helpers are only called from compiled code: no CPython/cfunc wrappers to build
_jit_inner = numba.njit(
    cache=True, fastmath=False, error_model="numpy", no_cpython_wrapper=True, no_cfunc_wrapper=True
)
# the same kernels inlined into a compiled caller (numba IR inlining, same operations): a call
# between compiled functions links the callee's module into the caller's and LLVM optimizes the
# callee a second time there; inlined, it is compiled once (measured: cold start-up 13.9 → ~11 s).
# A caller must use error_model="numpy" (the callee's) so that a division keeps its meaning.
_jit_inline = numba.njit(inline="always", fastmath=False, error_model="numpy")

# ---------------------------------------------------------------------------- parameter layout
# prm[0] is the model kind: 0 planar, 1 channel, 2 any other chain (constraint terms with loads)
_KIND_PLANAR, _KIND_CHANNEL, _KIND_CHAIN = 0.0, 1.0, 2.0
# planar prm: [kind, m, l, J, normal_load, eps_v², contact_s (0 = CM), law (0 viscous, 1 coulomb)]
_P_KIND, _P_M, _P_L, _P_J, _P_NLOAD, _P_EPS2, _P_S, _P_LAW = range(8)
# channel prm: [kind, m, l, J, a, b, width, r_rub, k_con, hertz_c, mu_fric, k_fric, eps_slip, mu_tau, law,
#               damping (0 link, 1 joint)]
(_C_KIND, _C_M, _C_L, _C_J, _C_A, _C_B, _C_W, _C_RRUB, _C_KCON, _C_HERTZ, _C_MU, _C_KFRIC, _C_EPS, _C_MUTAU,
 _C_LAW, _C_DAMP) = range(16)
_WALL_LAWS = {"book": 0.0, "coulomb": 1.0, "ratchet": 2.0}
_DAMPING_FORMS = {"link": 0.0, "joint": 1.0}
_N_WORK = 18  # the per-call workspace is one flat array of _N_WORK·n floats


# ============================================================================ O(n) chain pieces
@_jit_inner
def _nt_apply(w: np.ndarray, out: np.ndarray) -> None:
    """out = Nᵀ w in O(n): zero-mean solution of out_{k+1} = out_k − (w_k + w_{k+1})."""
    n = w.shape[0]
    out[0] = 0.0
    for k in range(n - 1):
        out[k + 1] = out[k] - (w[k] + w[k + 1])
    acc = 0.0
    for k in range(n):
        acc += out[k]
    mean = acc / n
    for k in range(n):
        out[k] -= mean


@_jit_inner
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


@_jit_inner
def _chain_accel(c, s, theta_dot, Fx, Fy, tau_e, tau, m, l, J, out, work) -> None:
    """θ̈ (into out[n+2 : 2n+2]) and p̈ (out[2n+2 :]) of book eq. 1.8 for per-link loads.

    O(n) block-tridiagonal joint-force solve (see the module docstring); ``work`` holds at
    least 9 n floats. Q = τ_e + Dᵀτ.
    """
    n = c.shape[0]
    nj = n - 1
    Q = work[0:n]
    G = work[n : 5 * n]
    z = work[5 * n : 7 * n]
    lam = work[7 * n : 9 * n]
    for i in range(n):
        d = 0.0
        if i < nj:
            d += tau[i]
        if i > 0:
            d -= tau[i - 1]
        Q[i] = tau_e[i] + d
    im = 1.0 / m
    k = l * l / J
    lJ = l / J
    gxx = 0.0
    gxy = 0.0
    gyx = 0.0
    gyy = 0.0
    zx = 0.0
    zy = 0.0
    for j in range(nj):
        uxa = -s[j]
        uya = c[j]
        uxb = -s[j + 1]
        uyb = c[j + 1]
        # diagonal block D_j and right-hand side r_j
        sxx = 2.0 * im + k * (uxa * uxa + uxb * uxb)
        sxy = k * (uxa * uya + uxb * uyb)
        syy = 2.0 * im + k * (uya * uya + uyb * uyb)
        wa = theta_dot[j] * theta_dot[j]
        wb = theta_dot[j + 1] * theta_dot[j + 1]
        rx = l * (c[j] * wa + c[j + 1] * wb) - (Fx[j] - Fx[j + 1]) * im - lJ * (Q[j] * uxa + Q[j + 1] * uxb)
        ry = l * (s[j] * wa + s[j + 1] * wb) - (Fy[j] - Fy[j + 1]) * im - lJ * (Q[j] * uya + Q[j + 1] * uyb)
        if j > 0:
            # B_{j−1} = −(1/m) I + k u_j u_jᵀ couples joints j−1 and j (they share link j)
            bxx = -im + k * uxa * uxa
            bxy = k * uxa * uya
            byy = -im + k * uya * uya
            sxx -= bxx * gxx + bxy * gyx
            sxy -= bxx * gxy + bxy * gyy
            syy -= bxy * gxy + byy * gyy
            rx -= bxx * zx + bxy * zy
            ry -= bxy * zx + byy * zy
        det = sxx * syy - sxy * sxy
        ixx = syy / det
        ixy = -sxy / det
        iyy = sxx / det
        zx = ixx * rx + ixy * ry
        zy = ixy * rx + iyy * ry
        z[2 * j] = zx
        z[2 * j + 1] = zy
        # G_j = S_j⁻¹ B_j, B_j = −(1/m) I + k u_{j+1} u_{j+1}ᵀ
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
    # back substitution h_j = z_j − G_j h_{j+1} (h_{n−1} = 0)
    hx = 0.0
    hy = 0.0
    for j in range(nj - 1, -1, -1):
        ox = z[2 * j] - (G[4 * j] * hx + G[4 * j + 1] * hy)
        oy = z[2 * j + 1] - (G[4 * j + 2] * hx + G[4 * j + 3] * hy)
        hx = ox
        hy = oy
        lam[2 * j] = hx
        lam[2 * j + 1] = hy
    sx = 0.0
    sy = 0.0
    for i in range(n):
        ax = 0.0
        ay = 0.0
        if i > 0:
            ax += lam[2 * i - 2]
            ay += lam[2 * i - 1]
        if i < nj:
            ax += lam[2 * i]
            ay += lam[2 * i + 1]
        out[n + 2 + i] = (Q[i] + l * (-s[i] * ax + c[i] * ay)) / J
        sx += Fx[i]
        sy += Fy[i]
    inv_nm = 1.0 / (n * m)
    out[2 * n + 2] = sx * inv_nm
    out[2 * n + 3] = sy * inv_nm


# ============================================================================ planar model
@_jit_inner
def _planar_loads(c, s, theta_dot, pdx, pdy, ct, cn, prm, Fx, Fy, tau_e, work) -> None:
    """Link CM velocities, then per-link friction (F_x, F_y, τ_e) (PlanarModel.ground_friction).

    Ẋ = l Nᵀ(Sθ θ̇) + ṗ_x, Ẏ = −l Nᵀ(Cθ θ̇) + ṗ_y; the laws as PlanarModel.link_frame_force
    (viscous: a point carrying ``load`` of the link has f = −load (c_t v_t, c_n v_n); Coulomb:
    f = −load m g (μ_t² v_t, μ_n² v_n)/sqrt((μ_t v_t)² + (μ_n v_n)² + ε_v²)). ``work``: 3 n.
    """
    n = c.shape[0]
    l = prm[_P_L]
    Xd = work[0:n]
    Yd = work[n : 2 * n]
    tmp = work[2 * n : 3 * n]
    for i in range(n):
        tmp[i] = s[i] * theta_dot[i]
    _nt_apply(tmp, Xd)
    for i in range(n):
        tmp[i] = c[i] * theta_dot[i]
    _nt_apply(tmp, Yd)
    coulomb = prm[_P_LAW] != 0.0
    nload = prm[_P_NLOAD]
    eps2 = prm[_P_EPS2]
    sc = prm[_P_S]
    npts = 1 if sc == 0.0 else 2
    load = 1.0 if sc == 0.0 else 0.5
    for i in range(n):
        xd = l * Xd[i] + pdx
        yd = -l * Yd[i] + pdy
        vt = xd * c[i] + yd * s[i]
        vn0 = -xd * s[i] + yd * c[i]
        ft = 0.0
        fn = 0.0
        te = 0.0
        for k in range(npts):
            if npts == 1:
                off = 0.0
                vn = vn0
            else:
                off = -sc if k == 0 else sc
                vn = vn0 + off * theta_dot[i]
            if coulomb:
                N = load * nload
                sq = math.sqrt((ct * vt) * (ct * vt) + (cn * vn) * (cn * vn) + eps2)
                ftk = -N * ct * ct * vt / sq
                fnk = -N * cn * cn * vn / sq
            else:
                ftk = -load * ct * vt
                fnk = -load * cn * vn
            if k == 0:
                ft = ftk
                fn = fnk
                if npts == 2:
                    te = off * fnk
            else:
                ft = ft + ftk
                fn = fn + fnk
                te = te + off * fnk
        tau_e[i] = te
        Fx[i] = ft * c[i] - fn * s[i]
        Fy[i] = ft * s[i] + fn * c[i]


# ============================================================================ channel model
@_jit_inner
def _channel_loads(x, prm, mu, c, s, Fx, Fy, te, work) -> None:
    """Wall loads (F_x, F_y, τ_e + damping) at x (ChannelModel.loads, book eqs. 6.2-6.22).

    ``c``, ``s`` hold cos θ, sin θ; ``work`` holds 4 n floats.
    """
    n = c.shape[0]
    l = prm[_C_L]
    a = prm[_C_A]
    b = prm[_C_B]
    X = work[0:n]
    Y = work[n : 2 * n]
    Yd = work[2 * n : 3 * n]
    tmp = work[3 * n : 4 * n]
    theta_dot = x[n + 2 : 2 * n + 2]
    for i in range(n):
        tmp[i] = c[i] * theta_dot[i]
    _nt_apply(c, X)
    _nt_apply(s, Y)
    _nt_apply(tmp, Yd)
    px = x[n]
    py = x[n + 1]
    pdy = x[2 * n + 3]
    aa = a * a
    bb = b * b
    r_rub = prm[_C_RRUB]
    k_con = prm[_C_KCON]
    hz = prm[_C_HERTZ]
    k = prm[_C_KFRIC]
    eps = prm[_C_EPS]
    law = prm[_C_LAW]
    mu_tau = prm[_C_MUTAU]
    joint_damping = prm[_C_DAMP] == 1.0
    width = prm[_C_W]
    for i in range(n):
        Xi = -l * X[i] + px
        Yi = -l * Y[i] + py
        Yd_i = -l * Yd[i] + pdy
        # extreme points (eqs. 6.2-6.3)
        w = math.sqrt(bb * c[i] * c[i] + aa * s[i] * s[i])
        dy = (aa - bb) * c[i] * s[i] / w
        xl = Xi - w
        yl = Yi + dy
        xr = Xi + w
        yr = Yi - dy
        Nl = 0.0
        Nr = 0.0
        Cl = 0.0
        Cr = 0.0
        for side in range(2):
            # gated penetration δ(g) and Hertz force P(δ) (ChannelModel.normal_force)
            gap = xl if side == 0 else width - xr
            xg = r_rub - gap
            d = xg * 0.5 * (1.0 + math.tanh(k_con * xg))
            if d < 0.0:
                d = 0.0
            P = hz * d * math.sqrt(d)
            normal = P if side == 0 else -P
            # wall friction along +Y at the material point (ChannelModel.wall_friction)
            slip = Yd_i + theta_dot[i] * ((xl if side == 0 else xr) - Xi)
            if law == 0.0:
                C = mu * (1.0 - math.tanh(k * slip)) * abs(normal)
            elif law == 2.0:
                C = -mu * (1.0 - math.tanh(k * slip)) * abs(normal) * math.tanh(slip / eps)
            else:
                C = -mu * abs(normal) * math.tanh(k * slip)
            if side == 0:
                Nl = normal
                Cl = C
            else:
                Nr = normal
                Cr = C
        Fx[i] = Nl + Nr
        Fy[i] = Cl + Cr
        # damping folded into τ_e (ChannelModel.damping_torque): −μ_τ θ̇ (link form) or the
        # joint form −Dᵀ(μ_τ D θ̇), φ̇ = −diff θ̇
        if joint_damping:
            dmp = 0.0
            if i < n - 1:
                dmp = dmp - mu_tau * -(theta_dot[i + 1] - theta_dot[i])
            if i > 0:
                dmp = dmp + mu_tau * -(theta_dot[i] - theta_dot[i - 1])
        else:
            dmp = -mu_tau * theta_dot[i]
        te[i] = ((xl - Xi) * Cl - (yl - Yi) * Nl + (xr - Xi) * Cr - (yr - Yi) * Nr) + dmp


@_jit
def channel_loads_kernel(x: np.ndarray, prm: np.ndarray, mu: float, out: np.ndarray) -> None:
    """[F_x; F_y; τ_e + damping] (3n) of the channel model at x into ``out``
    (:meth:`ChannelModel.loads` flattened; ``prm`` = ``prepare(model).prm``)."""
    n = (x.shape[0] - 4) // 2
    work = np.empty(6 * n)
    c = work[0:n]
    s = work[n : 2 * n]
    for i in range(n):
        c[i] = math.cos(x[i])
        s[i] = math.sin(x[i])
    _channel_loads(x, prm, mu, c, s, out[0:n], out[n : 2 * n], out[2 * n : 3 * n], work[2 * n :])


@_jit
def channel_rate_kernel(x: np.ndarray, prm: np.ndarray, floor_force: float) -> float:
    """:meth:`ChannelModel.stiffness_rate` at the state x (1/s): per link and wall, the Hertz
    spring and the wall law's slope at the larger of the force now and ``floor_force``, over the
    link's inverse mass at its extreme point 1/m + w²/J."""
    n = (x.shape[0] - 4) // 2
    m = prm[_C_M]
    l = prm[_C_L]
    J = prm[_C_J]
    aa = prm[_C_A] * prm[_C_A]
    bb = prm[_C_B] * prm[_C_B]
    hz = prm[_C_HERTZ]
    r_rub = prm[_C_RRUB]
    k_con = prm[_C_KCON]
    width = prm[_C_W]
    slope = prm[_C_MU] * prm[_C_KFRIC]
    if prm[_C_LAW] == 2.0:
        slope = prm[_C_MU] * (prm[_C_KFRIC] + 2.0 / prm[_C_EPS])
    work = np.empty(2 * n)
    c = work[0:n]
    X = work[n : 2 * n]
    for i in range(n):
        c[i] = math.cos(x[i])
    _nt_apply(c, X)
    px = x[n]
    rate = 0.0
    for i in range(n):
        th = x[i]
        ci = c[i]
        si = math.sin(th)
        w = math.sqrt(bb * ci * ci + aa * si * si)
        Xi = -l * X[i] + px
        force = floor_force
        for side in range(2):
            gap = Xi - w if side == 0 else width - (Xi + w)
            xg = r_rub - gap
            d = xg * 0.5 * (1.0 + math.tanh(k_con * xg))
            if d > 0.0:
                P = hz * d * math.sqrt(d)
                if P > force:
                    force = P
        inv_mass = 1.0 / m + w * w / J
        depth = (force / hz) ** (2.0 / 3.0)
        omega = math.sqrt(1.5 * hz * math.sqrt(depth) * inv_mass)
        fric = slope * force * inv_mass
        if omega > rate:
            rate = omega
        if fric > rate:
            rate = fric
    return rate


def rk4_hold_chain(
    x: np.ndarray, tau: np.ndarray, prm: np.ndarray, c1: float, c2: float, dt: float, substeps: int
) -> np.ndarray:
    """One control period of the planar or channel model: ``substeps`` RK4 steps, τ held.

    Same arithmetic as :func:`snake_mj.integrate.rk4_hold` with ``PlanarModel.rhs`` (book
    eq. 1.8) or ``ChannelModel.rhs`` (book eqs. 6.23-6.24). ``substeps = 0`` returns the
    right-hand side ẋ at x instead. (One kernel serves both models so that the RK4 driver and
    the chain solve compile once.)

    Args:
        x: flat state (θ, p, θ̇, ṗ), length 2n + 4.
        tau: joint torques, length n − 1.
        prm: ``prepare(model).prm``; its first entry selects the model.
        c1, c2: planar: the tangential and normal friction coefficients; channel: the wall
            friction coefficient μ and (unused) 0.
        dt: control period (s).
        substeps: RK4 steps per period (0: return ẋ).
    """
    n = tau.shape[0] + 1
    nx = 2 * n + 4
    planar = prm[0] == _KIND_PLANAR
    m = prm[_P_M]
    l = prm[_P_L]
    J = prm[_P_J]
    nw = _N_WORK * n
    work = np.empty(nw + 5 * nx)  # one scratch allocation: work rows, 4 stages, stage state
    c = work[0:n]
    s = work[n : 2 * n]
    Fx = work[2 * n : 3 * n]
    Fy = work[3 * n : 4 * n]
    te = work[4 * n : 5 * n]
    rest = work[5 * n : nw]
    K = work[nw : nw + 4 * nx]
    xt = work[nw + 4 * nx :]
    xc = np.empty(nx)  # the result
    for i in range(nx):
        xc[i] = x[i]
    nsub = substeps if substeps > 0 else 1
    nst = 4 if substeps > 0 else 1
    h = dt / nsub
    hh = 0.5 * h
    h6 = h / 6.0
    for _ in range(nsub):
        for st in range(nst):
            if st == 0:
                for i in range(nx):
                    xt[i] = xc[i]
            elif st < 3:
                for i in range(nx):
                    xt[i] = xc[i] + hh * K[(st - 1) * nx + i]
            else:
                for i in range(nx):
                    xt[i] = xc[i] + h * K[2 * nx + i]
            # ẋ at xt (the model's rhs) into the stage slot
            out = K[st * nx : (st + 1) * nx]
            for i in range(n):
                c[i] = math.cos(xt[i])
                s[i] = math.sin(xt[i])
                out[i] = xt[n + 2 + i]
            out[n] = xt[2 * n + 2]
            out[n + 1] = xt[2 * n + 3]
            theta_dot = xt[n + 2 : 2 * n + 2]
            if planar:
                _planar_loads(c, s, theta_dot, xt[2 * n + 2], xt[2 * n + 3], c1, c2, prm, Fx, Fy, te, rest)
            else:
                _channel_loads(xt, prm, c1, c, s, Fx, Fy, te, rest)
            _chain_accel(c, s, theta_dot, Fx, Fy, te, tau, m, l, J, out, rest)
        if substeps <= 0:
            for i in range(nx):
                xc[i] = K[i]
            return xc
        for i in range(nx):
            xc[i] = xc[i] + h6 * (K[i] + 2.0 * K[nx + i] + 2.0 * K[2 * nx + i] + K[3 * nx + i])
    return xc


rk4_hold_inline = _jit_inline(rk4_hold_chain)
rk4_hold_chain = _jit(rk4_hold_chain)
rk4_hold_planar = rk4_hold_chain
"""``rk4_hold_chain`` with a planar ``prm`` and (c1, c2) = (c_t, c_n) (alias, same kernel)."""


# ============================================================================ constraint terms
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
    m = prm[_P_M]
    l = prm[_P_L]
    J = prm[_P_J]
    work = np.empty(_N_WORK * n)
    vec = np.empty(18 + 6 * n)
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
        # θ̇ through a writable copy: the RK4's call of _planar_loads passes one, and equal argument
        # types share one compiled specialization (a read-only θ̇ compiled a second one: 0.7 s)
        tdw = work[13 * n : 14 * n]
        for i in range(n):
            tdw[i] = theta_dot[i]
        _planar_loads(c, s, tdw, p_dot[0], p_dot[1], ct, cn, prm, Fx, Fy, te, work[9 * n : 12 * n])
    else:
        for i in range(n):
            Fx[i] = loads[i]
            Fy[i] = loads[n + i]
            te[i] = loads[2 * n + i]
    # bias = W θ̇² + l (Sθ N F_x − Cθ N F_y) + τ_e
    _n_apply(Fx, tmp)
    _n_apply(Fy, tmp2)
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
    o = n
    pddx = sx / (n * m)
    pddy = sy / (n * m)
    vec[o] = pddx
    vec[o + 1] = pddy
    # gait Φ(λ) = α sin(λ + iδ) (eq. 1.28), stored at the end
    oh = 23 + n
    ohd = oh + nj
    oP = ohd + nj
    odP = oP + nj
    oddP = odP + nj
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
    o = n + 2
    vec[o] = (sb - a1 * (lam_dot * lam_dot)) / eMe
    vec[o + 1] = psi2
    vec[o + 2] = psi3
    # head-frame CM velocity and its rates (eqs. 1.36-1.37)
    thn = theta[nj]
    cu = math.cos(thn)
    su = math.sin(thn)
    vt = cu * p_dot[0] + su * p_dot[1]
    vn = -su * p_dot[0] + cu * p_dot[1]
    vec[o + 3] = vt
    vec[o + 4] = vn
    vec[o + 5] = theta_dot[nj] * vn + (cu * pddx + su * pddy)
    vec[o + 6] = -theta_dot[nj] * vt + (-su * pddx + cu * pddy)
    o = n + 9
    vec[o] = psi2
    vec[o + 1] = psi3
    vec[o + 2] = 1.0
    vec[o + 3] = 0.0
    o = n + 13
    for i in range(10):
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
            _nt_apply(tmp, Fx)  # Fx, Fy are free now
            _nt_apply(tmp2, Fy)
            qx = 0.0
            qy = 0.0
            for i in range(n):
                qx += qxx[i] * Fx[i] + qxy[i] * -Fy[i]
                qy += qxy[i] * Fx[i] + qyy[i] * -Fy[i]
            vec[o + 4 + 2 * which] = -kk * l * qx
            vec[o + 5 + 2 * which] = -kk * l * qy
    return M, W, vec


constraint_inline = _jit_inline(constraint_kernel)
constraint_kernel = _jit(constraint_kernel)


@_jit_inner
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
        oh = 23 + n
        h = v[oh : oh + nj]
        h_dot = v[oh + nj : oh + 2 * nj]
        dPhi = v[oh + 3 * nj : oh + 4 * nj]
        ddPhi = v[oh + 4 * nj : oh + 5 * nj]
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


torque_inline = _jit_inline(torque_kernel)
torque_kernel = _jit(torque_kernel)


def vec_layout(n: int) -> dict[str, slice]:
    """Slices of the flat vector returned by :func:`constraint_kernel` (n links)."""
    nj = n - 1
    o = 23 + n
    return dict(
        bias=slice(0, n), p_ddot=slice(n, n + 2), scal=slice(n + 2, n + 9), g_sigma=slice(n + 9, n + 13),
        Psi4=slice(n + 13, n + 17), psi5=slice(n + 17, n + 19), psi6=slice(n + 19, n + 21),
        psi7=slice(n + 21, n + 23), h=slice(o, o + nj), h_dot=slice(o + nj, o + 2 * nj),
        Phi=slice(o + 2 * nj, o + 3 * nj), dPhi=slice(o + 3 * nj, o + 4 * nj),
        ddPhi=slice(o + 4 * nj, o + 5 * nj),
    )


# ============================================================================ Python wrappers
class Prepared(NamedTuple):
    """Constant arrays of one model for the kernels (see :func:`prepare`).

    Attributes:
        kind: ``"planar"``, ``"channel"`` or ``"chain"`` (another ChainModel: ``loads=`` only).
        prm: float64 parameter vector of the kernels.
        coef: default (tangential, normal) friction of a planar model; (μ_fric, 0) for the
            channel.
        cst: constants of :func:`constraint_kernel`: [m l² V (n², row-major); b (n−1); prm].
        want_psi: Ψ4..ψ7 exist for this model (viscous law, CM contact).
        layout: :func:`vec_layout` of n.
        slices: the layout's slices in the order of :data:`_SLICE_ORDER`.
    """

    kind: str
    prm: np.ndarray
    coef: tuple[float, float]
    cst: np.ndarray
    want_psi: bool
    layout: dict[str, slice]
    slices: tuple[slice, ...]


_SLICE_ORDER = ("bias", "p_ddot", "scal", "g_sigma", "Psi4", "psi5", "psi6", "psi7", "h", "h_dot", "Phi", "dPhi",
                "ddPhi")
_CACHE: weakref.WeakKeyDictionary[ChainModel, Prepared] = weakref.WeakKeyDictionary()
_EMPTY1 = np.empty(0)
_EMPTY2 = np.empty((0, 0))


def prepare(model: ChainModel) -> Prepared:
    """The kernel parameters of ``model``, built once per model object (cached weakly).

    The model is treated as immutable: to change its parameters build a new model.
    """
    p = _CACHE.get(model)
    if p is not None:
        return p
    m, l, J = float(model.m), float(model.l), float(model.J)
    ml2V = m * l**2 * np.asarray(model.ops.V, dtype=np.float64)
    head = np.concatenate((ml2V.ravel(), np.asarray(model.ops.b, dtype=np.float64)))
    layout = vec_layout(model.n)
    slices = tuple(layout[k] for k in _SLICE_ORDER)
    if isinstance(model, PlanarModel):
        s = 0.0 if model.contact_s is None else float(model.contact_s)
        law = 0.0 if model.law == "viscous" else 1.0
        prm = np.array([_KIND_PLANAR, m, l, J, float(model.normal_load), float(model.friction.eps_v) ** 2, s, law])
        coef = (float(model.coef[0]), float(model.coef[1]))
        want = model.law == "viscous" and model.contact_s is None
        p = Prepared("planar", prm, coef, np.concatenate((head, prm)), want, layout, slices)
    elif isinstance(model, ChannelModel):
        ch = model.channel
        prm = np.array([
            _KIND_CHANNEL, m, l, J, ch.a, ch.b, ch.width, ch.r_rub, ch.k_con, float(model.hertz_c), ch.mu_fric,
            ch.k_fric, ch.eps_slip, ch.mu_tau, _WALL_LAWS[ch.wall_law], _DAMPING_FORMS[ch.damping],
        ], dtype=np.float64)
        p = Prepared("channel", prm, (float(ch.mu_fric), 0.0), np.concatenate((head, prm)), False, layout, slices)
    else:
        prm = np.array([_KIND_CHAIN, m, l, J, 0.0, 1.0, 0.0, 0.0])
        p = Prepared("chain", prm, (0.0, 0.0), np.concatenate((head, prm)), False, layout, slices)
    _CACHE[model] = p
    return p


def planar_rhs(model: PlanarModel, x: np.ndarray, tau: np.ndarray,
               coef: tuple[float, float] | None = None) -> np.ndarray:
    """Compiled :meth:`PlanarModel.rhs` (book eq. 1.8): ẋ at x = (θ, p, θ̇, ṗ), torque held."""
    p = _CACHE.get(model) or prepare(model)
    if p.kind != "planar":
        raise TypeError(f"planar_rhs needs a PlanarModel, got {type(model).__name__}")
    ct, cn = p.coef if coef is None else coef
    return rk4_hold_chain(x, tau, p.prm, float(ct), float(cn), 0.0, 0)


def rk4_planar(model: PlanarModel, x: np.ndarray, tau: np.ndarray, coef: tuple[float, float] | None,
               dt: float, substeps: int = 1) -> np.ndarray:
    """Compiled ``integrate.rk4_hold(lambda y: model.rhs(y, tau, coef), x, dt, substeps)``."""
    if substeps < 1:
        raise ValueError(f"substeps = {substeps!r}: must be >= 1")
    p = _CACHE.get(model) or prepare(model)
    if p.kind != "planar":
        raise TypeError(f"rk4_planar needs a PlanarModel, got {type(model).__name__}")
    ct, cn = p.coef if coef is None else coef
    return rk4_hold_chain(x, tau, p.prm, float(ct), float(cn), float(dt), int(substeps))


def channel_rhs(model: ChannelModel, x: np.ndarray, tau: np.ndarray, mu: float | None = None) -> np.ndarray:
    """Compiled :meth:`ChannelModel.rhs` (book eqs. 6.23-6.24), torque held."""
    p = _CACHE.get(model) or prepare(model)
    if p.kind != "channel":
        raise TypeError(f"channel_rhs needs a ChannelModel, got {type(model).__name__}")
    return rk4_hold_chain(x, tau, p.prm, p.coef[0] if mu is None else float(mu), 0.0, 0.0, 0)


def channel_loads(model: ChannelModel, x: np.ndarray, mu: float | None = None) -> np.ndarray:
    """Compiled :meth:`ChannelModel.loads` as one flat vector [F_x; F_y; τ_e] (3n)."""
    p = _CACHE.get(model) or prepare(model)
    if p.kind != "channel":
        raise TypeError(f"channel_loads needs a ChannelModel, got {type(model).__name__}")
    out = np.empty(3 * model.n)
    channel_loads_kernel(np.ascontiguousarray(x, dtype=np.float64), p.prm, p.coef[0] if mu is None else float(mu),
                         out)
    return out


class ChannelLoads:
    """:func:`channel_loads` bound to one model: ``loads(x)`` writes [F_x; F_y; τ_e] into one array
    it owns and returns it (a controller's per-step call without the wrapper's lookups)."""

    def __init__(self, model: ChannelModel, mu: float | None = None) -> None:
        p = prepare(model)
        if p.kind != "channel":
            raise TypeError(f"ChannelLoads needs a ChannelModel, got {type(model).__name__}")
        self._prm, self._mu = p.prm, p.coef[0] if mu is None else float(mu)
        self._out = np.empty(3 * model.n)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        channel_loads_kernel(x, self._prm, self._mu, self._out)
        return self._out


def rk4_channel(model: ChannelModel, x: np.ndarray, tau: np.ndarray, dt: float, substeps: int = 1,
                mu: float | None = None) -> np.ndarray:
    """Compiled ``integrate.rk4_hold(lambda y: model.rhs(y, tau, mu), x, dt, substeps)``."""
    if substeps < 1:
        raise ValueError(f"substeps = {substeps!r}: must be >= 1")
    p = _CACHE.get(model) or prepare(model)
    if p.kind != "channel":
        raise TypeError(f"rk4_channel needs a ChannelModel, got {type(model).__name__}")
    return rk4_hold_chain(x, tau, p.prm, p.coef[0] if mu is None else float(mu), 0.0, float(dt), int(substeps))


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

    Same arguments and result (a :class:`ConstraintTerms`; its vectors are views into one
    buffer, which the instance also keeps, outside the dataclass fields, for
    :func:`body_shape_torque`). Ψ4..ψ7 (eq. 1.37) are filled for a viscous PlanarModel with CM
    contact and ``loads=None``, else None, as in numpy.
    """
    p = _CACHE.get(model) or prepare(model)
    if loads is None:
        if p.kind != "planar":
            raise TypeError("constraint_terms: a model other than PlanarModel needs loads=")
        ct, cn = p.coef if coef is None else coef
        lv = _EMPTY1
        want = p.want_psi
    else:
        ct, cn = p.coef
        Fx, Fy, te = loads
        Fx = np.asarray(Fx, dtype=np.float64)
        te = te if isinstance(te, np.ndarray) and te.shape == Fx.shape else np.broadcast_to(te, Fx.shape)
        lv = np.concatenate((Fx, np.asarray(Fy, dtype=np.float64), te))
        want = False
    M, W, v = constraint_kernel(theta, theta_dot, p_dot, p.cst, float(ct), float(cn),
                                float(gait.alpha), float(gait.delta), float(lam), float(lam_dot),
                                float(phi0), float(phi0_dot), lv, want)
    s_bias, s_pdd, s_scal, s_gs, s_P4, s_p5, s_p6, s_p7, s_h, s_hd, s_Phi, s_dPhi, s_ddPhi = p.slices
    psi1, psi2, psi3, vt, vn, f2, f3 = v[s_scal].tolist()
    if want:
        Psi4, psi5, psi6, psi7 = v[s_P4].reshape(2, 2), v[s_p5], v[s_p6], v[s_p7]
    else:
        Psi4 = psi5 = psi6 = psi7 = None
    fields = {
        "M": M, "W": W, "bias": v[s_bias], "p_ddot": v[s_pdd], "psi1": psi1, "psi2": psi2, "psi3": psi3,
        "Psi4": Psi4, "psi5": psi5, "psi6": psi6, "psi7": psi7, "vt": vt, "vn": vn, "f2": f2, "f3": f3,
        "g_sigma": v[s_gs].reshape(2, 2), "h": v[s_h], "h_dot": v[s_hd], "Phi": v[s_Phi],
        "dPhi": v[s_dPhi], "ddPhi": v[s_ddPhi],
    }
    if _FAST_TERMS:
        # the frozen dataclass's __init__ sets the 21 fields one by one through
        # object.__setattr__ (several µs); installing the field dict gives the identical object
        t = _new(ConstraintTerms)
        fields["_fast_vec"] = v  # not a field: lets body_shape_torque pass one array
        _setattr(t, "__dict__", fields)
        return t
    t = ConstraintTerms(**fields)
    _setattr(t, "_fast_vec", v)
    return t


_new = object.__new__
_setattr = object.__setattr__
_TERM_FIELDS = ("M", "W", "bias", "p_ddot", "psi1", "psi2", "psi3", "Psi4", "psi5", "psi6", "psi7", "vt",
                "vn", "f2", "f3", "g_sigma", "h", "h_dot", "Phi", "dPhi", "ddPhi")
# the shortcut is used only while ConstraintTerms is a plain (dict-based) dataclass with exactly
# these fields and no __post_init__; otherwise its constructor is called
_FAST_TERMS = (
    tuple(f.name for f in dataclasses.fields(ConstraintTerms)) == _TERM_FIELDS
    and "__slots__" not in ConstraintTerms.__dict__
    and not hasattr(ConstraintTerms, "__post_init__")
)


def _gain(K: np.ndarray | float) -> tuple[float, np.ndarray]:
    if isinstance(K, np.ndarray) and K.ndim == 2:
        return 0.0, np.ascontiguousarray(K, dtype=np.float64)
    return float(K), _EMPTY2


_B_COPIES: dict[int, tuple[Operators, np.ndarray]] = {}


def _offset_vector(ops: Operators) -> np.ndarray:
    """A writeable copy of ops.b, made once per Operators object (they are lru-cached), so
    that one compiled specialization (writeable arrays) serves every caller."""
    hit = _B_COPIES.get(id(ops))
    if hit is not None and hit[0] is ops:
        return hit[1]
    b = np.array(ops.b, dtype=np.float64)
    _B_COPIES[id(ops)] = (ops, b)
    return b


def body_shape_torque(
    terms: ConstraintTerms,
    ops: Operators,
    lam_dot: float,
    u_lam: float,
    u_phi0: float,
    KP: np.ndarray | float = 0.0,
    KD: np.ndarray | float = 0.0,
) -> np.ndarray:
    """Compiled :func:`snake_mj.analytic.constraint.body_shape_torque` (book eq. 1.31)::

        τ = (D M⁻¹ Dᵀ)⁻¹ [ −D M⁻¹ bias + Φ'' λ̇² + Φ' u_λ + b u_φ0 − K_P h − K_D ḣ ]

    K_P, K_D scalars (times I) or (n−1)×(n−1) matrices.
    """
    kp, KPm = _gain(KP)
    kd, KDm = _gain(KD)
    v = terms.__dict__.get("_fast_vec")
    if v is None or terms.bias.base is not v or terms.h.base is not v:
        v = _vec_from_terms(terms)  # terms made elsewhere (numpy, or copied)
    return torque_kernel(terms.M, v, _offset_vector(ops), float(lam_dot), float(u_lam), float(u_phi0), kp, kd,
                         KPm, KDm, False)


def _vec_from_terms(terms: ConstraintTerms) -> np.ndarray:
    """The :func:`constraint_kernel` vector filled with the fields that torque_kernel reads."""
    n = terms.bias.shape[0]
    L = vec_layout(n)
    v = np.zeros(18 + 6 * n)
    for name in ("bias", "h", "h_dot", "dPhi", "ddPhi"):
        v[L[name]] = getattr(terms, name)
    return v


def joint_acceleration_torque(M: np.ndarray, bias: np.ndarray, ops: Operators, phi_ddot: np.ndarray) -> np.ndarray:
    """Compiled :func:`snake_mj.analytic.constraint.joint_acceleration_torque`::

        τ = (D M⁻¹ Dᵀ)⁻¹ [φ̈ − D M⁻¹ bias]   from M θ̈ = bias + Dᵀ τ (book eq. 1.8).

    ``ops`` is accepted for signature compatibility (D's structure is built in).
    """
    v = np.concatenate((np.asarray(bias, dtype=np.float64), np.asarray(phi_ddot, dtype=np.float64)))
    return torque_kernel(np.ascontiguousarray(M, dtype=np.float64), v, _EMPTY1, 0.0, 0.0, 0.0, 0.0, 0.0,
                         _EMPTY2, _EMPTY2, True)
