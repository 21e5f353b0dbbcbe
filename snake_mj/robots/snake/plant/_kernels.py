"""Small compiled helpers of the snake's plants (numba, on-disk cache): the MuJoCo snake's
book-state read and contact sums, and the analytic plant's whole period (the saturation and the
state check every plant shares are :mod:`snake_mj.plant._kernels`).

They replace a handful of numpy calls on 10-element arrays per control step, whose cost is call
overhead, not arithmetic. Results go into arrays the caller allocates: a compiled call that
returns an array pays for boxing it, more than the allocation in Python.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from snake_mj._loop_kernels import first_nonfinite
from snake_mj.analytic._layout import p_dot_index, p_index, state_length, theta_dot_index
from snake_mj.analytic._rk4_kernel import rk4_hold_inline
from snake_mj.plant._kernels import clip_into, numpy_sum, state_status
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


@numba.njit(cache=True)
def chain_read(qpos: np.ndarray, qvel: np.ndarray, idx: np.ndarray, lNt: np.ndarray) -> np.ndarray:
    """The flat book state x = (θ, p, θ̇, ṗ) of a MuJoCo snake: θ_i = θ_n + Σ_{j ≥ i} φ_j (hinges),
    the CM from the head link's (book eq. 1.3 inverted). ``idx`` = [qpos addresses of φ_1..φ_{n−1};
    qvel addresses of φ̇; qpos of x, y, yaw; qvel of x, y, yaw] (2n + 4 entries); ``lNt``: l times
    the head's row of Nᵀ."""
    n = lNt.shape[0]
    p0, td, pd = p_index(n), theta_dot_index(n), p_dot_index(n)
    x = np.empty(state_length(n))
    q_root, v_root = 2 * (n - 1), 2 * (n - 1) + 3
    th_n, thd_n = qpos[idx[q_root + 2]], qvel[idx[v_root + 2]]
    x[n - 1] = th_n
    x[td + n - 1] = thd_n
    acc = 0.0
    accd = 0.0
    for i in range(n - 2, -1, -1):
        acc += qpos[idx[i]]
        accd += qvel[idx[n - 1 + i]]
        x[i] = th_n + acc
        x[td + i] = thd_n + accd
    sx = sy = svx = svy = 0.0
    for i in range(n):
        th, thd = x[i], x[td + i]
        c, s = math.cos(th), math.sin(th)
        sx += lNt[i] * c
        sy += lNt[i] * s
        svx += lNt[i] * s * thd
        svy += lNt[i] * c * thd
    x[p0] = qpos[idx[q_root]] + sx
    x[p0 + 1] = qpos[idx[q_root + 1]] + sy
    x[pd] = qvel[idx[v_root]] - svx
    x[pd + 1] = qvel[idx[v_root + 1]] + svy
    return x


@numba.njit(cache=True)
def weighted_bound(qpos: np.ndarray, qvel: np.ndarray, w: np.ndarray) -> bool:
    """Σ w_i |q̇_i| < 0.5 and Σ |q_i| finite (a sufficient test that a MuJoCo state is sound)."""
    s = 0.0
    for i in range(qvel.shape[0]):
        s += w[i] * abs(qvel[i])
    q = 0.0
    for i in range(qpos.shape[0]):
        q += abs(qpos[i])
    return s < 0.5 and q < 1e300


@numba.njit(cache=True)
def clip_write(a: np.ndarray, limit: float, ctrl: np.ndarray, act: np.ndarray, out: np.ndarray) -> None:
    """out = :func:`clip` (a, limit), also written into ``ctrl[act]`` (MuJoCo's controls): the
    saturation and the actuator write of a MuJoCo step in one call."""
    clip_into(a, limit, out)
    for i in range(out.shape[0]):
        ctrl[act[i]] = out[i]


@numba.njit(cache=True)
def chain_read_checked(qpos: np.ndarray, qvel: np.ndarray, idx: np.ndarray, lNt: np.ndarray, max_rate: float,
                       max_speed: float, out: np.ndarray) -> tuple[int, float]:
    """The divergence check of a MuJoCo snake after its physics steps and the book state it reads,
    in one call: out = :func:`chain_read` (the flat book state x) and (code, value), code −1 when a
    qpos or qvel entry is not finite, else :func:`state_status` of x (0: sound)."""
    x = chain_read(qpos, qvel, idx, lNt)
    for i in range(x.shape[0]):
        out[i] = x[i]
    if first_nonfinite(qpos) >= 0 or first_nonfinite(qvel) >= 0:
        return -1, 0.0
    return state_status(out, lNt.shape[0], max_rate, max_speed)


