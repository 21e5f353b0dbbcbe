"""The compiled blocks of the control loop (private; :mod:`snake_mj.blocks` is their API): the
control periods between two logged samples, plant and law together, in one compiled call.

A block runs, period after period, exactly what the Python loop of :func:`snake_mj.runner.run_loop`
runs with the compiled kernels: the law's kernel on the observed state (with its own state
advanced as its Python wrapper advances it), the non-finite torque check, the plant's period (the
saturation, the actuator write, the physics steps, the state read and the divergence check) and
the loop's totals. One kernel per plant engine (``mujoco_chain``, planar or in the channel, the
channel's walls updated before every physics step; ``analytic_chain``); the law is
chosen when the kernel compiles, from its argument tuple (:func:`snake_mj.blocks._laws._law`,
:data:`snake_mj.blocks._laws.LAW_TAGS`), so a (plant, law) pair is one compiled specialization and
a new law is one more branch there. The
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

from snake_mj._loop_kernels import first_nonfinite, step_totals
from snake_mj.analytic._channel_kernels import channel_rate_kernel
from snake_mj.analytic._layout import theta_dot_index
from snake_mj.blocks._laws import _law, _log_next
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


@numba.njit(cache=True)
def _close_lead(code, x, x_ro, xn, x_fail, applied, lead, limit, dt, totals, hout) -> int:
    """:func:`_close` for a block's lead period (its command ``lead``); when it completed,
    ``hout[6]`` = 1 and ``lead`` holds the torque it applied (the saturated command, for its
    logged row)."""
    stop = _close(code, x, x_ro, xn, x_fail, applied, lead, limit, dt, totals)
    if stop == COMPLETED:
        hout[6] = 1.0
        lead[:] = applied
    return stop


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
        stop = _close_lead(code, x, x_ro, xn, x_fail, applied, lead, limit, dt, totals, hout)
        if stop != COMPLETED:
            return 0, stop, time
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
                   totals, logged, x_fail, lead, hout):
    """``count`` periods of a law on the analytic snake (:meth:`AnalyticPlant._period_compiled`),
    planar or in the channel (its substep count re-picked after every period: :func:`_substeps`),
    after the lead period when ``lead`` holds a command, as :func:`mujoco_chain` runs it (its
    friction and substep count the plant's now, as its step takes them), with the plant's health
    after it into ``hout`` as :meth:`AnalyticPlant.health` reads it (written = 1; NaN in the
    state)."""
    xn = np.empty_like(x)
    hout[0], hout[6] = 0.0, 0.0
    if lead.shape[0]:
        code, _ = advance_checked(x_ro, lead, limit, plant_prm, c1, c2, dt, substeps, max_rate, max_speed, xn, applied)
        time += dt
        stop = _close_lead(code, x, x_ro, xn, x_fail, applied, lead, limit, dt, totals, hout)
        if stop != COMPLETED:
            return 0, stop, time
        hout[0], hout[4] = 1.0, 1.0 if first_nonfinite(x_ro) >= 0 else 0.0
        substeps = _substeps(resub, x_ro, plant_prm, dt, substeps)
        if substeps == 0 or hout[4] != 0.0:  # the plant's Python side raises, at this state
            return 0, TO_PYTHON, time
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
