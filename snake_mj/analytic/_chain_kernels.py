"""The O(n) chain pieces of the analytic models, compiled (private).

Products with N and Nᵀ in O(n), θ̈ and p̈ of book eq. 1.8 by a block-tridiagonal solve for the
joint forces, and the planar model's ground friction (book eqs. 1.6-1.7). The derivations are in
the documentation's page on the compiled kernels (``docs/kernels.md``); the numpy reference is
:class:`snake_mj.analytic.planar.PlanarModel`.
"""

from __future__ import annotations

import math

import numpy as np

from snake_mj.analytic._compile import jit_inline, jit_inner
from snake_mj.analytic._layout import P_EPS2, P_L, P_LAW, P_NLOAD, P_S, p_dot_index, theta_dot_index


@jit_inline
def nt_apply(w: np.ndarray, out: np.ndarray) -> None:
    """out = Nᵀ w in O(n): zero-mean solution of out_{k+1} = out_k − (w_k + w_{k+1}).

    The recurrence and its sum (0 + out_0 + out_1 + …, in that order) run in registers: with
    ``out`` and ``w`` slices of one scratch array, LLVM cannot tell a store to one from a load of
    the other, and reloaded both every step."""
    n = w.shape[0]
    o = 0.0
    out[0] = o
    acc = 0.0 + o
    wk = w[0]
    for k in range(n - 1):
        wn = w[k + 1]
        o = o - (wk + wn)
        out[k + 1] = o
        acc += o
        wk = wn
    mean = acc / n
    for k in range(n):
        out[k] -= mean


@jit_inner
def n_apply(u: np.ndarray, out: np.ndarray) -> None:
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


@jit_inner
def chain_accel(c, s, theta_dot, Fx, Fy, tau_e, tau, m, l, J, out, work) -> None:
    """θ̈ and p̈ of book eq. 1.8 for per-link loads, into their places of the flat state's derivative ``out``.

    O(n) block-tridiagonal joint-force solve (see the module docstring); ``work`` holds at
    least 9 n floats. Q = τ_e + Dᵀτ.
    """
    n = c.shape[0]
    td = theta_dot_index(n)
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
        out[td + i] = (Q[i] + l * (-s[i] * ax + c[i] * ay)) / J
        sx += Fx[i]
        sy += Fy[i]
    inv_nm = 1.0 / (n * m)
    pd = p_dot_index(n)
    out[pd] = sx * inv_nm
    out[pd + 1] = sy * inv_nm


@jit_inner
def planar_loads(c, s, theta_dot, pdx, pdy, ct, cn, prm, Fx, Fy, tau_e, work) -> None:
    """Link CM velocities, then per-link friction (F_x, F_y, τ_e) (PlanarModel.ground_friction).

    Ẋ = l Nᵀ(Sθ θ̇) + ṗ_x, Ẏ = −l Nᵀ(Cθ θ̇) + ṗ_y; the laws as PlanarModel.link_frame_force
    (viscous: a point carrying ``load`` of the link has f = −load (c_t v_t, c_n v_n); Coulomb:
    f = −load m g (μ_t² v_t, μ_n² v_n)/sqrt((μ_t v_t)² + (μ_n v_n)² + ε_v²)). ``work``: 3 n.
    """
    n = c.shape[0]
    l = prm[P_L]
    Xd = work[0:n]
    Yd = work[n : 2 * n]
    tmp = work[2 * n : 3 * n]
    for i in range(n):
        tmp[i] = s[i] * theta_dot[i]
    nt_apply(tmp, Xd)
    for i in range(n):
        tmp[i] = c[i] * theta_dot[i]
    nt_apply(tmp, Yd)
    coulomb = prm[P_LAW] != 0.0
    nload = prm[P_NLOAD]
    eps2 = prm[P_EPS2]
    sc = prm[P_S]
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
