"""The MuJoCo plants, and the registry of every plant class by robot kind and engine.

Shape (see :mod:`snake_mj.plant_base` for the interface and the analytic plants):

- :class:`MujocoPlant`: robot-independent MuJoCo base. Owns the compiled model and data,
  disables auto-reset (a diverging run raises :class:`SimulationDiverged` instead), steps a
  whole number of physics steps per control period (else :class:`ControlPeriodError`), checks
  for NaN and explosions after every step, counts MuJoCo warnings and reports per-link contact
  normal forces. A robot gives its actuators, ``observe`` and the ``geom_to_link`` map.
- :class:`SnakeMujocoPlant`: a chain of n links on a planar root (``root_x``, ``root_y``,
  ``root_yaw``, joints φ_i, motors) in book coordinates through :class:`ChainPose`:
  ``reset`` writes θ, p, θ̇, ṗ exactly (head-link CM from the chain kinematics, φ = Dθ);
  ``observe`` returns copies, with p and ṗ from the head link and the exact chain kinematics,
  which equal ``mj_subtreeVel``'s subtree CM velocity (a test checks both) without the
  staleness of ``data.subtree_linvel`` after ``mj_step``.
- :class:`MujocoPlanarPlant` (flat ground, a :class:`GroundFrictionPlant`): every link rests at
  its own height on the floor after ``reset`` (no drop); ``set_ground_friction`` sets the ground
  pair friction μ = κ c(t); ``health`` reports Σ normal force / (n m g), links without contact,
  the highest link above its resting height, new MuJoCo warnings and NaN.
- :class:`MujocoChannelPlant` (between two walls, no ground friction): before every step each
  link-wall pair's coefficient follows the slip direction of its contact point (wall laws
  ``book`` and ``ratchet`` of :meth:`ChannelModel.wall_friction`) and, with ``hertz_schedule``,
  its stiffness the Hertz law at its penetration.

``PLANTS[(robot_kind, engine)]`` is the class to build for a scenario.

The per-step Python around ``mj_step`` is kept lean. Measured (CPU time per control step of a
PD gait at n = 10, set_ground_friction + observe + step, against a bare replay of the same
torques and pair coefficients with ``mj_step``): planar 470 µs before against 44 µs bare, now
125 µs; channel 830 µs against 30 µs, now 225 µs. The old cost was mostly a Python loop over
``data.warning`` every step (about 140 µs) and building the book state two or three times per
step. Now pair coefficients are written with one array assignment (planar: only when they
change), index arrays and constants are precomputed, the divergence check runs on qpos/qvel
bounds and builds the book state only when a bound nears its limit, and warnings are counted
when ``health`` is asked. The numbers are unchanged: everything that feeds ``mj_step`` is the
same floating-point operations in the same order as before (checked bit for bit against the
previous plants over 3000 steps, planar and channel, with several options).
"""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.optimize import brentq

from snake_mj import contact_fit
from snake_mj.analytic import ChannelModel
from snake_mj.analytic.chain import ChainModel
from snake_mj._jit import (chain_read, chain_read_checked, clip_write, link_normals, planar_health,
                           weighted_bound)
from snake_mj.errors import ControlPeriodError, SimulationDiverged
from snake_mj.mjcf_builder import ChannelMJCF, PlanarMJCF, build_channel, build_planar, compile_model
from snake_mj.params import GRAVITY, ChannelParams, RobotParams, channel_robot
from snake_mj.plant_base import (
    MAX_RATE,
    MAX_SPEED,
    AnalyticChannelPlant,
    AnalyticPlanarPlant,
    GroundFrictionPlant,
    Health,
    Plant,
)
from snake_mj.state import BookState


def whole_multiple(control_dt: float, physics_dt: float) -> int:
    """Physics steps per control period; raise :class:`ControlPeriodError` if not whole."""
    if not (physics_dt > 0) or not (control_dt > 0):
        raise ControlPeriodError(control_dt, physics_dt)
    k = round(control_dt / physics_dt)
    if k < 1 or abs(k * physics_dt - control_dt) > 1e-9 * control_dt:
        raise ControlPeriodError(control_dt, physics_dt)
    return int(k)


def _index_or_slice(idx: np.ndarray) -> np.ndarray | slice:
    """``idx`` as a slice when it is a contiguous increasing range (cheaper to index with)."""
    idx = np.asarray(idx, dtype=int)
    if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        return slice(int(idx[0]), int(idx[0]) + idx.size)
    return idx


