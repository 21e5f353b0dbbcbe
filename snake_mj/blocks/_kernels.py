"""The compiled blocks of the control loop (private; :mod:`snake_mj.blocks` is their API): the
control periods between two logged samples, plant and law together, in one compiled call.

A block runs, period after period, exactly what the Python loop of :func:`snake_mj.runner.run_loop`
runs with the compiled kernels: the law's kernel on the observed state (with its own state
advanced as its Python wrapper advances it), the non-finite torque check, the plant's period (the
saturation, the actuator write, the physics steps, the state read and the divergence check) and
the loop's totals. One kernel per plant engine (``mujoco_chain``, planar or in the channel, the
channel's walls updated before every physics step; ``analytic_chain``); the law is
chosen when the kernel compiles, from its argument tuple (:func:`_law`, :data:`LAW_TAGS`), so a
(plant, law) pair is one compiled specialization and a new law is one more branch there. The
kernels they call are the ones the Python path calls, with the same arguments in the same order,
so the series are the same bit for bit (``tests/test_blocks.py``).

Each period first takes the task's ground friction of that period when the task changes it
(``fric``, (c_t, c_n) per period; empty: unchanged), as the plant's ``set_ground_friction`` would.

A block stops before a period whose torque is not finite, or whose friction would make the
analytic plant pick another substep count, without committing anything of it (the Python loop
then runs that period: it fails the run, or re-picks, as it always does), and after a period
whose state fails the divergence check, with the plant's time advanced, ``x`` the state before
that period and ``x_fail`` the state after it (the plant's Python side then raises as its own step
does). It returns (periods completed, stop code, the plant's time).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.core import types
from numba.extending import overload

from controllers._c1_kernel import GAINS, c1_kernel
from controllers._flat_kernel import flat_kernel
from controllers._gait_kernel import gait_pd_kernel
from controllers._tdc_kernel import LOGGED_HEAD as TDC_LOGGED_HEAD
from controllers._tdc_kernel import tdc_kernel
from snake_mj._loop_kernels import step_totals
from snake_mj.analytic._channel_kernels import channel_loads_kernel, channel_rate_kernel
from snake_mj.analytic._layout import p_dot_index, theta_dot_index
from snake_mj.plant._mjdata import call_pp
from snake_mj.robots.snake.plant._channel_kernel import update_walls_at
from snake_mj.robots.snake.plant._kernels import (
    PROBE_CHAIN,
    PROBE_PLANAR,
    advance_checked,
    chain_health_at,
    chain_read_checked,
    clip_write,
    planar_health_at,
)

COMPLETED, TO_PYTHON, DIVERGED, DIVERGED_NAN = 0, 1, 2, 3
"""A block's stop codes (TO_PYTHON: the next period runs in the Python loop; DIVERGED_NAN: a MuJoCo
qpos or qvel entry is not finite)."""
ETA = GAINS.start + 2
"""Where the sliding-mode switching gain η sits in the c1 law's ``prm`` (:meth:`FusedC1.set_eta`)."""
# the c1 law's opts: [want_psi, manifold f2, mode, adaptive η, μ, η̄, Te]
O_PSI, O_MANIFOLD, O_MODE, O_ADAPT, O_MU, O_ETA_BAR, O_DT = range(7)
# the c1 law's state: [λ, λ̇, φ0, φ̇0, η]
S_ETA = 4


