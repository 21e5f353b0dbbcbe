"""The channel model's wall loads and stiffness rate, compiled (private).

Book eqs. 6.2-6.22 as read in :mod:`snake_mj.analytic.channel` (the numpy reference): extreme
points, gated Hertz force, the wall friction law, exact moment arms, joint damping.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from snake_mj.analytic._chain_kernels import nt_apply
from snake_mj.analytic._compile import jit, jit_inline, jit_inner
from snake_mj.analytic._layout import (
    C_A,
    C_B,
    C_DAMP,
    C_EPS,
    C_HERTZ,
    C_J,
    C_KCON,
    C_KFRIC,
    C_L,
    C_LAW,
    C_M,
    C_MU,
    C_MUTAU,
    C_RRUB,
    C_W,
    p_dot_index,
    p_index,
    theta_dot_index,
)

_HALF_MAX = 0.5 * sys.float_info.max
"""Up to this |μ| the laws' μ (1 − tanh) stays finite (1 − tanh ≤ 2), so a zero load gives a zero."""


@jit_inline
def _tanh_at_load(y: float, loaded: bool) -> float:
    """tanh(y) in a wall friction law; with no normal load (``loaded`` False), a stand-in.

    Every law multiplies its tanh factors by |N|, so with N = ±0.0 the friction is a signed zero
    or NaN, and only the factors' signs and NaNs decide which. For finite y the stand-in y·0.0 has
    tanh(y)'s sign (and 1 − y·0.0 = 1 has 1 − tanh(y)'s, non-negative): the same bits of C as
    with tanh (``tests/test_channel_kernels.py``), as long as μ (1 − tanh) is finite, which
    ``wall_loads`` asks of μ (|μ| ≤ :data:`_HALF_MAX`). NaN and ±inf go to tanh itself.
    """
    if loaded or not abs(y) < math.inf:
        return math.tanh(y)
    return y * 0.0


@jit_inner
def wall_loads(x, prm, mu, c, s, Fx, Fy, te, work) -> None:
    """Wall loads (F_x, F_y, τ_e + damping) at x (ChannelModel.loads, book eqs. 6.2-6.22).

    ``c``, ``s`` hold cos θ, sin θ; ``work`` holds 4 n floats.
    """
    n = c.shape[0]
    l = prm[C_L]
    a = prm[C_A]
    b = prm[C_B]
    X = work[0:n]
    Y = work[n : 2 * n]
    Yd = work[2 * n : 3 * n]
    tmp = work[3 * n : 4 * n]
    td, p0, pd = theta_dot_index(n), p_index(n), p_dot_index(n)
    theta_dot = x[td : td + n]
    for i in range(n):
        tmp[i] = c[i] * theta_dot[i]
    nt_apply(c, X)
    nt_apply(s, Y)
    nt_apply(tmp, Yd)
    px = x[p0]
    py = x[p0 + 1]
    pdy = x[pd + 1]
    aa = a * a
    bb = b * b
    r_rub = prm[C_RRUB]
    k_con = prm[C_KCON]
    hz = prm[C_HERTZ]
    k = prm[C_KFRIC]
    eps = prm[C_EPS]
    law = prm[C_LAW]
    mu_tau = prm[C_MUTAU]
    joint_damping = prm[C_DAMP] == 1.0
    width = prm[C_W]
    cheap = abs(mu) <= _HALF_MAX  # else μ (1 − tanh) may overflow, and inf · 0 is NaN: every tanh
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
            # Farther than r_rub from the wall (xg < 0) the gate's product xg·½(1 + tanh) is ≤ 0,
            # so δ is 0 and P is +0.0 whatever tanh gives (hz > 0), and the friction needs no tanh
            # either (_tanh_at_load). That is most link sides: 17 of 20 on average over the states
            # of a shipped PPO policy's run on channel-v3, which drives links 0.13 m into the walls
            near = not (cheap and -math.inf < xg < 0.0)
            if near:
                d = xg * 0.5 * (1.0 + math.tanh(k_con * xg))
                if d < 0.0:
                    d = 0.0
                P = hz * d * math.sqrt(d)
            else:
                P = 0.0
            normal = P if side == 0 else -P
            # wall friction along +Y at the material point (ChannelModel.wall_friction)
            slip = Yd_i + theta_dot[i] * ((xl if side == 0 else xr) - Xi)
            if law == 0.0:
                C = mu * (1.0 - _tanh_at_load(k * slip, near)) * abs(normal)
            elif law == 2.0:
                C = -mu * (1.0 - _tanh_at_load(k * slip, near)) * abs(normal) * _tanh_at_load(slip / eps, near)
            else:
                C = -mu * abs(normal) * _tanh_at_load(k * slip, near)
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


@jit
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
    wall_loads(x, prm, mu, c, s, out[0:n], out[n : 2 * n], out[2 * n : 3 * n], work[2 * n :])


@jit
def channel_rate_kernel(x: np.ndarray, prm: np.ndarray, floor_force: float) -> float:
    """:meth:`ChannelModel.stiffness_rate` at the state x (1/s): per link and wall, the Hertz
    spring and the wall law's slope at the larger of the force now and ``floor_force``, over the
    link's inverse mass at its extreme point 1/m + w²/J."""
    n = (x.shape[0] - 4) // 2
    m = prm[C_M]
    l = prm[C_L]
    J = prm[C_J]
    aa = prm[C_A] * prm[C_A]
    bb = prm[C_B] * prm[C_B]
    hz = prm[C_HERTZ]
    r_rub = prm[C_RRUB]
    k_con = prm[C_KCON]
    width = prm[C_W]
    slope = prm[C_MU] * prm[C_KFRIC]
    if prm[C_LAW] == 2.0:
        slope = prm[C_MU] * (prm[C_KFRIC] + 2.0 / prm[C_EPS])
    work = np.empty(2 * n)
    c = work[0:n]
    X = work[n : 2 * n]
    for i in range(n):
        c[i] = math.cos(x[i])
    nt_apply(c, X)
    px = x[p_index(n)]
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
            if xg > 0.0:  # else d ≤ 0 (or NaN), as in wall_loads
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
