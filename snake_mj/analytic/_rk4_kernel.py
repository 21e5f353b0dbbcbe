"""One control period of the planar or channel model by RK4, compiled (private).

The arithmetic of :func:`snake_mj.integrate.rk4_hold` step by step (stage states x + (h/2) k,
final x + (h/6)(k1 + 2 k2 + 2 k3 + k4)) with the right-hand side of book eq. 1.8 (planar) or
eqs. 6.23-6.24 (channel). One kernel serves both models so that the RK4 driver and the O(n)
chain solve compile once.
"""

from __future__ import annotations

import math

import numpy as np

from snake_mj.analytic._chain_kernels import chain_accel, planar_loads
from snake_mj.analytic._channel_kernels import wall_loads
from snake_mj.analytic._compile import jit, jit_inline
from snake_mj.analytic._layout import (
    KIND_PLANAR,
    N_WORK,
    P_J,
    P_L,
    P_M,
    p_dot_index,
    p_index,
    state_length,
    theta_dot_index,
)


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
    nx = state_length(n)
    p0, td, pd = p_index(n), theta_dot_index(n), p_dot_index(n)
    planar = prm[0] == KIND_PLANAR
    m = prm[P_M]
    l = prm[P_L]
    J = prm[P_J]
    nw = N_WORK * n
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
                th = xt[i]  # one load: after the store to c (same scratch) a second one kept LLVM from sincos
                c[i] = math.cos(th)
                s[i] = math.sin(th)
                out[i] = xt[td + i]
            out[p0] = xt[pd]
            out[p0 + 1] = xt[pd + 1]
            theta_dot = xt[td : td + n]
            if planar:
                planar_loads(c, s, theta_dot, xt[pd], xt[pd + 1], c1, c2, prm, Fx, Fy, te, rest)
            else:
                wall_loads(xt, prm, c1, c, s, Fx, Fy, te, rest)
            chain_accel(c, s, theta_dot, Fx, Fy, te, tau, m, l, J, out, rest)
        if substeps <= 0:
            for i in range(nx):
                xc[i] = K[i]
            return xc
        for i in range(nx):
            xc[i] = xc[i] + h6 * (K[i] + 2.0 * K[nx + i] + 2.0 * K[2 * nx + i] + K[3 * nx + i])
    return xc


rk4_hold_inline = jit_inline(rk4_hold_chain)
rk4_hold_chain = jit(rk4_hold_chain)
rk4_hold_planar = rk4_hold_chain
"""``rk4_hold_chain`` with a planar ``prm`` and (c1, c2) = (c_t, c_n) (alias, same kernel)."""