class ChainPose:
    """qpos/qvel addresses of one snake's planar joints (optionally under a name prefix) and the
    maps between the book state and the MuJoCo state: head-link CM from the chain kinematics,
    yaw θ_n, φ = Dθ. Used by the plants and, for kinematic posing, by :mod:`snake_mj.render`."""

    def __init__(self, model, robot: RobotParams, prefix: str = "") -> None:
        jid = lambda name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, prefix + name)  # noqa: E731
        q = lambda name: int(model.jnt_qposadr[jid(name)])  # noqa: E731
        v = lambda name: int(model.jnt_dofadr[jid(name)])  # noqa: E731
        joints = [f"joint_{i}" for i in range(1, robot.n)]  # joint i = φ_i, book order
        self.q_x, self.q_y, self.q_yaw = q("root_x"), q("root_y"), q("root_yaw")
        self.v_x, self.v_y, self.v_yaw = v("root_x"), v("root_y"), v("root_yaw")
        self.q_phi = np.array([q(j) for j in joints])
        self.v_phi = np.array([v(j) for j in joints])
        self.chain = ChainModel(robot)
        n = robot.n
        # read() gathers from [qpos, qvel, −0.0] rows [−0.0, φ_{n−1} … φ_1, θ_n, x_h, y_h] and their rates
        nq, nv = model.nq, model.nv
        row = lambda adr, yaw, phi, x, y: [adr, *phi[::-1], yaw, x, y]  # noqa: E731
        self._read_idx = np.array([row(nq + nv, self.q_yaw, self.q_phi, self.q_x, self.q_y),
                                   row(nq + nv, nq + self.v_yaw, nq + self.v_phi, nq + self.v_x, nq + self.v_y)])
        self._neg_zero = np.array([-0.0])  # the exact additive identity: the running sums start at φ_{n−1}
        self._lNt = self.chain.l * self.chain.ops.Nt[-1]  # l Nᵀ row of the head, as in cm_from_head
        self._read_adr = np.concatenate([self.q_phi, self.v_phi, [self.q_x, self.q_y, self.q_yaw],
                                         [self.v_x, self.v_y, self.v_yaw]]).astype(np.int64)
        self._n = n

    def write(self, qpos: np.ndarray, s: BookState, qvel: np.ndarray | None = None) -> None:
        """Write the planar pose (and, given ``qvel``, the rates) of book state ``s``."""
        X, Y = self.chain.link_positions(s.theta, s.p)
        qpos[self.q_x], qpos[self.q_y], qpos[self.q_yaw] = X[-1], Y[-1], s.theta[-1]
        qpos[self.q_phi] = -np.diff(s.theta)
        if qvel is not None:
            Xd, Yd = self.chain.link_velocities(s.theta, s.theta_dot, s.p_dot)
            qvel[self.v_x], qvel[self.v_y], qvel[self.v_yaw] = Xd[-1], Yd[-1], s.theta_dot[-1]
            qvel[self.v_phi] = -np.diff(s.theta_dot)

    def read(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The book state (θ, p, θ̇, ṗ) as new arrays: inverse of :meth:`write`.

        θ_i = θ_n + Σ_{j ≥ i} φ_j (summed from the head) and ``ChainModel.cm_from_head``, in the
        same floating-point operations and order (bit-identical to them; a test checks it).
        """
        return self._read(qpos, qvel)[:4]

    def read_compiled(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """The flat book state (θ, p, θ̇, ṗ) by a compiled kernel (``kernels = "numba"``): the
        quantities of :meth:`read`, summed in another order (agreement to rounding, ~1e-16)."""
        return chain_read(qpos, qvel, self._read_adr, self._lNt)

    def _read(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, ...]:
        """:meth:`read` and the (cos θ, sin θ) it computed."""
        n = self._n
        g = np.concatenate((qpos, qvel, self._neg_zero))[self._read_idx]
        acc = np.add.accumulate(g[:, :n], axis=1)  # [−0.0, φ_{n−1}, φ_{n−1} + φ_{n−2}, …]
        acc[:, 0] = 0.0  # θ_n = θ_n + 0.0
        tt = acc[:, ::-1] + g[:, n : n + 1]
        theta, theta_dot = tt[0], tt[1]
        c, s = np.cos(theta), np.sin(theta)
        dot = self._lNt.dot  # the same BLAS ddot as ``@``, with less call overhead
        (x, y), (vx, vy) = g[:, n + 1 :].tolist()
        p = np.array([x + dot(c), y + dot(s)])
        p_dot = np.array([vx - dot(s * theta_dot), vy + dot(c * theta_dot)])
        return theta, p, theta_dot, p_dot, c, s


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
        self._ctrl = _index_or_slice(self.act)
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
        # the live view of the warning counters, summed as Python ints (exact; 4.7 → 0.6 µs)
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
        if getattr(self, "kernels", "numpy") == "numba":  # the same sums, one compiled call (10 µs less)
            return link_normals(con.geom1, con.geom2, con.efc_address, d.efc_force, self.geom_to_link, self.n)
        l1 = self.geom_to_link[con.geom1]
        link = np.where(l1 >= 0, l1, self.geom_to_link[con.geom2])
        adr = con.efc_address
        ok = (link >= 0) & (adr >= 0)
        # bincount adds in contact order from 0, as np.add.at did
        return np.bincount(link[ok], weights=d.efc_force[adr[ok]], minlength=self.n)

    def health(self) -> Health:
        return Health(warnings=self._new_warnings(), nan=self._nan())


class SnakeMujocoPlant(MujocoPlant):
    """A MuJoCo snake (links ``link_i``, joints as in :class:`ChainPose`, motors ``motor_i``,
    contact geoms ``<contact_geom>_i``) in book coordinates.

    Args:
        robot: robot parameters.
        model: the compiled model.
        control_dt: control period (s).
        contact_geom: name prefix of each link's contact geom.
    """

    kernels = "numpy"
    """``"numba"``: observe() through the compiled :meth:`ChainPose.read_compiled`."""

    def __init__(self, robot: RobotParams, model: mujoco.MjModel, control_dt: float, contact_geom: str) -> None:
        name2id = lambda typ, name: mujoco.mj_name2id(model, typ, name)  # noqa: E731
        n = robot.n
        act = [name2id(mujoco.mjtObj.mjOBJ_ACTUATOR, f"motor_{i}") for i in range(1, n)]
        super().__init__(model, control_dt, robot.torque_limit, act)
        self.robot = robot
        self.n = n
        self.pose = p = ChainPose(model, robot)
        self.chain = p.chain
        self.q_x, self.q_y, self.q_yaw, self.q_phi = p.q_x, p.q_y, p.q_yaw, p.q_phi
        self.v_x, self.v_y, self.v_yaw, self.v_phi = p.v_x, p.v_y, p.v_yaw, p.v_phi
        links = range(1, n + 1)
        self.body = np.array([name2id(mujoco.mjtObj.mjOBJ_BODY, f"link_{i}") for i in links])
        self.contact_geom = np.array([name2id(mujoco.mjtObj.mjOBJ_GEOM, f"{contact_geom}_{i}") for i in links])
        self.geom_to_link[self.contact_geom] = np.arange(n)
        # Divergence bounds on |qvel| (θ̇_i = θ̇_n + Σ_{k ≥ i} φ̇_k): |θ̇_i| ≤ Σ|qvel|, and with
        # ṗ = head velocity ∓ l Nᵀ_n (sin/cos θ ∘ θ̇),
        # |ṗ_x| + |ṗ_y| ≤ Σ|qvel| + 2 Σ_i |l N_ni| |θ̇_i|
        #               ≤ Σ|qvel| + 2 (‖l N_n‖₁ |θ̇_n| + Σ_k |φ̇_k| Σ_{i ≤ k} |l N_ni|).
        # One weight vector bounds both over their limits; no weight is zero, so the bound is NaN
        # or Inf whenever a qvel is.
        rate = np.ones(model.nv)
        speed = np.ones(model.nv)
        cum = np.cumsum(np.abs(p._lNt))
        speed[p.v_yaw] += 2.0 * cum[-1]
        speed[p.v_phi] += 2.0 * cum[:-1]
        self._bound_w = np.maximum(rate / MAX_RATE, speed / MAX_SPEED)
        # kernels = "numba": the data's arrays, looked up once (MjData's buffers never move), and the
        # book state read by step() after the physics (observe() hands it out)
        d = self.data
        self._qpos, self._qvel, self._ctrl_buf = d.qpos, d.qvel, d.ctrl
        self._tau_shape = (n - 1,)
        self._nx = 2 * n + 4
        self._slices = BookState.slices(n)
        self._x_obs: np.ndarray | None = None

    def step(self, tau: np.ndarray) -> np.ndarray:
        """:meth:`MujocoPlant.step`; with ``kernels = "numba"`` the saturation and actuator write are
        one compiled call, and the divergence check after the physics steps reads the book state
        exactly (:func:`snake_mj._jit.chain_read_checked`, the test of :meth:`_check` on every step
        instead of the qpos/qvel bound) and keeps it for :meth:`observe`: two compiled calls around
        ``mj_step`` instead of five Python-level ones (measured 12 µs less per control step)."""
        if self.kernels != "numba":
            return super().step(tau)
        tau = np.asarray(tau, dtype=float)
        if tau.shape != self._tau_shape:
            raise ValueError(f"tau must have shape {self._tau_shape}, got {tau.shape}")
        applied = np.empty(self._tau_shape[0])
        clip_write(tau, self.torque_limit, self._ctrl_buf, self.act, applied)  # = saturate, then ctrl[act] = τ
        tau = applied
        self._before_step()
        d = self.data
        self._advance_physics()
        self.time += self.control_dt
        pose = self.pose
        x = np.empty(self._nx)  # compiled calls write into arrays allocated here (boxing one costs ~1 µs)
        code, _ = chain_read_checked(self._qpos, self._qvel, pose._read_adr, pose._lNt, MAX_RATE, MAX_SPEED, x)
        x.setflags(write=False)  # handed out as views
        self._x_obs = x
        if code:  # raise exactly as _full_check does
            if code < 0:
                bad = "qpos" if not np.all(np.isfinite(d.qpos)) else "qvel"
                raise SimulationDiverged(self.time, f"MuJoCo {bad}", "NaN/Inf")
            self._check(x)
        return tau

    def _state_bounded(self) -> bool:
        """Both divergence bounds under half their limit and Σ|qpos| finite (so are θ and p): then
        :meth:`_check` cannot raise and the book state is not built. Otherwise (about 2 % of the
        steps of a PD gait from rest, measured) the full check runs and raises exactly as before."""
        d = self.data
        return weighted_bound(d.qpos, d.qvel, self._bound_w)  # compiled: one call instead of four

    # ----------------------------------------------------------------- state I/O
    def _write(self, state: BookState, z: np.ndarray | float | None = None) -> None:
        """Set the MuJoCo state from a book state; ``z`` are the links' height offsets (planar)."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        self.pose.write(d.qpos, state, d.qvel)
        self._write_heights(d.qpos, z)
        mujoco.mj_forward(m, d)
        self._x_obs = None  # observe() reads the new state

    def _write_heights(self, qpos: np.ndarray, z: np.ndarray | float | None) -> None:
        """Write the vertical pose (none: the snake has no vertical joints)."""

    def reset(self, state: BookState) -> None:
        if state.n != self.n:
            raise ValueError(f"state has n = {state.n} links, plant has {self.n}")
        self._write(state)
        self.time = 0.0
        self._warn0 = self._warning_count()

    def observe(self) -> BookState:
        """The book state. With ``kernels = "numba"`` it is the state read at the end of the last
        :meth:`step` (or after :meth:`reset`): code that writes ``data.qpos``/``qvel`` itself
        and wants to observe without stepping calls :meth:`reset` or sets ``_x_obs = None``."""
        if self.kernels == "numba":
            x = self._x_obs
            if x is None:
                d = self.data
                x = self._x_obs = self.pose.read_compiled(d.qpos, d.qvel)
                x.setflags(write=False)  # handed out as views
            a, b, c, e = self._slices
            return BookState.trusted(x[a], x[b], x[c], x[e])
        d = self.data
        return BookState.trusted(*self.pose.read(d.qpos, d.qvel))


class MujocoPlanarPlant(SnakeMujocoPlant, GroundFrictionPlant):
    """The MuJoCo planar snake on flat ground with anisotropic Coulomb ground friction.

    Args:
        robot: robot parameters (Table 2.1 by default).
        control_dt: control period (s), a whole multiple of the physics step.
        planar: planar MJCF options (contact geometry, softness, solver).
        kappa: Coulomb coefficient per unit viscous coefficient (s/m), μ = κ c.
        kernels: ``"numba"`` reads the book state through a compiled kernel, ``"numpy"`` (the
            reference) through numpy.
    """

    kind = "planar"
    coulomb = True

    def __init__(
        self,
        robot: RobotParams | None = None,
        control_dt: float = 1e-3,
        planar: PlanarMJCF | None = None,
        kappa: float = 0.2,
        kernels: str = "numpy",
    ) -> None:
        self.kernels = kernels
        robot = robot or RobotParams()
        self.opts = planar or PlanarMJCF()
        self.kappa = float(kappa)
        m = compile_model(build_planar(robot, self.opts))
        super().__init__(robot, m, control_dt, "contact")
        n = self.n
        jid = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)  # noqa: E731
        self.q_z = m.jnt_qposadr[jid("root_z")]
        self.v_z = m.jnt_dofadr[jid("root_z")]
        lifts = [jid(f"lift_{i}") for i in range(1, n)] if self.opts.vertical == "per_link" else []
        self.q_lift = np.array([m.jnt_qposadr[j] for j in lifts], int)
        self.v_lift = np.array([m.jnt_dofadr[j] for j in lifts], int)
        self.pairs = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PAIR, f"ground_{i}") for i in range(1, n + 1)])
        # every ground pair gets the same (μ_t, μ_n): write them as one block when it is one
        self._pair_rows = _index_or_slice(np.sort(self.pairs))
        self._pair_friction = m.pair_friction
        # the (μ_t, μ_n) columns of the pair block as views when the pairs are one block (they are in
        # the built models): two fills instead of a tuple assignment (2.1 → 0.6 µs per change)
        rows = self._pair_rows
        self._mu_cols = (m.pair_friction[rows, 0], m.pair_friction[rows, 1]) if isinstance(rows, slice) else None
        self._last_fric: tuple[float, float] | None = None
        self._q_z = int(self.q_z)
        self.z_rest = self._rest_height()

    def _write_heights(self, qpos: np.ndarray, z: np.ndarray | float | None) -> None:
        z = np.broadcast_to(np.asarray(self.z_rest if z is None else z, dtype=float), (self.n,))
        qpos[self.q_z] = z[-1]
        if self.q_lift.size:
            qpos[self.q_lift] = z[:-1] - z[1:]  # lift_i: link i relative to link i+1

    def _rest_height(self) -> np.ndarray:
        """Per-link height offsets (m, from the touching height) at which each link rests.

        Every link carries its own weight on its own z slide. The resting penetration (about
        0.17 mm) differs slightly between links because MuJoCo's regularizer uses each body's
        ``body_invweight0``; it is found by a root search on the vertical accelerations.
        """
        from scipy.optimize import root

        state = BookState.straight(self.n)
        per_link = self.q_lift.size > 0
        vdofs = np.concatenate([self.v_lift, [self.v_z]]) if per_link else np.array([self.v_z])

        def zacc_scalar(z: float) -> float:
            self._write(state, z)
            return float(self.data.qacc[self.v_z])

        z0 = brentq(zacc_scalar, -5e-3, 1e-6, xtol=1e-13, rtol=1e-13)
        if not per_link:
            return np.full(self.n, z0)

        def resid(z: np.ndarray) -> np.ndarray:
            self._write(state, z)
            return self.data.qacc[vdofs]

        sol = root(resid, np.full(self.n, z0), method="hybr", options={"xtol": 1e-13})
        if not sol.success or np.max(np.abs(resid(sol.x))) > 1e-6:
            raise RuntimeError(f"resting height search failed: {sol.message}")
        return sol.x

    def set_ground_friction(self, ct: float, cn: float) -> None:
        mu = (self.kappa * ct, self.kappa * cn)
        if mu != self._last_fric:
            cols = self._mu_cols
            if cols is None:
                self._pair_friction[self._pair_rows, :2] = mu
            else:
                cols[0].fill(mu[0])
                cols[1].fill(mu[1])
            self._last_fric = mu

    @property
    def ground_mu(self) -> tuple[float, float]:
        """The current ground pair friction (μ_t, μ_n)."""
        f = self.model.pair_friction[self.pairs[0]]
        return float(f[0]), float(f[1])

    def link_heights(self) -> np.ndarray:
        """Height offset of each link CM (tail → head) from the touching height."""
        d = self.data
        if self.q_lift.size == 0:
            return np.full(self.n, d.qpos[self.q_z])
        lifts = d.qpos[self.q_lift]  # lift_i of link i relative to link i+1
        return d.qpos[self.q_z] + np.concatenate([np.cumsum(lifts[::-1])[::-1], [0.0]])

    def health(self) -> Health:
        w = self.robot.mass * GRAVITY
        d = self.data
        if self.kernels == "numba" and d.ncon:  # normals, lift and NaN test in one compiled call (86 → 12 µs a call)
            normals = np.empty(self.n)
            con = d.contact
            without, lift, nan = planar_health(con.geom, con.efc_address, d.efc_force, self.geom_to_link, self._qpos,
                                               self._qvel, self._q_z, self.q_lift, self.z_rest, normals)
            return Health(normal_force_ratio=float(normals.sum() / (self.n * w)), links_without_contact=without,
                          max_lift_m=lift, warnings=self._new_warnings(), nan=nan)
        normals = self.contact_normals()
        return Health(
            normal_force_ratio=float(normals.sum() / (self.n * w)),
            links_without_contact=int((normals <= 0.0).sum()),
            max_lift_m=float((self.link_heights() - self.z_rest).max()),
            warnings=self._new_warnings(),
            nan=self._nan(),
        )