@numba.njit(cache=True, error_model="numpy")
def _c1_law(x, prm, opts, st, ref, loads, tau, h) -> bool:
    """One period of the c1 law family (C1, C2, C3: :class:`controllers.laws.FusedC1` and, for
    C3, :meth:`controllers.smc.ASMCController.after_step`) at the flat state ``x``: τ into ``tau``;
    False, with ``st`` untouched, when τ is not finite."""
    n = h.shape[0] + 1
    td, pd = theta_dot_index(n), p_dot_index(n)
    mode = int(opts[O_MODE])
    if mode == 1:
        prm[ETA] = st[S_ETA]  # FusedC1.set_eta(gain())
    u_lam, u_phi0, psi3, s1, s2, lam, lam_dot, phi0, phi0_dot = c1_kernel(
        x[0:n], x[td:td + n], x[pd:pd + 2], prm, st[0], st[1], st[2], st[3], ref, loads, opts[O_PSI] != 0.0,
        opts[O_MANIFOLD] != 0.0, mode, tau, h)
    for i in range(tau.shape[0]):
        if not math.isfinite(tau[i]):
            return False
    st[0], st[1], st[2], st[3] = lam, lam_dot, phi0, phi0_dot
    if opts[O_ADAPT] != 0.0:  # η += η̇ Te, η̇ of book eq. 2.34 (controllers.smc.asmc_rate)
        eta, mu, dt = st[S_ETA], opts[O_MU], opts[O_DT]
        norm = math.sqrt(s1 * s1 + s2 * s2)
        if eta > mu:
            v = norm - 4.0 * eta * dt
            sign = 1.0 if v > 0 else (-1.0 if v < 0 else (0.0 if v == 0 else math.nan))
            rate = opts[O_ETA_BAR] * norm * sign
        else:
            rate = mu
        st[S_ETA] = eta + rate * dt
    return True


@numba.njit(cache=True, error_model="numpy")
def _gait_law(t, x, prm, ref_out, tau, h) -> bool:
    """One period of the fixed gait's PD (:meth:`controllers.gait.GaitController._step_compiled`)
    at time t; False when τ is not finite (the law has no state)."""
    n = h.shape[0] + 1
    td = theta_dot_index(n)
    gait_pd_kernel(t, x[0:n], x[td:td + n], prm, tau, h, ref_out)
    for i in range(tau.shape[0]):
        if not math.isfinite(tau[i]):
            return False
    return True


# the TDC law's state: [λ, λ̇, φ0, φ̇0, first period]; opts: [robust, Te, the margin mode of (3.9)]
T_FIRST = 4


@numba.njit(cache=True, error_model="numpy")
def _tdc_period(x, cst, kprm, Mbar, g1, st, history, saved, opts, loads, buf, comp, ref, tau_applied, margin):
    """One period of C4/C5 (:meth:`controllers.tdc.TDCController.step` on its compiled core): the
    kernel on the compensator of the period's start and the torque applied in the last period,
    with the margin of (3.9) in mode ``margin`` (0: not computed), then the compensator advanced as
    :meth:`Compensator.advance` does. Returns (τ finite, u_λ, u_φ0, margin 3.9, margin 3.22, ψ3,
    η_h, η_σ), the kernel's outputs in ``buf``; τ not finite: the state and the one-period history
    as they were."""
    nj = tau_applied.shape[0]
    n = nj + 1
    td, pd = theta_dot_index(n), p_dot_index(n)
    saved[:] = history
    comp[0], comp[1], comp[2], comp[3] = st[0], st[1], st[2], st[3]
    u_lam, u_phi0, m_h, m_s, psi3, eta_h, eta_s = tdc_kernel(
        x[0:n], x[td:td + n], x[pd:pd + 2], cst, kprm, Mbar, g1, comp, ref, history, tau_applied, st[T_FIRST] != 0.0,
        opts[0] != 0.0, margin, loads, buf)
    for i in range(nj):
        if not math.isfinite(buf[i]):
            history[:] = saved
            return False, u_lam, u_phi0, m_h, m_s, psi3, eta_h, eta_s
    dt = opts[1]
    lam, lam_dot, phi0, phi0_dot = st[0], st[1], st[2], st[3]
    st[0] = lam + (lam_dot * dt + 0.5 * u_lam * dt * dt)
    st[1] = lam_dot + u_lam * dt
    st[2] = phi0 + (phi0_dot * dt + 0.5 * u_phi0 * dt * dt)
    st[3] = phi0_dot + u_phi0 * dt
    st[T_FIRST] = 0.0
    return True, u_lam, u_phi0, m_h, m_s, psi3, eta_h, eta_s


