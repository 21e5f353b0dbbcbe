"""The MuJoCo channel plant's work between two physics steps, as one compiled call (numba).

:meth:`snake_mj.robots.snake.plant.mujoco_channel.MujocoChannelPlant._update_walls` is the numpy reference;
this kernel does the same before every physics step with ``kernels = "numba"`` (agreement to rounding; a test
compares both): read the book state from qpos/qvel, find each link's extreme points (book eqs.
6.2-6.3), reschedule each wall pair's stiffness to the Hertz law at its penetration
(:func:`snake_mj.robots.snake.contact_fit.secant_solref`), and either apply the wall law as a force and moment
on each link from MuJoCo's normal force of the last physics step (``applied``) or set each pair's
friction coefficient from its slip direction (``native``); the link-form damping torque
−μ_τ θ̇_i goes into the same applied moment.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from snake_mj.analytic._chain_kernels import nt_apply
from snake_mj.analytic._layout import p_dot_index, p_index, theta_dot_index
from snake_mj.plant._mjdata import (
    CONTACT,
    CONTACT_EFC_ADDRESS,
    CONTACT_GEOM,
    CONTACT_SIZE,
    EFC_FORCE,
    NCON,
    load_double,
    load_int,
    load_pointer,
)
from snake_mj.robots.snake.plant._kernels import chain_read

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


@numba.njit(cache=True)
def layout(n: int, ngeom: int) -> tuple[int, int, int, int, int, int, int, int]:
    """Offsets of the packed arrays of :func:`update_walls` (the one definition):
    ``cst`` = [prm (18) | l Nᵀ row of the head (n) | −Â per pair (2n, left row then right row)],
    ``idx`` = [read-out addresses (2n + 4) | geom → link (ngeom) | geom → side (ngeom) | body of each
    link (n) | pair ids (2n)]. Returns (cst: lNt, neg_inv; idx: read, g2l, gside, body, pairs, end)."""
    c_lnt = 18
    c_inv = c_lnt + n
    i_read = 0
    i_g2l = i_read + 2 * n + 4
    i_side = i_g2l + ngeom
    i_body = i_side + ngeom
    i_pairs = i_body + n
    return c_lnt, c_inv, i_read, i_g2l, i_side, i_body, i_pairs, i_pairs + 2 * n


def pack(prm: np.ndarray, lNt: np.ndarray, neg_inv: np.ndarray, read_adr: np.ndarray, geom_to_link: np.ndarray,
         geom_side: np.ndarray, body: np.ndarray, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The constant arrays (cst, idx) of :func:`update_walls`, in :func:`layout`'s order."""
    n, ngeom = lNt.shape[0], geom_to_link.shape[0]
    c_lnt, c_inv, i_read, i_g2l, i_side, i_body, i_pairs, end = layout(n, ngeom)
    cst = np.concatenate([prm, lNt, np.ravel(neg_inv)]).astype(np.float64)
    idx = np.concatenate([read_adr, geom_to_link, geom_side, body, np.ravel(pairs)]).astype(np.int64)
    assert cst.shape[0] == c_inv + 2 * n and idx.shape[0] == end
    return cst, idx


@numba.njit(cache=True, inline="always")
def _add_normal(normals: np.ndarray, idx: np.ndarray, g1: int, g2: int, adr: int, force: float) -> None:
    """Add one contact's normal force to its (wall side, link) entry when it is a link-wall
    contact with a constraint row (``force``: ``efc_force[adr]``, read only then)."""
    n = normals.shape[1]
    ngeom = (idx.shape[0] - 5 * n - 4) // 2
    _, _, _, i_g2l, i_side, _, _, _ = layout(n, ngeom)
    link = idx[i_g2l + g1] if idx[i_g2l + g1] >= 0 else idx[i_g2l + g2]
    side = idx[i_side + g1] if idx[i_side + g1] >= 0 else idx[i_side + g2]
    if link >= 0 and side >= 0 and adr >= 0:
        normals[side, link] += force


@numba.njit(cache=True, error_model="numpy")
def update_walls(qpos: np.ndarray, qvel: np.ndarray, con_geom: np.ndarray, con_adr: np.ndarray,
                 efc_force: np.ndarray, xfrc: np.ndarray, pair_solref: np.ndarray, pair_friction: np.ndarray,
                 cst: np.ndarray, idx: np.ndarray) -> None:
    """One update of the walls before a physics step (module docstring); writes ``xfrc``,
    ``pair_solref[:, 0]`` and ``pair_friction[:, :2]`` in place.

    Args:
        qpos, qvel: MuJoCo's state.
        con_geom, con_adr: the contacts' geom pairs (ncon × 2) and first constraint rows.
        efc_force: the constraint forces of the last physics step.
        xfrc, pair_solref, pair_friction: MuJoCo's arrays, written.
        cst, idx: the constants of :func:`pack` (:func:`layout`).
    """
    n = (cst.shape[0] - 18) // 3
    normals = np.zeros((2, n))
    if cst[_W_APPLIED] != 0.0:
        for k in range(con_adr.shape[0]):
            adr = con_adr[k]
            _add_normal(normals, idx, con_geom[k, 0], con_geom[k, 1], adr, efc_force[adr] if adr >= 0 else 0.0)
    _walls_from_normals(qpos, qvel, normals, xfrc, pair_solref, pair_friction, cst, idx)