@numba.njit(cache=True)
def link_normals(geom1: np.ndarray, geom2: np.ndarray, efc_address: np.ndarray, efc_force: np.ndarray,
                 geom_to_link: np.ndarray, n: int) -> np.ndarray:
    """Normal force on each link from its contacts: the contact's first constraint force, added in
    contact order to the link of geom1 (or of geom2 when geom1 is not a link's), contacts without
    a link or without constraint rows skipped (= the numpy bincount of the plant)."""
    out = np.empty(n)
    _link_normals_into(geom1, geom2, efc_address, efc_force, geom_to_link, out)
    return out


@numba.njit(cache=True)
def _link_normals_into(geom1, geom2, efc_address, efc_force, geom_to_link, out) -> None:
    """:func:`link_normals` written into ``out`` (zeroed first)."""
    for i in range(out.shape[0]):
        out[i] = 0.0
    for c in range(geom1.shape[0]):
        k = geom_to_link[geom1[c]]
        if k < 0:
            k = geom_to_link[geom2[c]]
        a = efc_address[c]
        if k >= 0 and a >= 0:
            out[k] += efc_force[a]


@numba.njit(cache=True)
def planar_health(geom: np.ndarray, efc_address: np.ndarray, efc_force: np.ndarray, geom_to_link: np.ndarray,
                  qpos: np.ndarray, qvel: np.ndarray, q_z: int, q_lift: np.ndarray, z_rest: np.ndarray,
                  normals: np.ndarray) -> tuple[int, float, bool]:
    """The MuJoCo planar snake's health in one call: ``normals`` = :func:`link_normals` (``geom``
    = the contacts' (geom1, geom2) rows), and (links without contact, :func:`lift_and_nan`)."""
    n = normals.shape[0]
    _link_normals_into(geom[:, 0], geom[:, 1], efc_address, efc_force, geom_to_link, normals)
    without = 0
    for i in range(n):
        if normals[i] <= 0.0:
            without += 1
    lift, nan = lift_and_nan(qpos, qvel, q_z, q_lift, z_rest)
    return without, lift, nan


PROBE_PLANAR, PROBE_CHAIN = np.int8, np.int16
"""The health probes a compiled block runs after its lead period (``snake_mj.blocks._kernels._probe``):
the dtype of an empty array ahead of the probe's arguments, :func:`planar_health_at`'s (the planar
snake) or :func:`chain_health_at`'s (the channel)."""


@numba.njit(cache=True)
def _link_normals_at(d_addr: int, lay: np.ndarray, geom_to_link: np.ndarray, normals: np.ndarray) -> int:
    """:func:`_link_normals_into` on the contacts and constraint forces of the mjData at ``d_addr``
    (``lay``: :func:`snake_mj.plant._mjdata.contact_layout`), in its order; returns ncon."""
    for i in range(normals.shape[0]):
        normals[i] = 0.0
    ncon = load_int(d_addr + lay[NCON])
    first, efc = load_pointer(d_addr + lay[CONTACT]), load_pointer(d_addr + lay[EFC_FORCE])
    for c in range(ncon):
        con = first + c * lay[CONTACT_SIZE]
        k = geom_to_link[load_int(con + lay[CONTACT_GEOM])]
        if k < 0:
            k = geom_to_link[load_int(con + lay[CONTACT_GEOM] + 4)]
        a = load_int(con + lay[CONTACT_EFC_ADDRESS])
        if k >= 0 and a >= 0:
            normals[k] += load_double(efc + 8 * a)
    return ncon


@numba.njit(cache=True)
def _warning_count(warn_number: np.ndarray) -> int:
    """MuJoCo's warning counters summed (``data.warning.number``)."""
    w = 0
    for i in range(warn_number.shape[0]):
        w += warn_number[i]
    return w


