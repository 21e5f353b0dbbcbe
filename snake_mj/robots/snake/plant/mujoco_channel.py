"""The MuJoCo snake between two walls (no ground friction).

Before every physics step each link-wall pair's coefficient follows the slip direction of its
contact point (wall laws ``book`` and ``ratchet`` of
:meth:`~snake_mj.analytic.ChannelModel.wall_friction`), or the configured wall law is applied as a
force (``mujoco.wall_friction = "applied"``) and, with ``hertz_schedule``, each pair's stiffness
follows the Hertz law at its penetration. With ``kernels = "numba"`` that work is one compiled
call (:mod:`snake_mj.robots.snake.plant._channel_kernel`); :meth:`MujocoChannelPlant._update_walls` is its
numpy reference. The loop's compiled blocks run the same call before every physics step, reading the
contacts from the mjData itself (:meth:`MujocoChannelPlant._block_walls`).
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from snake_mj.analytic import ChannelModel
from snake_mj.backend import DEFAULT_KERNELS, choose
from snake_mj.mjcf import compile_model
from snake_mj.params import ChannelParams, RobotParams, channel_robot
from snake_mj.plant.base import Health
from snake_mj.robots.snake import contact_fit
from snake_mj.robots.snake.mjcf import ChannelMJCF, build_channel
from snake_mj.robots.snake.plant._kernels import PROBE_CHAIN
from snake_mj.robots.snake.plant.mujoco import SnakeMujocoPlant
from snake_mj.state import BookState


class MujocoChannelPlant(SnakeMujocoPlant):
    """The MuJoCo snake of ellipsoid links between two walls (book ch. 6); no ground friction.

    MuJoCo computes the wall normal forces (soft contacts whose stiffness follows the Hertz law,
    :mod:`snake_mj.robots.snake.contact_fit`). What acts along the wall depends on ``channel_mjcf.wall_friction``:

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
        kernels: str = DEFAULT_KERNELS,
    ) -> None:
        self.channel = c = channel or ChannelParams()
        robot = robot or channel_robot()
        self.opts = channel_mjcf or ChannelMJCF()
        m = compile_model(build_channel(robot, c, self.opts))
        super().__init__(robot, m, control_dt, "ellipse", kernels)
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
        # the walls' per-physics-step work in numpy, or the same work as one compiled call
        # (snake_mj.robots.snake.plant._channel_kernel)
        self._update_walls = choose(kernels, self._bind_compiled_walls, lambda: self._update_walls)
        if not self._acts_per_physics_step:
            self._update_walls = lambda: None
        self._walls_bound = self._update_walls  # what _block_walls recognizes as the plant's own

    def _bind_compiled_walls(self):
        from snake_mj.robots.snake.plant._channel_kernel import pack, wall_parameters

        an, c = self.analytic, self.channel
        self._wall_prm = wall_parameters(
            half_length=an.l, a=c.a, b=c.b, width=c.width, r_rub=c.r_rub, k_con=c.k_con, hertz_c=an.hertz_c,
            mu_fric=c.mu_fric, k_fric=c.k_fric, eps_slip=c.eps_slip, mu_tau=c.mu_tau, wall_law=c.wall_law,
            link_damping=self._link_damping, applied=self._applied, schedule=self.opts.hertz_schedule,
            slip_mu=self._slip_mu, schedule_floor=contact_fit.SCHEDULE_FLOOR_M,
            schedule_impedance=contact_fit.SCHEDULE_IMPEDANCE)
        self._wall_cst, self._wall_idx = pack(self._wall_prm, self.pose._lNt, self._neg_inv, self.pose._read_adr,
                                              self.geom_to_link, self._geom_side, self.body, self._pairs)
        return self._compiled_walls()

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
        penetration (:mod:`snake_mj.robots.snake.contact_fit`); the wall law as applied forces and moments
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
        """:meth:`_update_walls` as one call of :func:`snake_mj.robots.snake.plant._channel_kernel.update_walls`."""
        from snake_mj.robots.snake.plant._channel_kernel import update_walls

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

    def _block_walls(self) -> tuple | None:
        """The walls' update of a compiled block, before each physics step: the arguments of
        :func:`snake_mj.robots.snake.plant._channel_kernel.update_walls_at` after the mjData's address,
        which reads the contacts and constraint forces of the step before from the mjData itself
        (:mod:`snake_mj.plant._mjdata`); () when nothing acts per physics step. None (no block)
        with the numpy walls, hooks of a subclass, a patched update, or an mjData layout that the
        live data does not confirm."""
        from snake_mj.plant._mjdata import contact_layout

        cls, own = type(self), MujocoChannelPlant
        hooks = ("_before_step", "_before_physics_step", "_after_step", "_controls", "_advance_physics")
        if any(getattr(cls, h) is not getattr(own, h) for h in hooks) or self._update_walls is not self._walls_bound:
            return None
        if not self._acts_per_physics_step:
            return ()
        if not hasattr(self, "_wall_cst"):  # the numpy walls (kernels = "numpy")
            return None
        lay = contact_layout(self.data)
        if lay is None:
            return None
        return (lay, self._qpos, self._qvel, self._xfrc, self._pair_solref, self._pair_friction, self._wall_cst,
                self._wall_idx)

    def _block_probe(self) -> tuple[tuple, Callable[[np.ndarray], Health] | None]:
        """The compiled health (:func:`chain_health_at`, the wall contacts' normals read from the
        mjData as the walls' update reads them) for a block's lead period, with the compiled
        contact sums and an mjData layout the live data confirms."""
        from snake_mj.plant._mjdata import contact_layout

        lay = contact_layout(self.data) if self._contact_normals == self._contact_normals_compiled else None
        if lay is None:
            return (), None

        def health(out: np.ndarray) -> Health:
            nan, warnings, _, total = out[4:].tolist()
            new, self._warn0 = int(warnings) - self._warn0, int(warnings)
            return Health(warnings=new, nan=nan != 0.0, extra={"wall_force_total_n": total})

        return (np.empty(0, PROBE_CHAIN), lay, self.geom_to_link, self._warn_number, np.empty(self.n)), health

    def health(self) -> Health:
        normals = self.contact_normals()
        return Health(warnings=self._new_warnings(), nan=self._nan(),
                      extra={"wall_force_total_n": float(normals.sum())})


__all__ = ["MujocoChannelPlant"]