@numba.njit(cache=True, error_model="numpy")
def _tdc_law(x, cst, kprm, Mbar, g1, st, history, saved, opts, loads, buf, comp, ref, tau_applied, tau, h) -> bool:
    """One period of C4/C5 in a block (:func:`_tdc_period`), τ and h into ``tau`` and ``h``; False
    when τ is not finite. The margins of conditions (3.9) and (3.22) are logged signals only (no
    law or state reads them) and a block's periods log nothing, so the kernel runs with margin
    mode 0: τ and the history are the same bits, and (3.9)'s 9 × 9 extreme eigenvalues, about 5 of
    the step's 11 µs, are not computed."""
    nj = tau.shape[0]
    ok = _tdc_period(x, cst, kprm, Mbar, g1, st, history, saved, opts, loads, buf, comp, ref, tau_applied, 0)[0]
    for i in range(nj):
        tau[i] = buf[i]
        h[i] = buf[nj + i]
    return ok


@numba.njit(cache=True, error_model="numpy")
def _tdc_logged(x, cst, kprm, Mbar, g1, st, history, saved, opts, loads, buf, comp, ref, tau_applied, out) -> bool:
    """The logged form of C4/C5 (:data:`controllers._tdc_kernel.LOGGED_HEAD`'s layout into
    ``out``): :func:`_tdc_period` with the controller's margin mode (``opts[2]``), the compensator
    of the period's start and every output its step logs; False, with the law's state and
    history as they were (its scratch arrays written), when τ is not finite."""
    lam, lam_dot, phi0, phi0_dot = st[0], st[1], st[2], st[3]
    ok, u_lam, u_phi0, m_h, m_s, psi3, eta_h, eta_s = _tdc_period(
        x, cst, kprm, Mbar, g1, st, history, saved, opts, loads, buf, comp, ref, tau_applied, int(opts[2]))
    if not ok:
        return False
    out[1], out[2], out[3], out[4], out[5], out[6] = u_lam, u_phi0, lam, lam_dot, phi0, phi0_dot
    out[7], out[8], out[9], out[10], out[11] = m_h, m_s, psi3, eta_h, eta_s
    out[TDC_LOGGED_HEAD:TDC_LOGGED_HEAD + buf.shape[0]] = buf
    return True


# the flat law's state: [λ, λ̇, φ0, φ̇0, η0, F of the last period known]; opts: [robust, Te, 2.0]
F_KNOWN = 5


@numba.njit(cache=True, error_model="numpy")
def _flat_law(x, prm, st, F_prev, opts, comp, loads, buf, ref, tau, h) -> bool:
    """One period of C6/C7 (:meth:`controllers.flat.FlatController._step_compiled`): the kernel on
    the compensator with λ̇² as Python's ``**`` computes it (the C library's ``pow``, with the
    exponent a run-time value so that it is not folded into a product), C7's η0 and F of the
    last period advanced, then the compensator; False, with the state as it was, when τ is not
    finite."""
    n = h.shape[0] + 1
    nj = n - 1
    td, pd = theta_dot_index(n), p_dot_index(n)
    comp[0], comp[1], comp[2], comp[3] = st[0], st[1], st[2], st[3]
    comp[4] = math.pow(st[1], opts[2])
    u_lam, u_phi0, _, _, eta_next = flat_kernel(x[0:n], x[td:td + n], x[pd:pd + 2], prm, comp, ref, st[4], F_prev,
                                                st[F_KNOWN] != 0.0, loads, buf)
    for i in range(nj):
        tau[i] = buf[i]
        h[i] = buf[nj + i]
        if not math.isfinite(tau[i]):
            return False
    if opts[0] != 0.0:
        st[4] = eta_next
        F_prev[:] = buf[2 * nj:]
        st[F_KNOWN] = 1.0
    dt = opts[1]
    lam, lam_dot, phi0, phi0_dot = st[0], st[1], st[2], st[3]
    st[0] = lam + (lam_dot * dt + 0.5 * u_lam * dt * dt)
    st[1] = lam_dot + u_lam * dt
    st[2] = phi0 + (phi0_dot * dt + 0.5 * u_phi0 * dt * dt)
    st[3] = phi0_dot + u_phi0 * dt
    return True


