"""The laws of the compiled blocks (private; :mod:`snake_mj.blocks._kernels` runs them): one
period of each law family the blocks run, as its controller's Python step runs it on the compiled
kernels (:func:`_law`, chosen when a block kernel compiles from the tag of the law's tuple,
:data:`LAW_TAGS`), and the logged form of the families that have one (:func:`_logged`: the law of
the logged period after a block, with the signals its step logs).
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
from snake_mj.analytic._channel_kernels import channel_loads_kernel
from snake_mj.analytic._layout import p_dot_index, theta_dot_index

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


@numba.njit(cache=True)
def _advance(st, u_lam, u_phi0, dt) -> None:
    """The compensator [λ, λ̇, φ0, φ̇0] = ``st[:4]`` over one period with u held, as
    :meth:`controllers.base.Compensator.advance` computes it (C4-C7 and C9's block laws)."""
    lam, lam_dot, phi0, phi0_dot = st[0], st[1], st[2], st[3]
    st[0] = lam + (lam_dot * dt + 0.5 * u_lam * dt * dt)
    st[1] = lam_dot + u_lam * dt
    st[2] = phi0 + (phi0_dot * dt + 0.5 * u_phi0 * dt * dt)
    st[3] = phi0_dot + u_phi0 * dt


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
    _advance(st, u_lam, u_phi0, opts[1])
    st[T_FIRST] = 0.0
    return True, u_lam, u_phi0, m_h, m_s, psi3, eta_h, eta_s


@numba.njit(cache=True, error_model="numpy")
def _tdc_law(x, cst, kprm, Mbar, g1, st, history, saved, opts, loads, buf, comp, ref, tau_applied, tau, h) -> bool:
    """One period of C4/C5 in a block (:func:`_tdc_period`), τ and h into ``tau`` and ``h``; False
    when τ is not finite. The margins of conditions (3.9) and (3.22) are logged signals only (no
    law or state reads them) and a block's periods log nothing, so the kernel runs with margin
    mode 0: τ and the history are the same bits, and (3.9)'s 9 × 9 extreme eigenvalues, about 5 of
    the step's 9 µs (C5, warm), are not computed."""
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
    _advance(st, u_lam, u_phi0, opts[1])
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
