"""Snake of elliptical links inside a straight channel (book ch. 6).

Walls at x = 0 (left) and x = d (right); the channel runs along +Y; no ground friction.
Each link is an ellipse (semi-axes b along the link, a across it) with its joints at the link
ends, so the kinematic half length is l = b.

Wall contact: the extreme points of each ellipse (book eqs. 6.2-6.3, re-derived: the point of
maximum abscissa of c + b cos t u + a sin t v is at cos t = b cos θ / w, sin t = −a sin θ / w),
a Hertz normal force P(δ) = (4/3) E* sqrt(R) δ^{3/2} behind a smooth logistic gate, and wall
friction evaluated at the exact velocity of the material point at the contact.
"""

from __future__ import annotations

import numpy as np

from snake_mj.analytic.chain import ChainModel
from snake_mj.errors import ParameterError
from snake_mj.params import ChannelParams, RobotParams, channel_robot

REFERENCE_DEPTH_M = 3e-3
"""Wall penetration (m) at which :meth:`ChannelModel.stiffness_rate` sets its floor: the depths
the book's C8 holds the links at are 1-10 mm (the deepest measured over 300 s: 9.5 mm)."""


class ChannelModel(ChainModel):
    """Analytic channel model (book eqs. 6.2-6.24).

    Args:
        robot: the channel robot (Table 6.1); its half length must equal the ellipse's b.
        channel: channel and contact parameters (Table 6.1).
    """

    def __init__(self, robot: RobotParams | None = None, channel: ChannelParams | None = None) -> None:
        channel = channel or ChannelParams()
        robot = robot or channel_robot()
        if abs(robot.half_length - channel.b) > 1e-12:
            raise ParameterError(
                "robot.half_length", robot.half_length,
                f"the channel model needs l = b (channel.b = {channel.b}): joints sit at the ellipse ends",
            )
        super().__init__(robot)
        self.channel = channel
        self.hertz_c = channel.hertz_coefficient

    # ----------------------------------------------------------------- geometry
    def extreme_points(
        self, theta: np.ndarray, X: np.ndarray, Y: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(x_min, y_min, x_max, y_max) of each link ellipse (book eqs. 6.2-6.3).

        w = sqrt(b² cos²θ + a² sin²θ); the y offsets are ±(a² − b²) cos θ sin θ / w.
        """
        a, b = self.channel.a, self.channel.b
        c, s = np.cos(theta), np.sin(theta)
        w = np.sqrt(b * b * c * c + a * a * s * s)
        dy = (a * a - b * b) * c * s / w
        return X - w, Y + dy, X + w, Y - dy

    # ----------------------------------------------------------------- contact laws
    def gated_penetration(self, gap: np.ndarray) -> np.ndarray:
        """δ(g) = (r − g) · ½ [1 + tanh(k_con (r − g))], clipped at 0 (the project's reading of eqs. 6.8-6.9).

        This is an interpretation of the book's garbled eqs. 6.8-6.9: contact engages when the
        extreme point comes within r_rub of the wall and the gate opens over about 1/k_con.
        The force P(δ(g)) is continuous with a continuous derivative at g = r_rub. This is the
        only place the gate is defined.
        """
        x = self.channel.r_rub - np.asarray(gap, dtype=float)
        return np.maximum(x * 0.5 * (1.0 + np.tanh(self.channel.k_con * x)), 0.0)

    def hertz(self, delta: np.ndarray) -> np.ndarray:
        """Hertz force P(δ) = (4/3) E* sqrt(R) δ^{3/2} (N), R = b²/a; zero for δ ≤ 0."""
        d = np.maximum(np.asarray(delta, dtype=float), 0.0)
        return self.hertz_c * d * np.sqrt(d)

    def normal_force(self, gap: np.ndarray) -> np.ndarray:
        """Magnitude of the wall force at a signed gap g (m): P(δ(g))."""
        return self.hertz(self.gated_penetration(gap))

    def contact_potential(self, gap: np.ndarray) -> np.ndarray:
        """U(g) = ∫_g^{r_rub} P(δ(g')) dg' (J): the Hertz force is conservative (its direction is
        the wall normal at the extreme point, whose abscissa is x_i ∓ w(θ_i)). Adaptive
        quadrature, for energy checks only (not in the hot path)."""
        from scipy.integrate import quad

        r = self.channel.r_rub
        gaps = np.atleast_1d(np.asarray(gap, dtype=float))
        out = np.array(
            [quad(lambda x: float(self.normal_force(x)), g, r, epsabs=1e-14, epsrel=1e-12)[0] if g < r else 0.0
             for g in gaps]
        )
        return out.reshape(np.shape(gap))

    def wall_friction(self, normal: np.ndarray, slip: np.ndarray, mu: float | None = None) -> np.ndarray:
        """Friction force along +Y (N) at a contact with normal force magnitude |N| and slip v_c.

        ``wall_law="book"`` (eqs. 6.14-6.15 read literally): C = μ (1 − tanh(k_fric v_c)) |N|,
        a direction-dependent, ratchet-like skin (not dissipative: it can do positive work).
        ``wall_law="coulomb"``: C = −μ |N| tanh(k_fric v_c) (dissipative).
        ``wall_law="ratchet"``: C = −μ (1 − tanh(k_fric v_c)) |N| tanh(v_c / ε_slip): Coulomb friction
        opposing the slip with the book's direction-dependent coefficient (dissipative). This is
        what the MuJoCo channel implements (a pair coefficient set from the slip direction).
        """
        mu = self.channel.mu_fric if mu is None else mu
        k = self.channel.k_fric
        law = self.channel.wall_law
        if law == "book":
            return mu * (1.0 - np.tanh(k * slip)) * np.abs(normal)
        if law == "ratchet":
            return -mu * (1.0 - np.tanh(k * slip)) * np.abs(normal) * np.tanh(slip / self.channel.eps_slip)
        return -mu * np.abs(normal) * np.tanh(k * slip)

    def wall_contacts(self, x: np.ndarray, mu: float | None = None) -> dict[str, np.ndarray]:
        """All contact quantities at the flat state x, per link, for both walls.

        Returns a dict with the gaps ``g_l, g_r``, contact points ``xl, yl, xr, yr``, normal
        forces ``N_l`` (+x) and ``N_r`` (−x), slip velocities ``v_l, v_r`` along +Y and friction
        forces ``C_l, C_r`` along +Y.
        """
        theta, p, theta_dot, p_dot = self.split(x)
        X, Y = self.link_positions(theta, p)
        _, Yd = self.link_velocities(theta, theta_dot, p_dot)
        xl, yl, xr, yr = self.extreme_points(theta, X, Y)
        g_l, g_r = xl, self.channel.width - xr
        N_l, N_r = self.normal_force(g_l), -self.normal_force(g_r)
        v_l = Yd + theta_dot * (xl - X)
        v_r = Yd + theta_dot * (xr - X)
        C_l, C_r = self.wall_friction(N_l, v_l, mu), self.wall_friction(N_r, v_r, mu)
        return dict(X=X, Y=Y, xl=xl, yl=yl, xr=xr, yr=yr, g_l=g_l, g_r=g_r, N_l=N_l, N_r=N_r,
                    v_l=v_l, v_r=v_r, C_l=C_l, C_r=C_r)

    def loads(self, x: np.ndarray, mu: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-link wall loads (F_x, F_y, τ_e) plus the viscous damping folded into τ_e.

        τ_e = Σ_c (x_c − x_i) F_y,c − (y_c − y_i) F_x,c (exact arms), plus
        :meth:`damping_torque` (book eq. 6.22).
        """
        k = self.wall_contacts(x, mu)
        theta_dot = self.split(x)[2]
        X, Y = k["X"], k["Y"]
        Fx = k["N_l"] + k["N_r"]
        Fy = k["C_l"] + k["C_r"]
        tau_e = ((k["xl"] - X) * k["C_l"] - (k["yl"] - Y) * k["N_l"]
                 + (k["xr"] - X) * k["C_r"] - (k["yr"] - Y) * k["N_r"])
        return Fx, Fy, tau_e + self.damping_torque(theta_dot)

    def damping_torque(self, theta_dot: np.ndarray, mu_tau: float | None = None) -> np.ndarray:
        """The viscous damping on the θ equation (book eqs. 6.22-6.23).

        ``damping = "link"`` (the book's form as printed): −μ_τ θ̇, on each link's absolute rate.
        ``damping = "joint"``: −Dᵀ (μ_τ D θ̇), a damper in each joint (no torque on a rigid rotation
        of the whole snake). See :data:`snake_mj.params.DAMPING_FORMS`.
        """
        mu_tau = self.channel.mu_tau if mu_tau is None else mu_tau
        if self.channel.damping == "link":
            return -mu_tau * theta_dot
        phi_dot = -np.diff(theta_dot)
        out = np.zeros_like(theta_dot)
        out[:-1] -= mu_tau * phi_dot
        out[1:] += mu_tau * phi_dot
        return out

    def rhs(self, x: np.ndarray, tau: np.ndarray, mu: float | None = None) -> np.ndarray:
        """ẋ of book eqs. 6.23-6.24 (l = b), torque held."""
        theta, _, theta_dot, p_dot = self.split(x)
        Fx, Fy, tau_e = self.loads(x, mu)
        theta_ddot, p_ddot = self.accelerations(theta, theta_dot, Fx, Fy, tau_e, tau)
        return np.concatenate([theta_dot, p_dot, theta_ddot, p_ddot])

    def mechanical_energy(self, x: np.ndarray) -> float:
        """T + Σ U(g_l) + Σ U(g_r): kinetic plus Hertz contact potential (J)."""
        theta, _, theta_dot, p_dot = self.split(x)
        k = self.wall_contacts(x)
        U = self.contact_potential(k["g_l"]).sum() + self.contact_potential(k["g_r"]).sum()
        return self.kinetic_energy(theta, theta_dot, p_dot) + float(U)

    def stiffness_rate(self, x: np.ndarray | None = None) -> float:
        """Upper bound (1/s) of the fastest rate of the wall contact, for the RK4 substep choice.

        Two rates, per link and wall: the Hertz spring ω = sqrt(P'(δ) / m_eff) and the slope of the
        wall law in the slip, |∂C/∂v_c| / m_eff, with ``|∂C/∂v_c| ≤ μ k_fric |N|`` (laws ``book``
        and ``coulomb``) or ``μ |N| (k_fric + 2/ε_slip)`` (``ratchet``, whose tanh(v_c/ε_slip) makes
        it the stiff one). 1/m_eff = 1/m + w²/J bounds the inverse mass of a link at its extreme
        point (arm w; the joints only add inertia). At a state ``x`` the bound uses each link's own
        arm and the larger of its force now and P(3 mm); without a state, every link at 3 mm with
        the largest arm b. (Measured on C8 with the ratchet law, 5 s: an eighth of the substeps this
        bound gives still lands within 1e-10 m of it; what RK4 needs here is stability.)

        Args:
            x: the flat state (θ, p, θ̇, ṗ), or None for the state-free bound.
        """
        c = self.channel
        slope = c.mu_fric * (c.k_fric + 2.0 / c.eps_slip) if c.wall_law == "ratchet" else c.mu_fric * c.k_fric
        floor = self.hertz(REFERENCE_DEPTH_M)
        if x is None:
            depth, force, arm2 = np.array([REFERENCE_DEPTH_M]), np.array([floor]), np.array([c.b**2])
        else:
            k = self.wall_contacts(x)
            force = np.maximum(floor, np.maximum(np.abs(k["N_l"]), np.abs(k["N_r"])))
            depth = (force / self.hertz_c) ** (2.0 / 3.0)  # the depth of that force, P⁻¹
            arm2 = (k["X"] - k["xl"]) ** 2
        inv_mass = 1.0 / self.m + arm2 / self.J
        omega = np.sqrt(1.5 * self.hertz_c * np.sqrt(depth) * inv_mass)
        return float(max(np.max(omega), np.max(slope * force * inv_mass)))