@numba.njit(cache=True)
def _held_law(st, held, tau) -> bool:
    """A period of a learned policy that holds its torque (:meth:`controllers.policy.PolicyController.step`
    between two evaluations of its network, ``st`` = [period count, periods held]): the held
    torque into ``tau``; False, with nothing changed, at a period whose network is evaluated
    (that period runs in the Python loop, as every logged one does)."""
    if st[0] % st[1] == 0:
        return False
    tau[:] = held
    st[0] += 1
    return True


@numba.njit(cache=True)
def _channel_loads(m, x_buf, lprm, mu, out) -> None:
    """The nominal wall loads [F̂_x; F̂_y; τ̂_e] of C8 and C9 at the measurement ``m``
    (:class:`snake_mj.analytic.fast.ChannelLoads` on the concatenated measurement: a writable copy)."""
    x_buf[:] = m
    channel_loads_kernel(x_buf, lprm, mu, out)


@numba.njit(cache=True)
def _measure(j, x, z, sig, m) -> None:
    """The measurement of period ``j``: m = x + σ z on the noisy entries, x elsewhere (as
    :meth:`snake_mj.perturb.Perturbation.observe` adds it); nothing when the run has no noise (then
    ``m`` is ``x`` itself)."""
    if z.shape[0]:
        for i in range(x.shape[0]):
            m[i] = x[i] + sig[i] * z[j, i] if sig[i] > 0 else x[i]


@numba.njit(cache=True)
def _delay(tau, ring, qi, k, sent) -> None:
    """The command that reaches the actuators (:meth:`snake_mj.perturb.Perturbation.actuate`): τ
    itself, or with a delay of k periods the command of k periods ago (zeros until then), from
    the ring ``ring`` of k + 1 commands, ``qi`` = [head, size]."""
    if k == 0:
        sent[:] = tau
        return
    m = ring.shape[0]
    ring[(qi[0] + qi[1]) % m] = tau
    qi[1] += 1
    if qi[1] > k:
        sent[:] = ring[qi[0]]
        qi[0] = (qi[0] + 1) % m
        qi[1] -= 1
    else:
        sent[:] = 0.0


@numba.njit(cache=True)
def _totals(applied, tau, x, limit, dt, totals) -> None:
    """The loop's per-period totals (energy, ∫‖τ‖², saturated periods and joint samples, max ‖τ‖),
    with θ̇ of the period's start, as :func:`snake_mj.runner.run_loop` adds them."""
    n = applied.shape[0] + 1
    td = theta_dot_index(n)
    power, sat_any, sat_count, norm = step_totals(applied, tau, x[td:td + n], limit)
    totals[0] += power * dt
    totals[1] += norm * norm * dt
    totals[2] += sat_any
    totals[3] += sat_count
    if norm > totals[4]:
        totals[4] = norm


def _walls(walls, d_addr):
    """The plant's work before each physics step: nothing (``walls`` empty: the planar snake), or
    the channel's wall update (``walls``: the arguments of :func:`update_walls_at` after the
    mjData's address). Compiled code only."""
    raise NotImplementedError("compiled code only")


@overload(_walls, jit_options={"error_model": "numpy"})
def _walls_of(walls, d_addr):
    if isinstance(walls, types.BaseTuple) and len(walls) == 0:
        return lambda walls, d_addr: None
    return lambda walls, d_addr: update_walls_at(d_addr, walls[0], walls[1], walls[2], walls[3], walls[4], walls[5],
                                                 walls[6], walls[7])


