"""The MuJoCo plants' robot-independent base.

:class:`MujocoPlant` owns the compiled model and data, disables auto-reset (a diverging run
raises :class:`SimulationDiverged` instead), steps a whole number of physics steps per control
period (else :class:`ControlPeriodError`), checks for NaN and explosions after every step, counts
MuJoCo warnings and reports per-link contact normal forces. A robot gives its actuators,
``observe`` and the ``geom_to_link`` map: the MuJoCo snake is
:mod:`snake_mj.robots.snake.plant.mujoco` (on flat ground
:mod:`snake_mj.robots.snake.plant.mujoco_planar`, in the channel
:mod:`snake_mj.robots.snake.plant.mujoco_channel`).

The per-step Python around ``mj_step`` is kept lean, because at n = 10 it costs more than the
physics: index arrays and constants are precomputed, the divergence check runs on qpos/qvel
bounds and builds the book state only when a bound nears its limit, and warnings are counted
when ``health`` is asked rather than every step. Everything that feeds ``mj_step`` is the same
floating-point operations in the same order as the direct formulation (checked bit for bit over
3000 steps, planar and channel, with several options).
"""

from __future__ import annotations

import ctypes
import functools
import glob
import os

import mujoco
import numpy as np

from snake_mj.errors import ControlPeriodError, SimulationDiverged
from snake_mj.plant.base import Health, Plant


def whole_multiple(control_dt: float, physics_dt: float) -> int:
    """Physics steps per control period; raise :class:`ControlPeriodError` if not whole."""
    if not (physics_dt > 0) or not (control_dt > 0):
        raise ControlPeriodError(control_dt, physics_dt)
    k = round(control_dt / physics_dt)
    if k < 1 or abs(k * physics_dt - control_dt) > 1e-9 * control_dt:
        raise ControlPeriodError(control_dt, physics_dt)
    return int(k)


@functools.cache
def mj_step_address() -> int | None:
    """The address of MuJoCo's C function ``mj_step(const mjModel*, mjData*)``, which compiled code
    calls through :func:`snake_mj.plant._mjdata.call_pp` with the addresses ``model._address``,
    ``data._address`` (the library the bindings loaded, opened again by its path: the same copy, so
    the same ``mj_step``); None when the wheel's library is not found, and the plants then step
    through the bindings."""
    folder = os.path.dirname(mujoco.__file__)
    names = sorted(name for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll")
                   for name in glob.glob(os.path.join(folder, pattern)))
    if not names:
        return None
    try:
        lib = ctypes.CDLL(names[0])
    except OSError:
        return None
    return int(ctypes.cast(lib.mj_step, ctypes.c_void_p).value)


def index_or_slice(idx: np.ndarray) -> np.ndarray | slice:
    """``idx`` as a slice when it is a contiguous increasing range (cheaper to index with)."""
    idx = np.asarray(idx, dtype=int)
    if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        return slice(int(idx[0]), int(idx[0]) + idx.size)
    return idx


class MujocoPlant(Plant):
    """Robot-independent MuJoCo plant: compiled model, stepping, divergence check, warnings.

    A subclass sets ``kind``, ``n``, implements ``reset`` and ``observe`` and fills
    ``geom_to_link`` (geom id → link index, −1 for other geoms) for :meth:`contact_normals`.
    It may override :meth:`_before_step` (per-step model updates), :meth:`_controls` (actuator
    controls of an input that is not the actuators' own, e.g. the WMR's (v, ω) → wheel speeds),
    :meth:`_after_step` (bookkeeping of the new state) and :meth:`_state_bounded` (a cheap
    sufficient test that the state cannot fail :meth:`_check`).

    Args:
        model: the compiled model (auto-reset is disabled on it).
        control_dt: control period (s), a whole multiple of the model's timestep.
        torque_limit: actuator limit (N m).
        actuators: actuator ids, in the order of the torque vector.
    """

    engine = "mujoco"

    def __init__(self, model: mujoco.MjModel, control_dt: float, torque_limit: float, actuators: np.ndarray) -> None:
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        self.model = model
        self.data = mujoco.MjData(model)
        self.control_dt = float(control_dt)
        self.n_sub = whole_multiple(self.control_dt, model.opt.timestep)
        self.torque_limit = torque_limit
        self.act = np.asarray(actuators, dtype=int)
        self._ctrl = index_or_slice(self.act)
        self.geom_to_link = np.full(model.ngeom, -1)
        self.time = 0.0
        self._warn0 = 0
        self._warn_number = self.data.warning.number  # a view into the data: it follows every step

    def physics_dt(self) -> float:
        return float(self.model.opt.timestep)

    # ----------------------------------------------------------------- stepping
    def _before_step(self) -> None:
        """Per-control-step model updates before the physics steps (none here)."""

    def _advance_physics(self) -> None:
        """The physics steps of one control period, each after :meth:`_before_physics_step`."""
        m, d = self.model, self.data
        before = self._before_physics_step
        for k in range(self.n_sub):
            before(k)
            mujoco.mj_step(m, d)

    def _before_physics_step(self, k: int) -> None:
        """Model or data updates before physics step ``k`` of a control period (none here); the
        inputs of that step are then final (what the bench's physics floor replays)."""

    def _controls(self, tau: np.ndarray):
        """The actuator controls of the saturated input (default: the input itself)."""
        return tau

    def _after_step(self) -> None:
        """Per-control-step bookkeeping after the physics steps, before the check (none here)."""

    def _state_bounded(self) -> bool:
        """True when the state certainly passes the divergence check (default: never known)."""
        return False

    def _full_check(self) -> None:
        """NaN/Inf in qpos/qvel, then the book-state check :meth:`_check`."""
        d = self.data
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            bad = "qpos" if not np.all(np.isfinite(d.qpos)) else "qvel"
            raise SimulationDiverged(self.time, f"MuJoCo {bad}", "NaN/Inf")
        self._check(self.observe().to_vector())

    def step(self, tau: np.ndarray) -> np.ndarray:
        tau = self.saturate(tau)
        self._before_step()
        self.data.ctrl[self._ctrl] = self._controls(tau)
        self._advance_physics()
        self.time += self.control_dt
        self._after_step()
        if not self._state_bounded():
            self._full_check()
        return tau

    # ----------------------------------------------------------------- health
    def _warning_count(self) -> int:
        # the live view of the warning counters, summed as Python ints (exact, and cheaper than a numpy sum)
        return sum(self._warn_number.tolist())

    def _new_warnings(self) -> int:
        """MuJoCo warnings since the previous call (or the reset)."""
        w = self._warning_count()
        new, self._warn0 = w - self._warn0, w
        return new

    def _nan(self) -> bool:
        d = self.data
        return not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all())

    def contact_normals(self) -> np.ndarray:
        """Normal force (N) on each link from its contacts (``geom_to_link``) at the last step."""
        d = self.data
        if d.ncon == 0:
            return np.zeros(self.n)
        con = d.contact
        l1 = self.geom_to_link[con.geom1]
        link = np.where(l1 >= 0, l1, self.geom_to_link[con.geom2])
        adr = con.efc_address
        ok = (link >= 0) & (adr >= 0)
        # bincount adds in contact order from 0, as np.add.at did
        return np.bincount(link[ok], weights=d.efc_force[adr[ok]], minlength=self.n)

    def health(self) -> Health:
        return Health(warnings=self._new_warnings(), nan=self._nan())


__all__ = ["MujocoPlant", "index_or_slice", "mj_step_address", "whole_multiple"]