@numba.njit(cache=True, error_model="numpy")
def update_walls_at(d_addr: int, lay: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, xfrc: np.ndarray,
                    pair_solref: np.ndarray, pair_friction: np.ndarray, cst: np.ndarray, idx: np.ndarray) -> None:
    """:func:`update_walls` with the contacts and constraint forces read from the mjData at
    ``d_addr`` itself (``lay``: :func:`snake_mj.plant._mjdata.contact_layout`): the same contacts in
    the same order, so the same sums; what the loop's compiled blocks call before every physics step."""
    n = (cst.shape[0] - 18) // 3
    normals = np.zeros((2, n))
    if cst[_W_APPLIED] != 0.0:
        ncon = load_int(d_addr + lay[NCON])
        first, efc = load_pointer(d_addr + lay[CONTACT]), load_pointer(d_addr + lay[EFC_FORCE])
        for k in range(ncon):
            con = first + k * lay[CONTACT_SIZE]
            adr = load_int(con + lay[CONTACT_EFC_ADDRESS])
            g1, g2 = load_int(con + lay[CONTACT_GEOM]), load_int(con + lay[CONTACT_GEOM] + 4)
            _add_normal(normals, idx, g1, g2, adr, load_double(efc + 8 * adr) if adr >= 0 else 0.0)
    _walls_from_normals(qpos, qvel, normals, xfrc, pair_solref, pair_friction, cst, idx)


@numba.njit(cache=True, error_model="numpy")
def _walls_from_normals(qpos: np.ndarray, qvel: np.ndarray, normals: np.ndarray, xfrc: np.ndarray,
                        pair_solref: np.ndarray, pair_friction: np.ndarray, cst: np.ndarray, idx: np.ndarray) -> None:
    """The update of :func:`update_walls` given the normal force of each (wall side, link) contact."""
    n = (cst.shape[0] - 18) // 3
    ngeom = (idx.shape[0] - 5 * n - 4) // 2
    c_lnt, c_inv, i_read, i_g2l, i_side, i_body, i_pairs, _ = layout(n, ngeom)
    x = chain_read(qpos, qvel, idx[i_read:i_g2l], cst[c_lnt:c_inv])
    prm = cst
    l = prm[_W_L]
    applied = prm[_W_APPLIED] != 0.0
    # link CM abscissae and ordinate rates, X = −l Nᵀ cos θ + p_x, Ẏ = −l Nᵀ (cos θ ∘ θ̇) + ṗ_y (book
    # eqs. 1.3-1.4), by the O(n) product with Nᵀ
    p0, td, pd = p_index(n), theta_dot_index(n), p_dot_index(n)
    work = np.empty(4 * n)
    cw, X, tmp, Yd = work[0:n], work[n : 2 * n], work[2 * n : 3 * n], work[3 * n : 4 * n]
    for j in range(n):
        cw[j] = math.cos(x[j])
        tmp[j] = cw[j] * x[td + j]
    nt_apply(cw, X)
    nt_apply(tmp, Yd)
    r, k_con, hz = prm[_W_RRUB], prm[_W_KCON], prm[_W_HERTZ]
    for i in range(n):
        c, s = cw[i], math.sin(x[i])
        th_dot = x[td + i]
        Xi = -l * X[i] + x[p0]
        Ydi = -l * Yd[i] + x[pd + 1]
        w = math.sqrt(prm[_W_BB] * c * c + prm[_W_AA] * s * s)
        fy = 0.0
        mz = -prm[_W_MUTAU] * th_dot if prm[_W_LINK_DAMP] != 0.0 else 0.0
        for side in range(2):
            arm = -w if side == 0 else w
            ext = Xi + arm
            gap = ext if side == 0 else prm[_W_WIDTH] - ext
            p = idx[i_pairs + side * n + i]
            if prm[_W_SCHEDULE] != 0.0:
                pen = max(r - gap, prm[_W_FLOOR])
                P = _gated_hertz(pen, k_con, hz)
                pair_solref[p, 0] = P * (1.0 - prm[_W_IMP]) * cst[c_inv + side * n + i] / pen
            slip = Ydi + th_dot * arm
            if applied:
                C = _wall_law(prm[_W_LAW], prm[_W_MU], prm[_W_KFRIC], prm[_W_EPS], normals[side, i], slip)
                fy += C
                mz += arm * C
            elif prm[_W_SLIP_MU] != 0.0:
                mu = prm[_W_MU] * (1.0 - math.tanh(prm[_W_KFRIC] * slip))
                pair_friction[p, 0] = mu
                pair_friction[p, 1] = mu
        b = idx[i_body + i]
        if applied:
            xfrc[b, 1] = fy
        xfrc[b, 5] = mz


__all__ = ["WALL_LAW_CODES", "layout", "pack", "update_walls", "update_walls_at", "wall_parameters"]