def _probe(probe, d_addr, qpos, qvel, hout):
    """The plant's health after a block's lead period (the logged one) into ``hout`` = [written,
    Σ normals / (n m g), links without contact, highest lift, NaN, MuJoCo's warning count, -,
    Σ normals]: ``probe`` = (tag, the arguments of the plant's health kernel after the mjData and
    its state), the tag :data:`PROBE_PLANAR` (:func:`planar_health_at`; written = 0 when the
    mjData has no contact: the plant's Python health then reads it, as
    :meth:`MujocoPlanarPlant.health` does) or :data:`PROBE_CHAIN` (:func:`chain_health_at`, the
    channel); () none. Compiled code only."""
    raise NotImplementedError("compiled code only")


@overload(_probe)
def _probe_of(probe, d_addr, qpos, qvel, hout):
    tag = probe[0].dtype if isinstance(probe, types.BaseTuple) and len(probe) and isinstance(
        probe[0], types.Array) else None
    if tag == numba.from_dtype(np.dtype(PROBE_PLANAR)):
        def planar(probe, d_addr, qpos, qvel, hout):
            ncon, ratio, without, lift, nan, warnings = planar_health_at(
                d_addr, probe[1], probe[2], qpos, qvel, probe[3], probe[4], probe[5], probe[6], probe[7], probe[8])
            hout[0] = 1.0 if ncon else 0.0
            hout[1], hout[2], hout[3], hout[4], hout[5] = ratio, without, lift, nan, warnings
        return planar
    if tag == numba.from_dtype(np.dtype(PROBE_CHAIN)):
        def chain(probe, d_addr, qpos, qvel, hout):
            total, nan, warnings = chain_health_at(d_addr, probe[1], probe[2], qpos, qvel, probe[3], probe[4])
            hout[0], hout[4], hout[5], hout[7] = 1.0, nan, warnings, total
        return chain

    def nothing(probe, d_addr, qpos, qvel, hout):
        hout[0] = 0.0
    return nothing


@numba.njit(cache=True, error_model="numpy")
def _mujoco_period(j, fric, pf, r0, r1, kappa, mj_step, m_addr, d_addr, walls, n_sub, ctrl, act, qpos, qvel, read_adr,
                   lNt, limit, max_rate, max_speed, tau, applied, xn) -> int:
    """One period of a MuJoCo snake (:meth:`SnakeMujocoPlant._step_compiled`, ``mj_step`` at the
    address of its C function), after the friction μ = κ c of period ``j`` on the ground pairs ``r0:r1`` of
    ``pf`` (``model.pair_friction``) as :meth:`MujocoPlanarPlant.set_ground_friction` writes it,
    with the plant's ``walls`` work before each physics step (:func:`_walls`: the channel's
    :meth:`MujocoChannelPlant._update_walls`, which its ``_before_step`` and
    ``_before_physics_step`` run). Returns :func:`chain_read_checked`'s code (0: sound) and the
    state read into ``xn``."""
    if fric.shape[0]:
        mu_t, mu_n = kappa * fric[j, 0], kappa * fric[j, 1]
        for r in range(r0, r1):
            pf[r, 0] = mu_t
            pf[r, 1] = mu_n
    clip_write(tau, limit, ctrl, act, applied)
    for _ in range(n_sub):
        _walls(walls, d_addr)
        call_pp(mj_step, m_addr, d_addr)
    code, _ = chain_read_checked(qpos, qvel, read_adr, lNt, max_rate, max_speed, xn)
    return code


@numba.njit(cache=True)
def _analytic_coef(j, fric, coulomb, kappa, lo, hi, c1, c2):
    """(whether the period can run here, its friction coefficients): (c1, c2) = κ c (Coulomb) or c
    (viscous) of period ``j`` as :meth:`AnalyticPlanarPlant.set_ground_friction` sets them, while
    their larger one stays in [lo, hi], where the substep count is the current one."""
    if not fric.shape[0]:
        return True, c1, c2
    a, b = (kappa * fric[j, 0], kappa * fric[j, 1]) if coulomb else (fric[j, 0], fric[j, 1])
    c_max = b if b > a else a  # Python's max((a, b))
    return (lo <= c_max and c_max <= hi), a, b


