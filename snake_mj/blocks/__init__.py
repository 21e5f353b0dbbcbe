"""The compiled blocks of the control loop: the control periods between two logged samples run
in one compiled call, plant and law together, when both offer a compiled form.

:func:`snake_mj.runner.run_loop` crosses from Python into compiled code about fifteen times a
control period (measurement, task, controller, plant, totals); at n = 10 those crossings cost
as much as the law's arithmetic and a third of MuJoCo's step. A logged period (every
``log_dt_s``) runs its measurement, controller step and row in Python; the periods between two of
them run here, and the logged period's plant step and the plant's health after it too (the
block's lead period, :meth:`Block.run`'s ``lead``) where the plant's kernel reads that health
(:attr:`snake_mj.plant.base.CompiledPlant.health`: the MuJoCo snakes, from the mjData; the
analytic snakes, whose health is NaN in the state), when

- the plant offers a :class:`snake_mj.plant.base.CompiledPlant` (its own compiled step, and
  per-step hooks only of a kind a block runs: the planar snake on MuJoCo and on the analytic
  engine; the MuJoCo channel, whose walls' update before every physics step reads the contacts of
  the step before from the mjData itself, :mod:`snake_mj.plant._mjdata`),
- the controller offers a :class:`snake_mj.protocol.CompiledLaw` (the book law itself on the
  numba kernels, not a subclass: C1-C9 and the fixed gait's PD; C8's and C9's nominal wall
  loads computed in the block at each period's measurement),
- a kernel is registered for the plant (:data:`KERNELS`) and the law is one it runs
  (:data:`snake_mj.blocks._laws.LAW_TAGS`),
- the measurement noise and the command delay, when the run has them, are those of
  :class:`snake_mj.perturb.Perturbation` (the noise of a block's periods drawn in Python at
  once, the same draws as one period at a time; the delay a ring of commands), and
- the task needs nothing of those periods but their ground friction
  (:meth:`snake_mj.task.Task.block_inputs`: a constant reference; the friction schedule evaluated
  in Python and written by the block, when the plant can take it).

A law whose family has a logged form (:attr:`snake_mj.protocol.CompiledLaw.logged`: C4 and C5)
also runs, at the end of a block, the law of the logged period after it, with the signals its
step logs (the margin of (3.9) included), when the run has neither noise nor delay; the loop then
logs that period without calling the controller's step (once it has timed
:data:`snake_mj.runner.TIMED_PERIODS` of the controller's steps in Python). The law's state
stays in the block's arrays from block to block, and goes back to the controller only before its
own step runs and when the run ends (:meth:`Block.release`).

Otherwise every period runs in Python, as before. The blocks run the kernels the Python path
runs, with the same arguments in the same order: every series is the same bit for bit
(``tests/test_blocks.py``; ``scripts/identity_check.py`` compares whole runs). A new plant or law
family is a branch of the law switch in :mod:`snake_mj.blocks._laws` (``_law`` and its tag),
a new plant family a kernel there and an entry in :data:`KERNELS`.
"""

from __future__ import annotations

from time import perf_counter
from typing import Any

import numpy as np

from controllers.base import ReferenceVector
from snake_mj.blocks import _kernels, _laws
from snake_mj.errors import SimulationDiverged
from snake_mj.perturb import Perturbation
from snake_mj.plant.base import CompiledPlant, Health
from snake_mj.protocol import CompiledLaw, ControlOutput, Reference
from snake_mj.state import state_length

KERNELS: dict[str, Any] = {"mujoco-chain": _kernels.mujoco_chain, "analytic-chain": _kernels.analytic_chain}
"""Plant family → the block kernel of its period; it runs every law of :data:`_laws.LAW_TAGS`."""
LEAD_KERNELS = frozenset({"mujoco-chain", "analytic-chain"})
"""The families whose kernel can run a lead period (:meth:`Block.run`'s ``lead``): it takes the
lead command and the health output after the loop's arguments."""


