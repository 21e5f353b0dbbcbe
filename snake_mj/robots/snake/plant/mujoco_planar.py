"""The MuJoCo snake on flat ground (a :class:`~snake_mj.plant.base.GroundFrictionPlant`).

Every link rests at its own height on the floor after ``reset`` (no drop);
``set_ground_friction`` sets the ground pair friction μ = κ c(t), with one array assignment and
only when it changes; ``health`` reports Σ normal force / (n m g), links without contact, the
highest link above its resting height, new MuJoCo warnings and NaN.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np
from scipy.optimize import brentq

from snake_mj.backend import DEFAULT_KERNELS, choose
from snake_mj.mjcf import compile_model
from snake_mj.params import GRAVITY, RobotParams
from snake_mj.plant.base import GroundFrictionPlant, Health
from snake_mj.plant.mujoco import index_or_slice
from snake_mj.robots.snake.mjcf import PlanarMJCF, build_planar
from snake_mj.robots.snake.plant._kernels import PROBE_PLANAR, planar_health, planar_health_at
from snake_mj.robots.snake.plant.mujoco import SnakeMujocoPlant
from snake_mj.state import BookState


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
        kernels: str = DEFAULT_KERNELS,
    ) -> None:
        robot = robot or RobotParams()
        self.opts = planar or PlanarMJCF()
        self.kappa = float(kappa)
        m = compile_model(build_planar(robot, self.opts))
        super().__init__(robot, m, control_dt, "contact", kernels)
        n = self.n
        jid = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)  # noqa: E731
        self.q_z = m.jnt_qposadr[jid("root_z")]
        self.v_z = m.jnt_dofadr[jid("root_z")]
        lifts = [jid(f"lift_{i}") for i in range(1, n)] if self.opts.vertical == "per_link" else []
        self.q_lift = np.array([m.jnt_qposadr[j] for j in lifts], int)
        self.v_lift = np.array([m.jnt_dofadr[j] for j in lifts], int)
        self.pairs = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PAIR, f"ground_{i}") for i in range(1, n + 1)])
        # every ground pair gets the same (μ_t, μ_n): write them as one block when it is one
        self._pair_rows = index_or_slice(np.sort(self.pairs))
        self._pair_friction = m.pair_friction
        # the (μ_t, μ_n) columns of the pair block as views when the pairs are one block (they are in
        # the built models): two fills instead of a tuple assignment, which builds a temporary array
        rows = self._pair_rows
        self._mu_cols = (m.pair_friction[rows, 0], m.pair_friction[rows, 1]) if isinstance(rows, slice) else None
        self._last_fric: tuple[float, float] | None = None
        self._q_z = int(self.q_z)
        self.z_rest = self._rest_height()
        self._health = choose(kernels, lambda: self._health_compiled, lambda: self._health_reference)
        # the compiled health's constant arguments (the mjData never moves; its layout is read at the
        # first health() with contacts): one call of 43 µs with the bindings' contact views, measured
        # in a C4 run's logged periods (caches cold after a block), against about 4 µs from the mjData
        self._d_addr = int(self.data._address)
        self._health_layout: np.ndarray | bool | None = None
        self._weight = self.n * (self.robot.mass * GRAVITY)
        self._normals = np.empty(self.n)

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

    def _block_friction(self) -> tuple[np.ndarray, int, int, float] | None:
        """The pair block and κ when the ground pairs are one block of rows (they are in the built
        models: :meth:`set_ground_friction` then fills its two columns)."""
        rows = self._pair_rows
        if self._mu_cols is None or not isinstance(rows, slice):
            return None
        return self._pair_friction, int(rows.start), int(rows.stop), self.kappa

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
        """The contact diagnostics; with ``kernels = "numba"`` the normals, the lift and the NaN
        test in one compiled call."""
        return self._health()

    def _health_compiled(self) -> Health:
        lay = self._contact_layout()
        if lay is None:
            return self._health_bindings()
        ncon, ratio, without, lift, nan, warnings = planar_health_at(
            self._d_addr, lay, self.geom_to_link, self._qpos, self._qvel, self._q_z, self.q_lift, self.z_rest,
            self._warn_number, self._weight, self._normals)
        if not ncon:
            return self._health_reference()
        return self._health_of(ratio, without, lift, nan, warnings)

    def _health_of(self, ratio: float, without: int, lift: float, nan: bool, warnings: int) -> Health:
        """The health :func:`planar_health_at` read, with the warnings since the previous call."""
        new, self._warn0 = warnings - self._warn0, warnings
        return Health(normal_force_ratio=ratio, links_without_contact=without, max_lift_m=lift, warnings=new,
                      nan=nan)

    def _contact_layout(self) -> np.ndarray | None:
        """The mjData's layout (:func:`snake_mj.plant._mjdata.contact_layout`), confirmed on live
        contacts at the first call that has some; None before, or when the live data does not
        confirm it."""
        lay = self._health_layout
        if lay is None and self.data.ncon:
            from snake_mj.plant._mjdata import contact_layout

            lay = contact_layout(self.data)
            self._health_layout = False if lay is None else lay
        return None if lay is False else lay

    def _block_probe(self) -> tuple[tuple, Callable[[np.ndarray], Health] | None]:
        """The compiled health (:func:`planar_health_at`'s arguments after the mjData and its state)
        for a block's lead period, with ``kernels = "numba"`` and the mjData's layout confirmed."""
        lay = self._contact_layout() if self._health == self._health_compiled else None
        if lay is None:
            return (), None

        def health(out: np.ndarray) -> Health:
            _, ratio, without, lift, nan, warnings = out[:6].tolist()
            return self._health_of(ratio, int(without), lift, nan != 0.0, int(warnings))

        return (np.empty(0, PROBE_PLANAR), lay, self.geom_to_link, self._q_z, self.q_lift, self.z_rest,
                self._warn_number, self._weight, self._normals), health

    def _health_bindings(self) -> Health:
        """:meth:`_health_compiled` on the bindings' contact views (before the first contact, or
        when the mjData's layout is not the declared one)."""
        d = self.data
        if not d.ncon:
            return self._health_reference()
        w = self.robot.mass * GRAVITY
        normals = np.empty(self.n)
        con = d.contact
        without, lift, nan = planar_health(con.geom, con.efc_address, d.efc_force, self.geom_to_link, self._qpos,
                                           self._qvel, self._q_z, self.q_lift, self.z_rest, normals)
        return Health(normal_force_ratio=float(normals.sum() / (self.n * w)), links_without_contact=without,
                      max_lift_m=lift, warnings=self._new_warnings(), nan=nan)

    def _health_reference(self) -> Health:
        w = self.robot.mass * GRAVITY
        normals = self.contact_normals()
        return Health(
            normal_force_ratio=float(normals.sum() / (self.n * w)),
            links_without_contact=int((normals <= 0.0).sum()),
            max_lift_m=float((self.link_heights() - self.z_rest).max()),
            warnings=self._new_warnings(),
            nan=self._nan(),
        )


__all__ = ["MujocoPlanarPlant"]