LAW_TAGS = {"c1": np.int8, "gait": np.int16, "tdc": np.int32, "flat": np.int64, "c8": np.uint8, "c9": np.uint16,
            "held": np.uint32}
"""The law family's tag: the dtype of an empty array ahead of the law's arguments in its tuple.
A dtype is the part of a plain tuple's type that compiled code can branch on when it compiles and
that numba's on-disk cache keeps (a named tuple's class is not, and is compiled again every
process)."""


def _law(la, t, m, ref, applied, tau, h):
    """One period of the law of tuple ``la`` = (tag, *its arguments) at time t on the measurement
    ``m``: τ into ``tau``, False (its state untouched) when τ is not finite. Compiled code only."""
    raise NotImplementedError("compiled code only")


@overload(_law, jit_options={"error_model": "numpy"})
def _law_of(la, t, m, ref, applied, tau, h):
    tag = la[0].dtype if isinstance(la, types.BaseTuple) and isinstance(la[0], types.Array) else None
    if tag == types.int8:
        return lambda la, t, m, ref, applied, tau, h: _c1_law(m, la[1], la[2], la[3], ref, la[4], tau, h)
    if tag == types.int16:
        return lambda la, t, m, ref, applied, tau, h: _gait_law(t, m, la[1], la[2], tau, h)
    if tag == types.int32:
        return lambda la, t, m, ref, applied, tau, h: _tdc_law(m, la[1], la[2], la[3], la[4], la[5], la[6], la[7],
                                                              la[8], la[9], la[10], la[11], ref, applied, tau, h)
    if tag == types.int64:
        return lambda la, t, m, ref, applied, tau, h: _flat_law(m, la[1], la[2], la[3], la[4], la[5], la[6], la[7],
                                                               ref, tau, h)
    if tag == types.uint8:  # C8: the c1 law on the channel's nominal loads (la[4]) at the measurement
        def c8(la, t, m, ref, applied, tau, h):
            _channel_loads(m, la[5], la[6], la[7], la[4])
            return _c1_law(m, la[1], la[2], la[3], ref, la[4], tau, h)
        return c8
    if tag == types.uint16:  # C9: the flat law on the channel's nominal loads (la[6])
        def c9(la, t, m, ref, applied, tau, h):
            _channel_loads(m, la[8], la[9], la[10], la[6])
            return _flat_law(m, la[1], la[2], la[3], la[4], la[5], la[6], la[7], ref, tau, h)
        return c9
    if tag == types.uint32:
        return lambda la, t, m, ref, applied, tau, h: _held_law(la[1], la[2], tau)
    return None


def _logged(la, t, m, ref, applied, tau, h, out):
    """The logged form of the law of tuple ``la`` at time t on the measurement ``m``: its period as
    its controller's step runs it (the TDC margin in the controller's mode, not a block's 0), with
    the signals that step logs written into ``out`` (the family's layout, after ``out[0]``);
    False, the law's state untouched, when τ is not finite or the family has no logged form
    (:attr:`snake_mj.protocol.CompiledLaw.logged`). Compiled code only."""
    raise NotImplementedError("compiled code only")


@overload(_logged, jit_options={"error_model": "numpy"})
def _logged_of(la, t, m, ref, applied, tau, h, out):
    tag = la[0].dtype if isinstance(la, types.BaseTuple) and isinstance(la[0], types.Array) else None
    if tag == types.int32:
        return lambda la, t, m, ref, applied, tau, h, out: _tdc_logged(
            m, la[1], la[2], la[3], la[4], la[5], la[6], la[7], la[8], la[9], la[10], la[11], ref, applied, out)
    return lambda la, t, m, ref, applied, tau, h, out: False


@numba.njit(cache=True, error_model="numpy")
def _log_next(t, m_ro, la, ref, applied, tau, h, out) -> None:
    """The logged period after a block's last (when ``out`` is not empty): its law's logged form
    (:func:`_logged`) on the state the block ended at, out[0] = 1 when it ran."""
    if out.shape[0]:
        out[0] = 1.0 if _logged(la, t, m_ro, ref, applied, tau, h, out) else 0.0