class Block:
    """The compiled periods of one run (made by :func:`block_for`).

    Attributes:
        totals: the loop's running totals [energy, ∫‖τ‖², saturated periods, saturated joint
            samples, max ‖τ‖], written by the loop before :meth:`run` and read after it.
        applied: the torque applied in the block's last period.
        periods: periods whose law ran in blocks so far (a lead period is not one of them).
        leads: whether :meth:`run` can take a lead period (the plant's kernel runs one and the
            plant reads its health in compiled code: :attr:`CompiledPlant.health`).
        lead_ran: whether the last :meth:`run` ran its lead period.
        logs: whether :meth:`run` can take ``log_next`` (the law has a logged form, and the run has
            neither noise nor delay: the logged period's measurement is the block's last state).
    """

    def __init__(self, plant: CompiledPlant, law: CompiledLaw, kernel: Any, n_inputs: int,
                 perturbation: Perturbation | None = None) -> None:
        self.plant, self.law, self.kernel, self.perturbation = plant, law, kernel, perturbation
        self._law_args = (np.empty(0, dtype=_laws.LAW_TAGS[law.family]), *law.args)  # the kernel's law tuple
        self._n = n_inputs + 1
        self._sent = np.zeros(n_inputs)
        self.totals = np.zeros(5)
        self.applied = np.zeros(n_inputs)
        self._tau, self._h = np.zeros(n_inputs), np.zeros(n_inputs)
        self._ref = ReferenceVector()
        self.periods = 0
        takes_lead = plant.family in LEAD_KERNELS
        self.leads = takes_lead and plant.health is not None
        self.lead_ran = False
        self._lead, self._hout = np.zeros(n_inputs), np.zeros(8)
        self._tail = (np.zeros(0), self._hout) if takes_lead else ()  # the lead's arguments: none this call
        # the arguments that do not change between blocks, allocated once (a block's Python side,
        # about 20 µs a call, is 2 µs a period of a 9-period block)
        nx = state_length(self._n)
        self._x_fail = np.empty(nx)
        self._no_noise = (np.zeros((0, nx)), np.zeros(nx))
        self._no_delay = (np.zeros((1, n_inputs)), np.zeros(2, dtype=np.int64))
        self._delay = 0 if perturbation is None else perturbation.params.delay_steps
        self._noisy = perturbation is not None and perturbation.noisy
        # the law's logged form (CompiledLaw.logged), on a measurement without noise or delay: two
        # buffers in turn, since the row of one logged period is recorded after the next block ran
        self.logs = law.logged is not None and not self._noisy and not self._delay
        self._log_bufs = (np.zeros(law.logged[0]), np.zeros(law.logged[0])) if self.logs else ()
        self._log_turn = 0
        self._logged_at = -1
        self._logged_ref: Reference | None = None
        self._holds = False  # the law's state is in the block's arrays, the controller's copy stale

    def run(self, count: int, k0: int, dt: float, time: float, reference: Reference, tau_applied: np.ndarray,
            friction: np.ndarray | None = None, lead: np.ndarray | None = None, log_next: bool = False) -> int:
        """Run up to ``count`` periods from period ``k0`` (t = k dt) and the plant's current state at
        plant time ``time``, with the torque applied in the period before, and the task's ground
        friction (c_t, c_n) of each period (None: unchanged); return the periods completed (fewer
        when the next one needs the Python loop). A period whose state diverges raises
        :class:`snake_mj.errors.SimulationDiverged` as the plant's step raises, after the periods
        before it are stored; a friction the plant cannot take runs nothing.

        ``lead`` (with :attr:`leads` only): the command of period ``k0 − 1``, whose law ran in the
        Python loop (a logged period), to run first as the plant's step would, with its totals;
        then :meth:`lead_health` is the plant's health after it, and the periods follow only when
        that health was read and is sound. :attr:`lead_ran` says whether it ran.

        ``log_next`` (with :attr:`logs` only): when all ``count`` periods complete, also run the law
        of period ``k0 + count`` in its logged form (a logged period, whose reference the task
        promises to be the block's: :meth:`snake_mj.task.Task.block_inputs`; the loop calls no
        controller step for it); :meth:`logged_output` is then its output. The law's state advances
        over that period as the controller's step advances it."""
        plant, law = self.plant, self.law
        self.lead_ran = False
        self._logged_at = -1
        if friction is not None and not plant.friction:
            return 0
        x = plant.state()
        x_ro = _read_only(x)
        x_fail = self._x_fail
        pert, n, noisy, delay = self.perturbation, self._n, self._noisy, self._delay
        if noisy:
            z, sig, saved = pert.block_noise(count, n)
            m = np.empty_like(x)
            m_ro = _read_only(m)
        else:
            (z, sig), m, m_ro = self._no_noise, x, x_ro
        if delay:
            ring, size = pert.block_queue(n - 1)
            qi = np.array([0, size], dtype=np.int64)
        else:
            ring, qi = self._no_delay
        if not self._holds:  # the controller's step ran since (or this is the first block)
            law.load()
            self._holds = True
        ref = self._ref.fill(reference)
        self.applied[:] = tau_applied
        fric = _NO_FRICTION if friction is None else friction
        tail = self._tail
        logged = _NO_LOG
        if log_next and self.logs:
            logged = self._log_bufs[self._log_turn]
            logged[0] = 0.0
        if lead is not None:
            self._lead[:] = lead
            tail = (self._lead, self._hout)
        done, code, time = self.kernel(count, k0, dt, fric, *plant.args(), time, x, x_ro, z, sig, m, m_ro, ring, qi,
                                       delay, self._sent, self._law_args, ref, self.applied, self._tau, self._h,
                                       self.totals, logged, x_fail, *tail)
        if logged.shape[0] and logged[0] != 0.0:
            self._logged_at = k0 + done
            self._logged_ref = reference
            self._log_turn ^= 1
        self.lead_ran = lead is not None and bool(self._hout[6] != 0.0)
        self.periods += done
        plant.store(time, x)
        if noisy:  # the periods measured: those completed, and the one that diverged (not a lead: no draw)
            used = done + (code >= _kernels.DIVERGED and (lead is None or self.lead_ran))
            if used < count:
                pert.rewind(saved, used, n)
        if delay:
            pert.store_queue(ring, int(qi[0]), int(qi[1]))
        if code >= _kernels.DIVERGED:
            plant.diverged(code == _kernels.DIVERGED_NAN, x_fail.copy())
            raise SimulationDiverged(time, "block", "the plant's check did not raise")  # pragma: no cover
        return done

    def release(self) -> None:
        """Hand the law's state back to the controller (``law.store``) if the block holds it: the
        loop calls this before the controller's own step and when the run ends. A block loads the
        state only after a release (``law.load``), so that consecutive blocks, whose logged periods
        run in them (:meth:`logged_output`), pass it on in their arrays."""
        if self._holds:
            self.law.store()
            self._holds = False

    def logged_output(self, k: int, reference: Reference) -> ControlOutput | None:
        """The controller's output for logged period ``k`` when the last :meth:`run` ran its law
        (``log_next``), as the controller's step would return it (its arrays views of the block's
        buffer, valid until the run after next); None otherwise. Raises RuntimeError when the
        task's ``reference`` of that period is not the one the law ran on (a task that breaks
        :meth:`snake_mj.task.Task.block_inputs`'s promise: the law's state is already past it)."""
        if self._logged_at != k:
            return None
        self._logged_at = -1
        if reference is not self._logged_ref:
            raise RuntimeError(f"the task's reference changed at the logged period t = {k} periods, after a "
                               "compiled block ran its law on the reference before (Task.block_inputs promises a "
                               "constant reference through the logged period after a block)")
        return self.law.logged[1](self._log_bufs[self._log_turn ^ 1])

    @property
    def lead_applied(self) -> np.ndarray:
        """The torque the last :meth:`run`'s lead period applied (the plant's saturation of its
        command: the kernel writes it over the command), when :attr:`lead_ran`; the block's own
        array, overwritten by the next lead."""
        return self._lead

    def lead_health(self) -> Health | None:
        """The plant's health after the last :meth:`run`'s lead period, or None when the block
        could not read it (then the plant's ``health()`` reads it: the block stopped after the lead)."""
        return self.plant.health(self._hout) if self.lead_ran and self._hout[0] != 0.0 else None