@numba.njit(cache=True)
def planar_health_at(d_addr: int, lay: np.ndarray, geom_to_link: np.ndarray, qpos: np.ndarray, qvel: np.ndarray,
                     q_z: int, q_lift: np.ndarray, z_rest: np.ndarray, warn_number: np.ndarray, weight: float,
                     normals: np.ndarray) -> tuple[int, float, int, float, bool, int]:
    """:func:`planar_health` with the contacts and constraint forces read from the mjData at
    ``d_addr`` itself (:func:`_link_normals_at`), the normals' sum in numpy's order
    (:func:`snake_mj.plant._kernels.numpy_sum`) and MuJoCo's warning counters summed, so that the
    health of a logged period is one compiled call with nothing built from the bindings (their
    ``data.contact`` views are made anew at every call). Returns (ncon, Σ normals / ``weight``,
    links without contact, the highest lift, a qpos/qvel entry not finite, the warning count);
    with no contact only ncon is meaningful."""
    ncon = _link_normals_at(d_addr, lay, geom_to_link, normals)
    if ncon == 0:
        return 0, math.nan, 0, math.nan, False, 0
    n = normals.shape[0]
    without = 0
    for i in range(n):
        if normals[i] <= 0.0:
            without += 1
    lift, nan = lift_and_nan(qpos, qvel, q_z, q_lift, z_rest)
    return ncon, numpy_sum(normals, 0, n) / weight, without, lift, nan, _warning_count(warn_number)


@numba.njit(cache=True)
def chain_health_at(d_addr: int, lay: np.ndarray, geom_to_link: np.ndarray, qpos: np.ndarray, qvel: np.ndarray,
                    warn_number: np.ndarray, normals: np.ndarray) -> tuple[float, bool, int]:
    """The MuJoCo channel snake's health from the mjData at ``d_addr`` (:func:`_link_normals_at`):
    (Σ of the links' normal forces in numpy's order, a qpos/qvel entry not finite, the warning
    count), what :meth:`MujocoChannelPlant.health` computes from the bindings."""
    _link_normals_at(d_addr, lay, geom_to_link, normals)
    return numpy_sum(normals, 0, normals.shape[0]), not _state_finite(qpos, qvel), _warning_count(warn_number)


@numba.njit(cache=True)
def lift_and_nan(qpos: np.ndarray, qvel: np.ndarray, q_z: int, q_lift: np.ndarray, z_rest: np.ndarray):
    """(highest link above its resting height, a qpos/qvel entry is not finite) of the MuJoCo
    planar snake: link i sits at z + Σ_{k ≥ i} lift_k (lift_k of link k on link k + 1; none per
    link without lift joints), as :meth:`MujocoPlanarPlant.link_heights`."""
    n = z_rest.shape[0]
    z = qpos[q_z]
    best = -math.inf
    nan = False
    acc = 0.0
    for i in range(n - 1, -1, -1):
        if q_lift.shape[0] == 0:
            h = z
        elif i == n - 1:
            h = z + 0.0
        else:
            acc = qpos[q_lift[i]] if i == n - 2 else acc + qpos[q_lift[i]]  # the running sum from the head
            h = z + acc
        d = h - z_rest[i]
        if d != d:
            nan = True
        elif d > best:
            best = d
    if nan:  # as numpy's max: NaN wins
        best = math.nan
    return best, not _state_finite(qpos, qvel)


@numba.njit(cache=True)
def _state_finite(qpos: np.ndarray, qvel: np.ndarray) -> bool:
    """Every qpos and qvel entry finite (the MuJoCo snakes' NaN health)."""
    for i in range(qpos.shape[0]):
        if not math.isfinite(qpos[i]):
            return False
    for i in range(qvel.shape[0]):
        if not math.isfinite(qvel[i]):
            return False
    return True


@numba.njit(cache=True)
def record_step(j: int, friction: np.ndarray, solref: np.ndarray, xfrc: np.ndarray, F: np.ndarray, S: np.ndarray,
                X: np.ndarray) -> None:
    """F[j] = friction, S[j] = solref, X[j] = xfrc (the bench's record of the inputs of physics
    step j, for its floor replay)."""
    F[j] = friction
    S[j] = solref
    X[j] = xfrc


@numba.njit(cache=True, error_model="numpy")  # the inlined RK4's
def advance_checked(x: np.ndarray, tau: np.ndarray, limit: float, prm: np.ndarray, c1: float, c2: float, dt: float,
                    substeps: int, max_rate: float, max_speed: float, x_out: np.ndarray,
                    tau_out: np.ndarray) -> tuple[int, float]:
    """One analytic-plant period in one call: saturate τ (into ``tau_out``), the compiled RK4 of
    :func:`snake_mj.analytic._rk4_kernel.rk4_hold_chain` (x(t + dt) into ``x_out``), then
    :func:`state_status`. Returns (status code, value)."""
    clip_into(tau, limit, tau_out)
    xn = rk4_hold_inline(x, tau_out, prm, c1, c2, dt, substeps)
    for i in range(xn.shape[0]):
        x_out[i] = xn[i]
    return state_status(x_out, tau.shape[0] + 1, max_rate, max_speed)
