"""The MuJoCo channel plant's work between two physics steps, as one compiled call (numba).

:meth:`snake_mj.plant.MujocoChannelPlant._update_walls` is the numpy reference; this kernel does
the same before every physics step with ``kernels = "numba"`` (agreement to rounding; a test
compares both): read the book state from qpos/qvel, find each link's extreme points (book eqs.
6.2-6.3), reschedule each wall pair's stiffness to the Hertz law at its penetration
(:func:`snake_mj.contact_fit.secant_solref`), and either apply the wall law as a force and moment
on each link from MuJoCo's normal force of the last physics step (``applied``) or set each pair's
friction coefficient from its slip direction (``native``); the link-form damping torque
−μ_τ θ̇_i goes into the same applied moment.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from snake_mj._jit import chain_read

# wall prm layout (one array, built once per plant by wall_parameters)
(_W_L, _W_AA, _W_BB, _W_WIDTH, _W_RRUB, _W_KCON, _W_HERTZ, _W_MU, _W_KFRIC, _W_EPS, _W_MUTAU, _W_LAW, _W_LINK_DAMP,
 _W_APPLIED, _W_SCHEDULE, _W_SLIP_MU, _W_FLOOR, _W_IMP) = range(18)
WALL_LAW_CODES = {"book": 0.0, "coulomb": 1.0, "ratchet": 2.0}


def wall_parameters(*, half_length: float, a: float, b: float, width: float, r_rub: float, k_con: float,
                    hertz_c: float, mu_fric: float, k_fric: float, eps_slip: float, mu_tau: float, wall_law: str,
                    link_damping: bool, applied: bool, schedule: bool, slip_mu: bool, schedule_floor: float,
                    schedule_impedance: float) -> np.ndarray:
    """The constant parameter array of :func:`update_walls` (named once here)."""
    prm = np.zeros(18)
    prm[_W_L], prm[_W_AA], prm[_W_BB], prm[_W_WIDTH] = half_length, a * a, b * b, width
    prm[_W_RRUB], prm[_W_KCON], prm[_W_HERTZ] = r_rub, k_con, hertz_c
    prm[_W_MU], prm[_W_KFRIC], prm[_W_EPS], prm[_W_MUTAU] = mu_fric, k_fric, eps_slip, mu_tau
    prm[_W_LAW] = WALL_LAW_CODES[wall_law]
    prm[_W_LINK_DAMP], prm[_W_APPLIED], prm[_W_SCHEDULE], prm[_W_SLIP_MU] = link_damping, applied, schedule, slip_mu
    prm[_W_FLOOR], prm[_W_IMP] = schedule_floor, schedule_impedance
    return prm


@numba.njit(cache=True, inline="always")
def _gated_hertz(pen: float, k_con: float, hertz: float) -> float:
    """P(δ(g)) with r_rub − g = ``pen`` (ChannelModel.normal_force)."""
    d = pen * 0.5 * (1.0 + math.tanh(k_con * pen))
    if d < 0.0:
        d = 0.0
    return hertz * d * math.sqrt(d)


@numba.njit(cache=True, inline="always")
def _wall_law(law: float, mu: float, k: float, eps: float, normal: float, slip: float) -> float:
    """ChannelModel.wall_friction: the force along +Y (N)."""
    if law == 0.0:
        return mu * (1.0 - math.tanh(k * slip)) * abs(normal)
    if law == 2.0:
        return -mu * (1.0 - math.tanh(k * slip)) * abs(normal) * math.tanh(slip / eps)
    return -mu * abs(normal) * math.tanh(k * slip)


@numba.njit(cache=True, error_model="numpy")
def update_walls(qpos: np.ndarray, qvel: np.ndarray, read_adr: np.ndarray, lNt: np.ndarray, Nt: np.ndarray,
                 prm: np.ndarray, con_geom: np.ndarray, con_adr: np.ndarray, efc_force: np.ndarray,
                 geom_to_link: np.ndarray, geom_side: np.ndarray, body: np.ndarray, pairs: np.ndarray,
                 neg_inv: np.ndarray, xfrc: np.ndarray, pair_solref: np.ndarray, pair_friction: np.ndarray) -> None:
    """One update of the walls before a physics step (module docstring); writes ``xfrc``,
    ``pair_solref[:, 0]`` and ``pair_friction[:, :2]`` in place.

    Args:
        qpos, qvel: MuJoCo's state.
        read_adr, lNt: the state read-out of :func:`snake_mj._jit.chain_read`.
        Nt: Nᵀ (n × n) of the chain (book eq. 1.3).
        prm: :func:`wall_parameters`.
        con_geom, con_adr: the contacts' geom pairs (ncon × 2) and first constraint rows.
        efc_force: the constraint forces of the last physics step.
        geom_to_link, geom_side: geom → link index and geom → wall side (0 left, 1 right), −1 else.
        body: body id of each link; pairs: 2 × n pair ids (left row, right row); neg_inv: −Â per pair.
        xfrc, pair_solref, pair_friction: MuJoCo's arrays, written.
    """
    x = chain_read(qpos, qvel, read_adr, lNt)
    n = lNt.shape[0]
    l = prm[_W_L]
    normals = np.zeros((2, n))
    if prm[_W_APPLIED] != 0.0:
        for k in range(con_adr.shape[0]):
            g1, g2 = con_geom[k, 0], con_geom[k, 1]
            link = geom_to_link[g1] if geom_to_link[g1] >= 0 else geom_to_link[g2]
            side = geom_side[g1] if geom_side[g1] >= 0 else geom_side[g2]
            if link >= 0 and side >= 0 and con_adr[k] >= 0:
                normals[side, link] += efc_force[con_adr[k]]
    r, k_con, hz = prm[_W_RRUB], prm[_W_KCON], prm[_W_HERTZ]
    for i in range(n):
        sx = 0.0
        syd = 0.0
        for j in range(n):
            cj = math.cos(x[j])
            sx += Nt[i, j] * cj
            syd += Nt[i, j] * (cj * x[n + 2 + j])
        th = x[i]
        c, s = math.cos(th), math.sin(th)
        th_dot = x[n + 2 + i]
        X = -l * sx + x[n]
        Yd = -l * syd + x[2 * n + 3]
        w = math.sqrt(prm[_W_BB] * c * c + prm[_W_AA] * s * s)
        fy = 0.0
        mz = -prm[_W_MUTAU] * th_dot if prm[_W_LINK_DAMP] != 0.0 else 0.0
        for side in range(2):
            arm = -w if side == 0 else w
            ext = X + arm
            gap = ext if side == 0 else prm[_W_WIDTH] - ext
            p = pairs[side, i]
            if prm[_W_SCHEDULE] != 0.0:
                pen = max(r - gap, prm[_W_FLOOR])
                P = _gated_hertz(pen, k_con, hz)
                pair_solref[p, 0] = P * (1.0 - prm[_W_IMP]) * neg_inv[side, i] / pen
            slip = Yd + th_dot * arm
            if prm[_W_APPLIED] != 0.0:
                C = _wall_law(prm[_W_LAW], prm[_W_MU], prm[_W_KFRIC], prm[_W_EPS], normals[side, i], slip)
                fy += C
                mz += arm * C
            elif prm[_W_SLIP_MU] != 0.0:
                mu = prm[_W_MU] * (1.0 - math.tanh(prm[_W_KFRIC] * slip))
                pair_friction[p, 0] = mu
                pair_friction[p, 1] = mu
        b = body[i]
        if prm[_W_APPLIED] != 0.0:
            xfrc[b, 1] = fy
        xfrc[b, 5] = mz


__all__ = ["WALL_LAW_CODES", "update_walls", "wall_parameters"]