def law_seconds(controller: Any, times: np.ndarray, states: np.ndarray, reference: Reference,
                n_inputs: int) -> float | None:
    """Seconds per period of the controller's block law alone (:func:`_laws.law_periods`): one
    period at each row of ``states`` (flat states, ``snake_mj.state``'s layout, at ``times``), from
    the controller's state as it is; None when it offers no block law. Its state arrays are
    advanced and not stored back (measure on a controller no run continues with)."""
    law = controller.compiled_law()
    if law is None or law.family not in _laws.LAW_TAGS:
        return None
    law.load()
    la = (np.empty(0, dtype=_laws.LAW_TAGS[law.family]), *law.args)
    ref = ReferenceVector().fill(reference)
    tau, h, applied = np.zeros(n_inputs), np.zeros(n_inputs), np.zeros(n_inputs)
    # read-only views, as a block hands the law its measurement: the law kernels' cached argument types
    xs = _read_only(np.ascontiguousarray(states, dtype=float))
    ts = _read_only(np.ascontiguousarray(times, dtype=float))
    t0 = perf_counter()
    _laws.law_periods(ts, xs, la, ref, applied, tau, h)
    return (perf_counter() - t0) / max(xs.shape[0], 1)


_NO_FRICTION = np.zeros((0, 2))
_NO_LOG = np.zeros(0)


def _read_only(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.setflags(write=False)
    return v


def block_for(plant: Any, controller: Any, perturbation: Any) -> Block | None:
    """The compiled block of a run, or None when one of the conditions of the module docstring
    does not hold."""
    if perturbation is not None and not isinstance(perturbation, Perturbation):
        return None
    compiled_plant, law = plant.compiled_plant(), controller.compiled_law()
    if compiled_plant is None or law is None:
        return None
    kernel = KERNELS.get(compiled_plant.family)
    if kernel is None or law.family not in _laws.LAW_TAGS:
        return None
    return Block(compiled_plant, law, kernel, plant.n_inputs, perturbation)


__all__ = ["KERNELS", "Block", "block_for", "law_seconds"]