@numba.njit(cache=True, error_model="numpy")
def law_periods(ts, xs, la, ref, applied, tau, h) -> int:
    """The law of ``la`` alone, one period at each row of ``xs`` (flat states, at the times ``ts``),
    as a block runs it: its compiled cost without the plant (the bench's ``law in block`` column).
    Returns how many periods gave a finite τ."""
    ok = 0
    for j in range(xs.shape[0]):
        ok += _law(la, ts[j], xs[j], ref, applied, tau, h)
    return ok


# --------------------------------------------------------------------------------------------- the kernels
# Each: (count, k0, t_dt, fric, *plant args, time, x, x_ro, z, sig, m, m_ro, ring, qi, k_delay, sent,
# la, ref, applied, tau, h, totals, logged, x_fail) → (periods completed, stop code, plant time).
# ``logged``: empty, or the buffer of the law's logged form for the period after the block's last
# (:func:`_log_next`; written only when every period completed; the run has neither noise nor delay).
# ``la``: the law's tuple (:func:`_law`). ``applied`` holds the torque applied in the period before
# the block on entry, and in the block's last period on exit. ``x_ro`` and ``m_ro`` are read-only
# views of the state ``x`` and of the measurement ``m`` (``x`` itself without noise; ``z``, ``sig``:
# the noise, :func:`_measure`), what the kernels read: the Python path hands them read-only arrays,
# so the law's and the plant's kernels are called with the argument types they already have
# compiled and cached, and a block kernel does not compile them again for new ones. ``ring``,
# ``qi``, ``k_delay``: the command delay (:func:`_delay`); ``sent``: the command that reaches the
# actuators.

@numba.njit(cache=True)
def _close(code, x, x_ro, xn, x_fail, applied, sent, limit, dt, totals) -> int:
    """The end of a period after the plant's check ``code``: the state that failed into
    ``x_fail`` (:data:`DIVERGED`, or :data:`DIVERGED_NAN` for a non-finite MuJoCo state), or the
    period's totals and its state into ``x`` (:data:`COMPLETED`)."""
    if code != 0:
        x_fail[:] = xn
        return DIVERGED_NAN if code < 0 else DIVERGED
    _totals(applied, sent, x_ro, limit, dt, totals)
    x[:] = xn
    return COMPLETED


@numba.njit(cache=True, error_model="numpy")
def mujoco_chain(count, k0, t_dt, fric, pf, r0, r1, kappa, mj_step, m_addr, d_addr, walls, probe, n_sub, ctrl, act,
                 qpos, qvel, read_adr, lNt, limit, max_rate, max_speed, dt, time, x, x_ro, z, sig, m, m_ro, ring, qi,
                 k_delay, sent, la, ref, applied, tau, h, totals, logged, x_fail, lead, hout):
    """``count`` periods of a law on a MuJoCo snake, planar or in the channel (:func:`_mujoco_period`),
    after the lead period when ``lead`` holds a command (the logged period before them, whose law
    ran in Python: its command, already delayed, its friction already set), with its totals and
    the plant's health after it (:func:`_probe`, into ``hout``); the block stops after the lead
    when that health is not written or reports NaN (the Python loop then reads or raises it).
    ``hout[6]`` = 1 when the lead period ran, and ``lead`` then holds the torque it applied."""
    xn = np.empty_like(x)
    hout[0], hout[6] = 0.0, 0.0
    if lead.shape[0]:
        no_fric = fric[0:0]
        code = _mujoco_period(0, no_fric, pf, r0, r1, kappa, mj_step, m_addr, d_addr, walls, n_sub, ctrl, act, qpos,
                              qvel, read_adr, lNt, limit, max_rate, max_speed, lead, applied, xn)
        time += dt
        stop = _close(code, x, x_ro, xn, x_fail, applied, lead, limit, dt, totals)
        if stop != COMPLETED:
            return 0, stop, time
        hout[6] = 1.0
        lead[:] = applied  # the lead's saturated torque, for its logged row
        _probe(probe, d_addr, qpos, qvel, hout)
        if hout[0] == 0.0 or hout[4] != 0.0:
            return 0, TO_PYTHON, time
    for j in range(count):
        _measure(j, x, z, sig, m)
        if not _law(la, (k0 + j) * t_dt, m_ro, ref, applied, tau, h):
            return j, TO_PYTHON, time
        _delay(tau, ring, qi, k_delay, sent)
        code = _mujoco_period(j, fric, pf, r0, r1, kappa, mj_step, m_addr, d_addr, walls, n_sub, ctrl, act, qpos,
                              qvel, read_adr, lNt, limit, max_rate, max_speed, sent, applied, xn)
        time += dt
        stop = _close(code, x, x_ro, xn, x_fail, applied, sent, limit, dt, totals)
        if stop != COMPLETED:
            return j, stop, time
    _log_next((k0 + count) * t_dt, m_ro, la, ref, applied, tau, h, logged)
    return count, COMPLETED, time


