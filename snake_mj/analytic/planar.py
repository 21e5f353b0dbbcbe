"""Planar snake on flat ground with anisotropic ground friction (book §1.2).

Friction laws, in the link frame (t along the link, n across it), per contact point:

- viscous (book eqs. 1.6-1.7): ``f_t = −c_t v_t``, ``f_n = −c_n v_n``;
- Coulomb friction ellipse (matches MuJoCo's elliptic cone with pair friction [μ_t, μ_n]):
  ``f_t = −N μ_t² v_t / s``, ``f_n = −N μ_n² v_n / s``,
  ``s = sqrt((μ_t v_t)² + (μ_n v_n)² + ε_v²)``, normal load N = m g per link.

Contact points: ``contact_s=None`` applies the force at the link CM (the book's model);
``contact_s=s`` applies it at the two points ±s along the link with the load (viscous: the
coefficients) split evenly, which produces link moments τ_e = Σ ±s f_n.
"""

from __future__ import annotations

import numpy as np

from snake_mj.analytic.chain import ChainModel, CosSin
from snake_mj.errors import ParameterError
from snake_mj.params import GRAVITY, GroundFriction, RobotParams


class PlanarModel(ChainModel):
    """Analytic planar snake (book eq. 1.8) with one of the ground friction laws.

    Args:
        robot: robot parameters (Table 2.1 by default).
        friction: friction law and its default coefficients.
        contact_s: ``None`` for friction at the link CM, or the half distance s (m) of two
            contact points at ±s along each link, 0 < s ≤ l.
    """

    def __init__(
        self,
        robot: RobotParams | None = None,
        friction: GroundFriction | None = None,
        contact_s: float | None = None,
    ) -> None:
        super().__init__(robot or RobotParams())
        self.friction = friction or GroundFriction()
        if contact_s is not None and not (0.0 < contact_s <= self.l):
            raise ParameterError("contact_s", contact_s, f"must lie in (0, l = {self.l}]")
        self.contact_s = contact_s
        self.normal_load = self.m * GRAVITY
        # contact point offsets along the link and the share of the load each one carries
        self._offsets = np.zeros((1, 1)) if contact_s is None else np.array([[-contact_s], [contact_s]])
        self._share = 1.0 / self._offsets.shape[0]
        self.coef = self.friction.coefficients()

    @property
    def law(self) -> str:
        """``"viscous"`` or ``"coulomb"``."""
        return self.friction.law

    def stiffness_rate(self, coef: tuple[float, float] | None = None) -> float:
        """Upper bound (1/s) of the friction's velocity-Jacobian eigenvalues over the link inertia.

        For the Coulomb law the slope at zero slip is N μ²/ε_v, so the rate is about
        μ_max² g / ε_v (times m s²/J for the rotational mode of point contacts). Used to pick
        RK4 substeps that keep the explicit integrator stable.
        """
        ct, cn = self.coef if coef is None else coef
        cmax = max(ct, cn)
        if self.law == "viscous":
            per_mass = cmax / self.m
        else:
            per_mass = self.normal_load * cmax**2 / (self.friction.eps_v * self.m)
        rot = 1.0 if self.contact_s is None else max(1.0, self.m * self.contact_s**2 / self.J)
        return per_mass * rot

    # ----------------------------------------------------------------- friction
    def link_frame_force(
        self, vt: np.ndarray, vn: np.ndarray, coef: tuple[float, float], load: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """(f_t, f_n) of the active law for link-frame slip velocities (book eqs. 1.6-1.7 and the Coulomb ellipse).

        ``load`` is the share of the link this point carries (1 at the CM, ½ at each of two
        points): it scales the viscous coefficients and the Coulomb normal force.
        """
        a, b = coef
        if self.law == "viscous":
            return -load * a * vt, -load * b * vn
        N = load * self.normal_load
        s = np.sqrt((a * vt) ** 2 + (b * vn) ** 2 + self.friction.eps_v**2)
        return -N * a * a * vt / s, -N * b * b * vn / s

    def ground_friction(
        self,
        theta: np.ndarray,
        theta_dot: np.ndarray,
        Xd: np.ndarray,
        Yd: np.ndarray,
        coef: tuple[float, float] | None = None,
        cs: CosSin | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | float]:
        """Per-link friction force (F_x, F_y) at the CM and moment τ_e about the CM.

        Args:
            theta, theta_dot: link angles and rates.
            Xd, Yd: link CM velocities.
            coef: (tangential, normal) coefficients; the model's default when None.
            cs: (cos θ, sin θ) if the caller has them.
        """
        coef = self.coef if coef is None else coef
        c, s = cs if cs is not None else (np.cos(theta), np.sin(theta))
        vt = Xd * c + Yd * s
        vn = -Xd * s + Yd * c
        if self.contact_s is None:
            ft, fn = self.link_frame_force(vt, vn, coef, 1.0)
            tau_e: np.ndarray | float = 0.0
        else:
            offs = self._offsets  # (2, 1): material point velocity v + θ̇ × r, r along the link
            vn_pts = vn[None, :] + offs * theta_dot[None, :]
            ftp, fnp = self.link_frame_force(np.broadcast_to(vt, vn_pts.shape), vn_pts, coef, self._share)
            ft, fn = ftp.sum(axis=0), fnp.sum(axis=0)
            tau_e = (offs * fnp).sum(axis=0)
        return ft * c - fn * s, ft * s + fn * c, tau_e

    # ----------------------------------------------------------------- dynamics
    def loads(
        self, x: np.ndarray, coef: tuple[float, float] | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Friction loads (F_x, F_y, τ_e) at the flat state x."""
        theta, _, theta_dot, p_dot = self.split(x)
        Xd, Yd = self.link_velocities(theta, theta_dot, p_dot)
        return self.ground_friction(theta, theta_dot, Xd, Yd, coef)

    def rhs(self, x: np.ndarray, tau: np.ndarray, coef: tuple[float, float] | None = None) -> np.ndarray:
        """First-order right-hand side ẋ of book eq. 1.8 on x = (θ, p, θ̇, ṗ), torque held."""
        theta, _, theta_dot, p_dot = self.split(x)
        cs = (np.cos(theta), np.sin(theta))
        Xd, Yd = self.link_velocities(theta, theta_dot, p_dot, cs)
        Fx, Fy, tau_e = self.ground_friction(theta, theta_dot, Xd, Yd, coef, cs)
        theta_ddot, p_ddot = self.accelerations(theta, theta_dot, Fx, Fy, tau_e, tau, cs)
        return np.concatenate([theta_dot, p_dot, theta_ddot, p_ddot])

    def friction_power(self, x: np.ndarray, coef: tuple[float, float] | None = None) -> float:
        """f·v: power of the friction forces at their material points (W), ≤ 0."""
        theta, _, theta_dot, p_dot = self.split(x)
        Xd, Yd = self.link_velocities(theta, theta_dot, p_dot)
        Fx, Fy, tau_e = self.ground_friction(theta, theta_dot, Xd, Yd, coef)
        return float(Fx @ Xd + Fy @ Yd + np.sum(tau_e * theta_dot))
