"""The packed layouts of the model kernels (private): each offset is defined here, once.

Four layouts cross the boundary between Python and compiled code:

* the flat book state (θ, p, θ̇, ṗ) of :mod:`snake_mj.state`, whose offsets are the functions
  defined there (:func:`~snake_mj.state.p_index`, :func:`~snake_mj.state.theta_dot_index`,
  :func:`~snake_mj.state.p_dot_index`, :func:`~snake_mj.state.state_length`), made callable from
  compiled code here and re-exported for the kernels;

* the parameter vector ``prm`` of a model (:func:`snake_mj.analytic.fast.prepare`): entry 0 is
  the model kind, the others the planar (``P_*``) or the channel (``C_*``) parameters;
* the constraint vector that :func:`snake_mj.analytic._constraint_kernels.constraint_kernel`
  returns for n links: bias (n entries), then, counted from n, p̈ (:data:`PDD`), the scalars
  ψ1, ψ2, ψ3, v_t, v_n, f2, f3 (:data:`PSI1` ... :data:`F3`), g_σ (:data:`G_SIGMA`, 4,
  row-major), Ψ4 (:data:`PSI4`, 4, row-major), ψ5, ψ6, ψ7 (2 each), then the five shape blocks
  h, ḣ, Φ, Φ', Φ'' of n − 1 entries each, from :data:`SHAPE` (block k starts at
  ``n + SHAPE + k (n − 1)``, k = :data:`H` ... :data:`DDPHI`);
* the scratch workspace of a kernel call, :data:`N_WORK` · n floats.

The integer constants are module globals, which compiled code reads as constants.
"""

from __future__ import annotations

from numba.extending import register_jitable

from snake_mj.state import p_dot_index, p_index, state_length, theta_dot_index

for _offset in (p_index, theta_dot_index, p_dot_index, state_length):
    register_jitable(_offset)  # the same function objects, now also compiled where a kernel calls them

KIND_PLANAR, KIND_CHANNEL, KIND_CHAIN = 0.0, 1.0, 2.0
"""``prm[0]``: the planar model, the channel model, any other chain (constraint terms with loads)."""

# planar prm: [kind, m, l, J, normal_load, eps_v², contact_s (0 = CM), law (0 viscous, 1 coulomb)]
P_KIND, P_M, P_L, P_J, P_NLOAD, P_EPS2, P_S, P_LAW = range(8)
# channel prm: [kind, m, l, J, a, b, width, r_rub, k_con, hertz_c, mu_fric, k_fric, eps_slip, mu_tau, law,
#               damping (0 link, 1 joint)]
(C_KIND, C_M, C_L, C_J, C_A, C_B, C_W, C_RRUB, C_KCON, C_HERTZ, C_MU, C_KFRIC, C_EPS, C_MUTAU,
 C_LAW, C_DAMP) = range(16)
WALL_LAWS = {"book": 0.0, "coulomb": 1.0, "ratchet": 2.0}
"""``prm[C_LAW]`` of each ``channel.wall_law``."""
DAMPING_FORMS = {"link": 0.0, "joint": 1.0}
"""``prm[C_DAMP]`` of each ``channel.damping``."""

N_WORK = 18
"""A kernel call's workspace is one flat array of ``N_WORK · n`` floats."""

# the constraint vector, counted from n (after the n entries of the bias)
PDD = 0  # p̈ (2)
PSI1, PSI2, PSI3, VT, VN, F2, F3 = range(2, 9)  # the scalars (1 each)
G_SIGMA = 9  # g_σ (4, row-major)
PSI4 = 13  # Ψ4 (4, row-major)
PSI5, PSI6, PSI7 = 17, 19, 21  # ψ5, ψ6, ψ7 (2 each)
SHAPE = 23  # the shape blocks (n − 1 each), in this order:
H, H_DOT, PHI, DPHI, DDPHI = range(5)
N_SHAPE = 5


@register_jitable
def vec_size(n: int) -> int:
    """The length of the constraint vector for n links (compiled code calls it too)."""
    return n + SHAPE + N_SHAPE * (n - 1)


def vec_layout(n: int) -> dict[str, slice]:
    """Slices of the constraint vector (n links) by name: bias, p_ddot, scal (ψ1, ψ2, ψ3, v_t,
    v_n, f2, f3), g_sigma, Psi4, psi5, psi6, psi7, h, h_dot, Phi, dPhi, ddPhi."""
    nj = n - 1
    o = n + SHAPE
    shape = {name: slice(o + k * nj, o + (k + 1) * nj)
             for name, k in (("h", H), ("h_dot", H_DOT), ("Phi", PHI), ("dPhi", DPHI), ("ddPhi", DDPHI))}
    return dict(
        bias=slice(0, n), p_ddot=slice(n + PDD, n + PDD + 2), scal=slice(n + PSI1, n + F3 + 1),
        g_sigma=slice(n + G_SIGMA, n + G_SIGMA + 4), Psi4=slice(n + PSI4, n + PSI4 + 4),
        psi5=slice(n + PSI5, n + PSI5 + 2), psi6=slice(n + PSI6, n + PSI6 + 2), psi7=slice(n + PSI7, n + PSI7 + 2),
        **shape,
    )
