"""The MuJoCo plant, and the factory that builds either plant for a scenario.

The MuJoCo plant drives the MJCF models of :mod:`snake_mj.mjcf_builder` in the book's
coordinates (see :mod:`snake_mj.plant_base` for the interface):

- ``reset`` writes θ, p, θ̇, ṗ exactly (head-link CM from the chain kinematics, joint angles
  φ = Dθ) and puts every link at its resting height on the floor (no drop);
- ``step`` saturates τ at the actuator limit (``ctrlrange``), holds it for one control period
  (a whole number of physics steps, else :class:`ControlPeriodError`), and updates the ground
  pair friction μ = κ c(t) or, in the channel, each link-wall pair's coefficient from the slip
  direction of its contact point (spec 20);
- ``observe`` returns copies; p and ṗ come from the head link and the exact chain kinematics,
  which equal ``mj_subtreeVel``'s subtree CM velocity (a test checks both) without the staleness
  of ``data.subtree_linvel`` after ``mj_step``;
- ``health`` reports the total ground normal force over n m g, links without contact, the
  highest link above its resting height, new MuJoCo warnings and NaN. Auto-reset on bad
  accelerations is disabled: a diverging run raises :class:`SimulationDiverged` instead.
"""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.optimize import brentq

from snake_mj import contact_fit
from snake_mj.analytic import ChannelModel
from snake_mj.analytic.chain import ChainModel
from snake_mj.errors import ControlPeriodError, SimulationDiverged
from snake_mj.mjcf_builder import ChannelMJCF, PlanarMJCF, build_channel, build_planar, compile_model
from snake_mj.params import GRAVITY, ChannelParams, RobotParams, channel_robot
from snake_mj.plant_base import Health, Plant
from snake_mj.state import BookState


def whole_multiple(control_dt: float, physics_dt: float) -> int:
    """Physics steps per control period; raise :class:`ControlPeriodError` if not whole."""
    if not (physics_dt > 0) or not (control_dt > 0):
        raise ControlPeriodError(control_dt, physics_dt)
    k = round(control_dt / physics_dt)
    if k < 1 or abs(k * physics_dt - control_dt) > 1e-9 * control_dt:
        raise ControlPeriodError(control_dt, physics_dt)
    return int(k)


class ChainPose:
    """qpos/qvel addresses of one snake's planar joints (optionally under a name prefix) and the
    map book state → MuJoCo state: head-link CM from the chain kinematics, yaw θ_n, φ = Dθ.
    Used by the plant and, for kinematic posing, by :mod:`snake_mj.render`."""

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

    def write(self, qpos: np.ndarray, s: BookState, qvel: np.ndarray | None = None) -> None:
        """Write the planar pose (and, given ``qvel``, the rates) of book state ``s``."""
        X, Y = self.chain.link_positions(s.theta, s.p)
        qpos[self.q_x], qpos[self.q_y], qpos[self.q_yaw] = X[-1], Y[-1], s.theta[-1]
        qpos[self.q_phi] = -np.diff(s.theta)
        if qvel is not None:
            Xd, Yd = self.chain.link_velocities(s.theta, s.theta_dot, s.p_dot)
            qvel[self.v_x], qvel[self.v_y], qvel[self.v_yaw] = Xd[-1], Yd[-1], s.theta_dot[-1]
            qvel[self.v_phi] = -np.diff(s.theta_dot)