def _substeps(resub, x, plant_prm, dt, substeps):
    """The substep count of the next period: ``substeps`` (``resub`` empty: fixed), or the analytic
    channel's count at the state ``x`` a period ends at (:meth:`AnalyticChannelPlant._substeps_at`:
    ``resub`` = (floor force, fewest substeps, safety, RK4's real-axis limit), the arithmetic of
    :func:`snake_mj.integrate.stable_substeps`), or 0 when its stiffness rate is not a finite
    non-negative number (which the plant's Python side refuses). Compiled code only."""
    raise NotImplementedError("compiled code only")


@overload(_substeps)
def _substeps_of(resub, x, plant_prm, dt, substeps):
    if isinstance(resub, types.BaseTuple) and len(resub) == 0:
        return lambda resub, x, plant_prm, dt, substeps: substeps

    def channel(resub, x, plant_prm, dt, substeps):
        rate = channel_rate_kernel(x, plant_prm, resub[0])
        if not (rate >= 0) or not math.isfinite(rate):
            return 0
        k = max(1, math.ceil(dt * rate / (resub[2] * resub[3])))
        return max(resub[1], k)
    return channel


@numba.njit(cache=True, error_model="numpy")
def analytic_chain(count, k0, t_dt, fric, coulomb, kappa, lo, hi, plant_prm, c1, c2, substeps, resub, limit, max_rate,
                   max_speed, dt, time, x, x_ro, z, sig, m, m_ro, ring, qi, k_delay, sent, la, ref, applied, tau, h,
                   totals, logged, x_fail):
    """``count`` periods of a law on the analytic snake (:meth:`AnalyticPlant._period_compiled`),
    planar or in the channel (its substep count re-picked after every period: :func:`_substeps`)."""
    xn = np.empty_like(x)
    for j in range(count):
        _measure(j, x, z, sig, m)
        ok, a, b = _analytic_coef(j, fric, coulomb, kappa, lo, hi, c1, c2)
        if not ok or not _law(la, (k0 + j) * t_dt, m_ro, ref, applied, tau, h):
            return j, TO_PYTHON, time
        _delay(tau, ring, qi, k_delay, sent)
        code, _ = advance_checked(x_ro, sent, limit, plant_prm, a, b, dt, substeps, max_rate, max_speed, xn, applied)
        time += dt
        stop = _close(code, x, x_ro, xn, x_fail, applied, sent, limit, dt, totals)
        if stop != COMPLETED:
            return j, stop, time
        substeps = _substeps(resub, x_ro, plant_prm, dt, substeps)
        if substeps == 0:  # the plant's Python side raises, at the state of this period's end
            return j + 1, TO_PYTHON, time
    _log_next((k0 + count) * t_dt, m_ro, la, ref, applied, tau, h, logged)
    return count, COMPLETED, time