class MujocoChannelPlant(SnakeMujocoPlant):
    """The MuJoCo snake of ellipsoid links between two walls (book ch. 6); no ground friction.

    MuJoCo computes the wall normal forces (soft contacts whose stiffness follows the Hertz law,
    :mod:`snake_mj.contact_fit`). What acts along the wall depends on ``channel_mjcf.wall_friction``:

    - ``"applied"`` (default): the wall pairs are frictionless, and before every physics step each
      link gets the configured wall law (:meth:`ChannelModel.wall_friction`: ``book``, ``ratchet``
      or ``coulomb``) as an external force along +Y at its extreme point, with the moment of that
      force about the link CM. Its magnitude uses MuJoCo's own normal force of the link's wall
      contact at the previous physics step and the slip of the material point at the extreme point
      now, ``v_c = Ẏ_i + θ̇_i (x_c − X_i)``. So MuJoCo realizes the book's active law (a forward push
      at zero slip), which no friction cone can.
    - ``"native"``: MuJoCo's friction cone, its coefficient set from the slip direction before
      every physics step, ``μ (1 − tanh(k v_c))`` (the physical skin: it only resists slip).

    The damping of the link form (``channel.damping = "link"``, −μ_τ θ̇_i on each link) is an
    applied body torque every physics step; the joint form is MuJoCo's joint damping (in the MJCF).

    Args:
        robot: robot parameters (Table 6.1 by default).
        control_dt: control period (s), a whole multiple of the physics step.
        channel: channel parameters (Table 6.1).
        channel_mjcf: channel MJCF options (by default the Hertz wall fit, the per-step
            stiffness schedule and the applied wall law).
    """

    kind = "channel"

    def __init__(
        self,
        robot: RobotParams | None = None,
        control_dt: float = 1e-3,
        channel: ChannelParams | None = None,
        channel_mjcf: ChannelMJCF | None = None,
        kernels: str = "numpy",
    ) -> None:
        self.kernels = kernels
        self.channel = c = channel or ChannelParams()
        robot = robot or channel_robot()
        self.opts = channel_mjcf or ChannelMJCF()
        m = compile_model(build_channel(robot, c, self.opts))
        super().__init__(robot, m, control_dt, "ellipse")
        n = self.n
        self.analytic = ChannelModel(self.robot, c)
        pair = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PAIR, name)  # noqa: E731
        self.pairs_l = np.array([pair(f"wall_left_{i}") for i in range(1, n + 1)])
        self.pairs_r = np.array([pair(f"wall_right_{i}") for i in range(1, n + 1)])
        self._pairs = np.array([self.pairs_l, self.pairs_r])  # 2 × n: left wall row, right wall row
        self._pair_inv = np.maximum(m.body_invweight0[m.geom_bodyid[m.pair_geom1], 0],
                                    m.body_invweight0[m.geom_bodyid[m.pair_geom2], 0])
        self._inv = self._pair_inv[self._pairs]
        if self.opts.hertz_schedule:
            d = contact_fit.SCHEDULE_IMPEDANCE
            m.pair_solimp[:, 0] = m.pair_solimp[:, 1] = d
        self._applied = self.opts.wall_friction == "applied"
        # native cone: Coulomb with a slip-direction coefficient for the laws that have one
        self._slip_mu = not self._applied and c.wall_law in ("book", "ratchet")
        self._link_damping = c.damping == "link"
        self._pair_friction, self._pair_solref = m.pair_friction, m.pair_solref
        an = self.analytic
        self._Nt, self._l, self._aa, self._bb = an.ops.Nt, an.l, c.a * c.a, c.b * c.b
        self._sides = np.array([[-1.0], [1.0]])  # X ∓ w = X + (∓1) w exactly
        self._neg_inv = -self._inv  # P (1 − d)(−Â)/x = −(P (1 − d) Â / x) exactly (IEEE is sign-symmetric)
        # wall side of each geom (0 left, 1 right, −1 neither), for the normal forces of the contacts
        self._geom_side = np.full(m.ngeom, -1)
        for side, name in enumerate(("wall_left", "wall_right")):
            self._geom_side[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)] = side
        self._xfrc = self.data.xfrc_applied
        self._acts_per_physics_step = self._applied or self._link_damping or self.opts.hertz_schedule or self._slip_mu
        if kernels == "numba":  # the same work as one compiled call (snake_mj._channel_kernel)
            from snake_mj._channel_kernel import wall_parameters

            self._wall_prm = wall_parameters(
                half_length=an.l, a=c.a, b=c.b, width=c.width, r_rub=c.r_rub, k_con=c.k_con, hertz_c=an.hertz_c,
                mu_fric=c.mu_fric, k_fric=c.k_fric, eps_slip=c.eps_slip, mu_tau=c.mu_tau, wall_law=c.wall_law,
                link_damping=self._link_damping, applied=self._applied, schedule=self.opts.hertz_schedule,
                slip_mu=self._slip_mu, schedule_floor=contact_fit.SCHEDULE_FLOOR_M,
                schedule_impedance=contact_fit.SCHEDULE_IMPEDANCE)
            from snake_mj._channel_kernel import pack

            self._wall_cst, self._wall_idx = pack(self._wall_prm, self.pose._lNt, self._neg_inv, self.pose._read_adr,
                                                  self.geom_to_link, self._geom_side, self.body, self._pairs)
            self._update_walls = self._compiled_walls()
        if not self._acts_per_physics_step:
            self._update_walls = lambda: None

    def reset(self, state: BookState) -> None:
        super().reset(state)
        if not (self._slip_mu or self._applied):
            self._pair_friction[self._pairs, :2] = self.channel.mu_fric  # constant: set once
        if self.opts.hertz_schedule:  # both columns once; per step only the stiffness changes
            g = self._wall_kinematics()[0]
            self._pair_solref[self._pairs.ravel()] = contact_fit.secant_solref(self.analytic, g.ravel(),
                                                                             self._inv.ravel())
        self._xfrc[:] = 0.0
        mujoco.mj_forward(self.model, self.data)  # the normal forces of the scheduled walls at t = 0
        self._update_walls()

    def _before_physics_step(self, k: int) -> None:
        if k:  # the control step's first update ran in _before_step
            self._update_walls()

    def _before_step(self) -> None:
        self._update_walls()

    def _wall_kinematics(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Gap g, slip velocity v (+Y) and moment arm x_c − X of each link's extreme point, 2 × n
        (left wall row, right wall row), and θ̇: ``ChannelModel.wall_contacts``' g_l, g_r, v_l, v_r
        in the same floating-point operations, without the forces (a test checks it)."""
        d = self.data
        theta, p, theta_dot, p_dot, c, s = self.pose._read(d.qpos, d.qvel)
        Nt, l = self._Nt, self._l
        X = -l * Nt.dot(c) + p[0]  # Nt.dot: the same BLAS gemv as ``Nt @``
        Yd = -l * Nt.dot(c * theta_dot) + p_dot[1]
        w = np.sqrt(self._bb * c * c + self._aa * s * s)
        ext = X + self._sides * w  # [x_l; x_r]
        g = ext.copy()
        g[1] = self.channel.width - ext[1]
        arm = ext - X
        v = Yd + theta_dot * arm
        return g, v, arm, theta_dot

    def wall_normals(self) -> np.ndarray:
        """MuJoCo's normal force (N, ≥ 0) of each link's contact with each wall at the last physics
        step, 2 × n (left wall row, right wall row)."""
        d = self.data
        out = np.zeros((2, self.n))
        if d.ncon == 0:
            return out
        con = d.contact
        l1 = self.geom_to_link[con.geom1]
        link = np.where(l1 >= 0, l1, self.geom_to_link[con.geom2])
        s1 = self._geom_side[con.geom1]
        side = np.where(s1 >= 0, s1, self._geom_side[con.geom2])
        adr = con.efc_address
        ok = (link >= 0) & (side >= 0) & (adr >= 0)
        np.add.at(out, (side[ok], link[ok]), d.efc_force[adr[ok]])
        return out

    def _scheduled_stiffness(self, g: np.ndarray) -> np.ndarray:
        """The stiffness column −k of :func:`contact_fit.secant_solref` at the gaps g, in its
        floating-point operations (its damping column is constant; a test checks both)."""
        r = self.channel.r_rub
        x = np.maximum(r - g, contact_fit.SCHEDULE_FLOOR_M)
        P = self.analytic.normal_force(r - x)
        return P * (1.0 - contact_fit.SCHEDULE_IMPEDANCE) * self._neg_inv / x

    def _update_walls(self) -> None:
        """Before every physics step: with ``hertz_schedule`` each pair's stiffness from its
        penetration (:mod:`snake_mj.contact_fit`); the wall law as applied forces and moments
        (``"applied"``) or each pair's friction coefficient from its contact point's slip direction
        (``"native"``, laws ``book`` and ``ratchet``); the link-form damping torque. The plant binds
        the compiled copy (``kernels = "numba"``) or this one when it is built."""
        g, v, arm, theta_dot = self._wall_kinematics()
        if self.opts.hertz_schedule:
            self._pair_solref[self._pairs, 0] = self._scheduled_stiffness(g)
        c = self.channel
        moment = -c.mu_tau * theta_dot if self._link_damping else 0.0
        if self._applied:
            C = self.analytic.wall_friction(self.wall_normals(), v)
            xf = self._xfrc
            xf[self.body, 1] = C[0] + C[1]
            xf[self.body, 5] = arm[0] * C[0] + arm[1] * C[1] + moment
        else:
            if self._link_damping:
                self._xfrc[self.body, 5] = moment
            if self._slip_mu:
                mu = c.mu_fric * (1.0 - np.tanh(c.k_fric * v))
                self._pair_friction[self._pairs, :2] = mu[..., None]

    def _compiled_walls(self):
        """:meth:`_update_walls` as one call of :func:`snake_mj._channel_kernel.update_walls`."""
        from snake_mj._channel_kernel import update_walls

        d = self.data
        qpos, qvel, xfrc, solref, friction = self._qpos, self._qvel, self._xfrc, self._pair_solref, self._pair_friction
        cst, idx = self._wall_cst, self._wall_idx
        no_geom, no_adr, no_force = np.zeros((0, 2), dtype=np.int32), np.zeros(0, dtype=np.int32), np.zeros(0)

        if self._applied:
            def walls() -> None:
                # the contacts and constraint forces are views of MuJoCo's arena for this step:
                # looked up every call (only the applied law needs the normal forces)
                con = d.contact
                update_walls(qpos, qvel, con.geom, con.efc_address, d.efc_force, xfrc, solref, friction, cst, idx)
        else:
            def walls() -> None:
                update_walls(qpos, qvel, no_geom, no_adr, no_force, xfrc, solref, friction, cst, idx)

        return walls

    def health(self) -> Health:
        normals = self.contact_normals()
        return Health(warnings=self._new_warnings(), nan=self._nan(),
                      extra={"wall_force_total_n": float(normals.sum())})


def book_state_error(a: BookState, b: BookState) -> float:
    """Largest absolute difference between two book states."""
    return float(np.max(np.abs(a.to_vector() - b.to_vector())))


PLANTS: dict[tuple[str, str], type[Plant]] = {
    ("planar", "analytic"): AnalyticPlanarPlant,
    ("channel", "analytic"): AnalyticChannelPlant,
    ("planar", "mujoco"): MujocoPlanarPlant,
    ("channel", "mujoco"): MujocoChannelPlant,
}
"""Plant class by (robot kind, engine)."""


__all__ = ["PLANTS", "ChainPose", "MujocoChannelPlant", "MujocoPlanarPlant", "MujocoPlant", "SnakeMujocoPlant",
           "book_state_error", "whole_multiple"]