class MujocoPlant(Plant):
    """A MuJoCo snake (planar on flat ground, or in the channel) in book coordinates.

    Args:
        kind: ``"planar"`` or ``"channel"``.
        robot: robot parameters (Table 2.1 planar, Table 6.1 channel by default).
        control_dt: control period (s), a whole multiple of the physics step.
        planar: planar MJCF options (contact geometry, softness, solver).
        channel: channel parameters (Table 6.1) for ``kind="channel"``.
        channel_mjcf: channel MJCF options.
        kappa: Coulomb coefficient per unit viscous coefficient (s/m), μ = κ c.
    """

    engine = "mujoco"

    def __init__(
        self,
        kind: str = "planar",
        robot: RobotParams | None = None,
        control_dt: float = 1e-3,
        planar: PlanarMJCF | None = None,
        channel: ChannelParams | None = None,
        channel_mjcf: ChannelMJCF | None = None,
        kappa: float = 0.2,
    ) -> None:
        if kind not in ("planar", "channel"):
            raise ValueError(f"kind = {kind!r}: must be 'planar' or 'channel'")
        self.kind = kind
        self.kappa = float(kappa)
        if kind == "planar":
            self.robot = robot or RobotParams()
            self.opts = planar or PlanarMJCF()
            self.model = compile_model(build_planar(self.robot, self.opts))
            self.channel = None
        else:
            self.channel = channel or ChannelParams()
            self.robot = robot or channel_robot()
            self.opts = channel_mjcf or ChannelMJCF()
            self.model = compile_model(build_channel(self.robot, self.channel, self.opts))
        m = self.model
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        self.data = mujoco.MjData(m)
        self.n = self.robot.n
        self.control_dt = float(control_dt)
        self.n_sub = whole_multiple(self.control_dt, m.opt.timestep)
        self.torque_limit = self.robot.torque_limit
        self.time = 0.0
        self._index()
        self.chain = self.pose.chain
        if kind == "channel":
            self.analytic = ChannelModel(self.robot, self.channel)
            self.z_rest = np.zeros(self.n)
            self._pair_inv = np.maximum(m.body_invweight0[m.geom_bodyid[m.pair_geom1], 0],
                                        m.body_invweight0[m.geom_bodyid[m.pair_geom2], 0])
            if self.opts.hertz_schedule:
                d = contact_fit.SCHEDULE_IMPEDANCE
                m.pair_solimp[:, 0] = m.pair_solimp[:, 1] = d
        else:
            self.z_rest = self._rest_height()
        self._warn0 = 0
        self._last_warnings = 0
        self._last_fric: tuple[float, float] | None = None

    # ----------------------------------------------------------------- indexing
    def _index(self) -> None:
        m, n = self.model, self.n
        jid = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        self.pose = ChainPose(m, self.robot)
        p = self.pose
        self.q_x, self.q_y, self.q_yaw, self.q_phi = p.q_x, p.q_y, p.q_yaw, p.q_phi
        self.v_x, self.v_y, self.v_yaw, self.v_phi = p.v_x, p.v_y, p.v_yaw, p.v_phi
        self.act = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"motor_{i}")
                             for i in range(1, n)])
        self.body = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"link_{i}")
                              for i in range(1, n + 1)])
        if self.kind == "planar":
            self.q_z = m.jnt_qposadr[jid("root_z")]
            self.v_z = m.jnt_dofadr[jid("root_z")]
            per_link = self.opts.vertical == "per_link"
            lifts = [jid(f"lift_{i}") for i in range(1, n)] if per_link else []
            self.q_lift = np.array([m.jnt_qposadr[j] for j in lifts], int)
            self.v_lift = np.array([m.jnt_dofadr[j] for j in lifts], int)
            self.pairs = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PAIR, f"ground_{i}")
                                   for i in range(1, n + 1)])
            self.contact_geom = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"contact_{i}")
                                          for i in range(1, n + 1)])
        else:
            self.pairs_l = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PAIR, f"wall_left_{i}")
                                     for i in range(1, n + 1)])
            self.pairs_r = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PAIR, f"wall_right_{i}")
                                     for i in range(1, n + 1)])
            self.contact_geom = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"ellipse_{i}")
                                          for i in range(1, n + 1)])
        self.geom_to_link = np.full(m.ngeom, -1)
        self.geom_to_link[self.contact_geom] = np.arange(n)

    def physics_dt(self) -> float:
        return float(self.model.opt.timestep)

    # ----------------------------------------------------------------- state I/O
    def _write(self, state: BookState, z: np.ndarray | float) -> None:
        """Set the MuJoCo state from a book state; ``z`` are the links' height offsets (planar)."""
        m, d, n = self.model, self.data, self.n
        mujoco.mj_resetData(m, d)
        self.pose.write(d.qpos, state, d.qvel)
        if self.kind == "planar":
            z = np.broadcast_to(np.asarray(z, dtype=float), (n,))
            d.qpos[self.q_z] = z[-1]
            if self.q_lift.size:
                d.qpos[self.q_lift] = z[:-1] - z[1:]  # lift_i: link i relative to link i+1
        mujoco.mj_forward(m, d)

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

    def reset(self, state: BookState) -> None:
        if state.n != self.n:
            raise ValueError(f"state has n = {state.n} links, plant has {self.n}")
        self._write(state, self.z_rest)
        self.time = 0.0
        self._warn0 = self._warning_count()
        self._last_warnings = 0
        if self.kind == "channel":
            self._update_walls()

    def observe(self) -> BookState:
        d = self.data
        phi = d.qpos[self.q_phi]
        phi_dot = d.qvel[self.v_phi]
        theta = d.qpos[self.q_yaw] + np.concatenate([np.cumsum(phi[::-1])[::-1], [0.0]])
        theta_dot = d.qvel[self.v_yaw] + np.concatenate([np.cumsum(phi_dot[::-1])[::-1], [0.0]])
        head = np.array([d.qpos[self.q_x], d.qpos[self.q_y]])
        head_v = np.array([d.qvel[self.v_x], d.qvel[self.v_y]])
        p, p_dot = self.chain.cm_from_head(theta, theta_dot, head, head_v)
        return BookState(theta, p, theta_dot, p_dot)

    # ----------------------------------------------------------------- friction
    def set_ground_friction(self, ct: float, cn: float) -> None:
        if self.kind != "planar":
            return
        mu = (self.kappa * ct, self.kappa * cn)
        if mu != self._last_fric:
            self.model.pair_friction[self.pairs, 0] = mu[0]
            self.model.pair_friction[self.pairs, 1] = mu[1]
            self._last_fric = mu

    @property
    def ground_mu(self) -> tuple[float, float]:
        """The current ground pair friction (μ_t, μ_n)."""
        f = self.model.pair_friction[self.pairs[0]]
        return float(f[0]), float(f[1])

    def _update_walls(self) -> None:
        """Per control step (spec 20): each link-wall friction coefficient from its contact
        point's slip direction and, with ``hertz_schedule``, each pair's stiffness from its
        penetration (see :mod:`snake_mj.contact_fit`)."""
        x = self.observe().to_vector()
        k = self.analytic.wall_contacts(x)
        c = self.channel
        if self.opts.hertz_schedule:
            inv_l, inv_r = self._pair_inv[self.pairs_l], self._pair_inv[self.pairs_r]
            self.model.pair_solref[self.pairs_l] = contact_fit.secant_solref(self.analytic, k["g_l"], inv_l)
            self.model.pair_solref[self.pairs_r] = contact_fit.secant_solref(self.analytic, k["g_r"], inv_r)
        if c.wall_law in ("book", "ratchet"):  # MuJoCo: Coulomb with a slip-direction coefficient
            mu_l = c.mu_fric * (1.0 - np.tanh(c.k_fric * k["v_l"]))
            mu_r = c.mu_fric * (1.0 - np.tanh(c.k_fric * k["v_r"]))
        else:
            mu_l = mu_r = np.full(self.n, c.mu_fric)
        pf = self.model.pair_friction
        pf[self.pairs_l, 0] = pf[self.pairs_l, 1] = mu_l
        pf[self.pairs_r, 0] = pf[self.pairs_r, 1] = mu_r

    # ----------------------------------------------------------------- stepping
    def _warning_count(self) -> int:
        return int(sum(w.number for w in self.data.warning))

    def step(self, tau: np.ndarray) -> np.ndarray:
        tau = self.saturate(tau)
        m, d = self.model, self.data
        if self.kind == "channel":
            self._update_walls()
        d.ctrl[self.act] = tau
        for _ in range(self.n_sub):
            mujoco.mj_step(m, d)
        self.time += self.control_dt
        w = self._warning_count()
        self._last_warnings, self._warn0 = w - self._warn0, w
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            bad = "qpos" if not np.all(np.isfinite(d.qpos)) else "qvel"
            raise SimulationDiverged(self.time, f"MuJoCo {bad}", "NaN/Inf")
        self._check(self.observe().to_vector())
        return tau

    # ----------------------------------------------------------------- health
    def contact_normals(self) -> np.ndarray:
        """Normal force (N) on each link from its ground / wall contacts at the last step."""
        d = self.data
        out = np.zeros(self.n)
        if d.ncon == 0:
            return out
        con = d.contact
        g1, g2 = np.asarray(con.geom1), np.asarray(con.geom2)
        link = np.where(self.geom_to_link[g1] >= 0, self.geom_to_link[g1], self.geom_to_link[g2])
        adr = np.asarray(con.efc_address)
        ok = (link >= 0) & (adr >= 0)
        np.add.at(out, link[ok], d.efc_force[adr[ok]])
        return out

    def link_heights(self) -> np.ndarray:
        """Height offset of each link CM (tail → head) from the touching height (planar model)."""
        d = self.data
        if self.q_lift.size == 0:
            return np.full(self.n, d.qpos[self.q_z])
        lifts = d.qpos[self.q_lift]  # lift_i of link i relative to link i+1
        return d.qpos[self.q_z] + np.concatenate([np.cumsum(lifts[::-1])[::-1], [0.0]])

    def health(self) -> Health:
        normals = self.contact_normals()
        nan = not (np.all(np.isfinite(self.data.qpos)) and np.all(np.isfinite(self.data.qvel)))
        if self.kind == "planar":
            w = self.robot.mass * GRAVITY
            return Health(
                normal_force_ratio=float(normals.sum() / (self.n * w)),
                links_without_contact=int(np.sum(normals <= 0.0)),
                max_lift_m=float(np.max(self.link_heights() - self.z_rest)),
                warnings=self._last_warnings,
                nan=nan,
            )
        return Health(warnings=self._last_warnings, nan=nan, extra={"wall_force_total_n": float(normals.sum())})


def book_state_error(a: BookState, b: BookState) -> float:
    """Largest absolute difference between two book states."""
    return float(np.max(np.abs(a.to_vector() - b.to_vector())))


__all__ = ["MujocoPlant", "book_state_error", "whole_multiple"]
