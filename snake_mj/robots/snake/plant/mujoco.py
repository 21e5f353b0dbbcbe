"""The MuJoCo plants' robot-independent base and the MuJoCo snake.

- :class:`MujocoPlant`: robot-independent MuJoCo base. Owns the compiled model and data,
  disables auto-reset (a diverging run raises :class:`SimulationDiverged` instead), steps a
  whole number of physics steps per control period (else :class:`ControlPeriodError`), checks
  for NaN and explosions after every step, counts MuJoCo warnings and reports per-link contact
  normal forces. A robot gives its actuators, ``observe`` and the ``geom_to_link`` map.
- :class:`SnakeMujocoPlant`: a chain of n links on a planar root (``root_x``, ``root_y``,
  ``root_yaw``, joints φ_i, motors) in book coordinates through :class:`ChainPose`:
  ``reset`` writes θ, p, θ̇, ṗ exactly (head-link CM from the chain kinematics, φ = Dθ);
  ``observe`` returns read-only arrays (copies on the numpy path, views of the state read after
  the step on the compiled one), with p and ṗ from the head link and the exact chain kinematics,
  which equal ``mj_subtreeVel``'s subtree CM velocity (a test checks both) without the
  staleness of ``data.subtree_linvel`` after ``mj_step``.

The snake on flat ground is :mod:`snake_mj.robots.snake.plant.mujoco_planar`, in the channel
:mod:`snake_mj.robots.snake.plant.mujoco_channel`.

The per-step Python around ``mj_step`` is kept lean, because at n = 10 it costs more than the
physics: index arrays and constants are precomputed, the divergence check runs on qpos/qvel
bounds and builds the book state only when a bound nears its limit, and warnings are counted
when ``health`` is asked rather than every step. Everything that feeds ``mj_step`` is the same
floating-point operations in the same order as the direct formulation (checked bit for bit over
3000 steps, planar and channel, with several options).
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from snake_mj.analytic.chain import ChainModel
from snake_mj.backend import DEFAULT_KERNELS, choose
from snake_mj.errors import SimulationDiverged
from snake_mj.params import RobotParams
from snake_mj.plant.base import MAX_RATE, MAX_SPEED, CompiledPlant, Health
from snake_mj.plant.mujoco import MujocoPlant, mj_step_address
from snake_mj.robots.snake.plant._kernels import (
    chain_read,
    chain_read_checked,
    clip_write,
    link_normals,
    weighted_bound,
)
from snake_mj.state import BookState, state_length


class ChainPose:
    """qpos/qvel addresses of one snake's planar joints (optionally under a name prefix) and the
    maps between the book state and the MuJoCo state: head-link CM from the chain kinematics,
    yaw θ_n, φ = Dθ. Used by the plants and, for kinematic posing, by :mod:`snake_mj.outputs.render`."""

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


class SnakeMujocoPlant(MujocoPlant):
    """A MuJoCo snake (links ``link_i``, joints as in :class:`ChainPose`, motors ``motor_i``,
    contact geoms ``<contact_geom>_i``) in book coordinates.

    Args:
        robot: robot parameters.
        model: the compiled model.
        control_dt: control period (s).
        contact_geom: name prefix of each link's contact geom.
        kernels: ``"numba"``: step() and observe() through the compiled kernels (the state read of
            :meth:`ChainPose.read_compiled`, the saturation and the check); ``"numpy"``: the
            reference path.
    """

    def __init__(self, robot: RobotParams, model: mujoco.MjModel, control_dt: float, contact_geom: str,
                 kernels: str = DEFAULT_KERNELS) -> None:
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
        self._nx = state_length(n)
        self._slices = BookState.slices(n)
        self._x_obs: np.ndarray | None = None
        # the strategies of step(), observe() and contact_normals(), chosen once
        self.kernels = kernels
        self._step, self._observe, self._contact_normals = choose(
            kernels, lambda: (self._step_compiled, self._observe_compiled, self._contact_normals_compiled),
            lambda: (super(SnakeMujocoPlant, self).step, self._observe_reference,
                     super(SnakeMujocoPlant, self).contact_normals))

    def contact_normals(self) -> np.ndarray:
        """:meth:`MujocoPlant.contact_normals`; with ``kernels = "numba"`` the same sums in one
        compiled call."""
        return self._contact_normals()

    def _contact_normals_compiled(self) -> np.ndarray:
        d = self.data
        if d.ncon == 0:
            return np.zeros(self.n)
        con = d.contact
        return link_normals(con.geom1, con.geom2, con.efc_address, d.efc_force, self.geom_to_link, self.n)

    def step(self, tau: np.ndarray) -> np.ndarray:
        """:meth:`MujocoPlant.step`; with ``kernels = "numba"`` the saturation and actuator write are
        one compiled call, and the divergence check after the physics steps reads the book state
        exactly (:func:`snake_mj.robots.snake.plant._kernels.chain_read_checked`, the test of :meth:`_check` on
        every step instead of the qpos/qvel bound) and keeps it for :meth:`observe`: two compiled
        calls around ``mj_step`` instead of five Python-level ones."""
        return self._step(tau)

    def _step_compiled(self, tau: np.ndarray) -> np.ndarray:
        tau = np.asarray(tau, dtype=float)
        if tau.shape != self._tau_shape:
            raise ValueError(f"tau must have shape {self._tau_shape}, got {tau.shape}")
        applied = np.empty(self._tau_shape[0])
        clip_write(tau, self.torque_limit, self._ctrl_buf, self.act, applied)  # = saturate, then ctrl[act] = τ
        tau = applied
        self._before_step()
        self._advance_physics()
        self.time += self.control_dt
        pose = self.pose
        x = np.empty(self._nx)  # compiled calls write into arrays allocated here (boxing a returned one costs more)
        code, _ = chain_read_checked(self._qpos, self._qvel, pose._read_adr, pose._lNt, MAX_RATE, MAX_SPEED, x)
        x.setflags(write=False)  # handed out as views
        self._x_obs = x
        if code:
            self._diverged(code < 0, x)
        return tau

    def _diverged(self, nan: bool, x: np.ndarray) -> None:
        """Raise as :meth:`_full_check` does at the state read after a period (``nan``: a qpos or
        qvel entry is not finite; otherwise the book state ``x`` fails :meth:`_check`)."""
        if nan:
            d = self.data
            bad = "qpos" if not np.all(np.isfinite(d.qpos)) else "qvel"
            raise SimulationDiverged(self.time, f"MuJoCo {bad}", "NaN/Inf")
        self._check(x)

    def compiled_plant(self) -> CompiledPlant | None:
        """The period of :meth:`_step_compiled` for the loop's compiled blocks (family
        ``"mujoco-chain"``, ``mj_step`` at :func:`mj_step_address`), when the robot's plant
        adds to a period only what a block runs (:meth:`_block_walls`; controls equal to the
        torques) and the instance's ``step`` is its own."""
        cls = type(self)
        patched = {"step", "_before_physics_step", "_before_step", "_advance_physics"} & vars(self).keys()
        fn = mj_step_address()
        walls = self._block_walls()
        if (walls is None or patched or cls.step is not SnakeMujocoPlant.step or self._step != self._step_compiled
                or fn is None or self.power_map is not None):
            return None
        pose = self.pose
        fr = self._block_friction()
        probe, health = self._block_probe()
        args = ((*fr, fn) if fr is not None else (np.zeros((0, 2)), 0, 0, 0.0, fn)) + (
            self.model._address, self.data._address, walls, probe, self.n_sub, self._ctrl_buf, self.act, self._qpos,
            self._qvel, pose._read_adr, pose._lNt, float(self.torque_limit), MAX_RATE, MAX_SPEED, self.control_dt)

        def state() -> np.ndarray:
            if self._x_obs is None:
                self._observe_compiled()
            return np.array(self._x_obs)

        def store(time: float, x: np.ndarray) -> None:
            self.time = time
            x.setflags(write=False)
            self._x_obs = x

        def diverged(nan: bool, x: np.ndarray) -> None:
            store(self.time, x)  # observe() reads the state the check failed at, as after step()
            self._diverged(nan, x)

        return CompiledPlant("mujoco-chain", lambda: args, state, store, diverged, friction=fr is not None,
                             health=health)

    def _block_probe(self) -> tuple[tuple, Callable[[np.ndarray], Health] | None]:
        """How a compiled block reads this plant's health after a lead period: the arguments of
        the block's health probe and the converter of its output (:attr:`CompiledPlant.health`);
        ((), None): a block does not read it (none here), and runs no lead period."""
        return (), None

    def _block_walls(self) -> tuple | None:
        """What a compiled block runs before each physics step of this plant: () nothing, when the
        plant has no per-step hooks (the planar snake); None: a block cannot run its hooks. The
        channel overrides it with its walls' update."""
        base = MujocoPlant
        hooks_plain = all(getattr(type(self), h) is getattr(base, h) for h in
                          ("_before_step", "_before_physics_step", "_after_step", "_controls", "_advance_physics"))
        return () if hooks_plain else None

    def _block_friction(self) -> tuple[np.ndarray, int, int, float] | None:
        """(``model.pair_friction``, first and end row of the ground pairs, κ) when a compiled block
        can write the ground friction as ``set_ground_friction`` does; None: it cannot (none here)."""
        return None

    def _state_bounded(self) -> bool:
        """Both divergence bounds under half their limit and Σ|qpos| finite (so are θ and p): then
        :meth:`_check` cannot raise and the book state is not built. Otherwise (about 2 % of the
        steps of a PD gait from rest, measured) the full check runs and raises as :meth:`_full_check` does."""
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
        return self._observe()

    def _observe_compiled(self) -> BookState:
        x = self._x_obs
        if x is None:
            d = self.data
            x = self._x_obs = self.pose.read_compiled(d.qpos, d.qvel)
            x.setflags(write=False)  # handed out as views
        a, b, c, e = self._slices
        return BookState.trusted(x[a], x[b], x[c], x[e])

    def _observe_reference(self) -> BookState:
        d = self.data
        parts = self.pose.read(d.qpos, d.qvel)
        for a in parts:  # read-only, as the compiled path's views and the analytic snake's are: a
            a.setflags(write=False)  # compiled controller step then runs the argument types of a run
        return BookState.trusted(*parts)


def book_state_error(a: BookState, b: BookState) -> float:
    """Largest absolute difference between two book states."""
    return float(np.max(np.abs(a.to_vector() - b.to_vector())))


__all__ = ["ChainPose", "SnakeMujocoPlant", "book_state_error"]
