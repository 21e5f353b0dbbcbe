"""Physical parameters as frozen, validated dataclasses.

Units are SI throughout:

| field | symbol | unit | book default |
|---|---|---|---|
| ``RobotParams.n`` | n | links | 10 (Table 2.1) |
| ``RobotParams.mass`` | m | kg | 1.0 |
| ``RobotParams.half_length`` | l | m | 0.07 (2l = 0.14 m) |
| ``RobotParams.inertia`` | J | kg m² | 1.6e-3 |
| ``RobotParams.torque_limit`` | | N m | 7.0 (book §2.5.4) |
| ``ChannelParams.a`` / ``b`` | a, b | m | 0.02 / 0.1 (Table 6.1) |
| ``ChannelParams.width`` | d | m | 0.15 |
| ``ChannelParams.modulus`` | E_rub | Pa | 0.05e6 |
| ``ChannelParams.poisson`` | ν_rub | 1 | 0.49 |
| ``ChannelParams.r_rub`` | r_rub | m | 1e-3 |
| ``ChannelParams.mu_fric`` | μ_fric | 1 | 0.5 |
| ``ChannelParams.mu_tau`` | μ_τ | N m s/rad | 0.4 |
| ``ChannelParams.damping`` | | | ``"link"`` (−μ_τ θ̇ on each link, eq. 6.22; also ``"joint"``) |
| ``ChannelParams.k_con`` / ``k_fric`` | | 1/m, s/m | 1000, 150 |
| ``ChannelParams.wall_law`` | | | ``"book"`` (also ``"coulomb"``, ``"ratchet"``) |
| ``ChannelParams.eps_slip`` | | m/s | 1e-4 (slip regularization of ``"ratchet"``) |
| ``GroundFriction.ct`` / ``cn`` | c_t, c_n | N s/m (viscous) | 0.5, 3 |
| ``GroundFriction.mu_t`` / ``mu_n`` | μ_t, μ_n | 1 (Coulomb) | 0.1, 0.6 |
| ``GroundFriction.eps_v`` | ε_v | m/s | 1e-4 |
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

from snake_mj.checks import check_fields_not_nan, nonnegative, positive
from snake_mj.errors import ParameterError

GRAVITY = 9.81
"""Gravitational acceleration used by both engines (m/s²)."""

OFFSETS = ("neck", "all")
GROUND_LAWS = ("viscous", "coulomb")
WALL_LAWS = ("book", "coulomb", "ratchet")
DAMPING_FORMS = ("link", "joint")
"""Where the channel's viscous damping μ_τ acts: ``"link"`` on each link's absolute rate,
−μ_τ θ̇_i (book eqs. 6.22-6.23 as printed), or ``"joint"`` on the joint rates, −Dᵀ μ_τ D θ̇ (a
joint damper: it does not resist a rigid rotation of the whole snake)."""


class FrictionWarning(UserWarning):
    """c_n ≤ c_t (or μ_n ≤ μ_t): lateral undulation cannot propel the snake."""


@dataclass(frozen=True)
class RobotParams:
    """An n-link planar snake with identical links (book Table 2.1).

    Link n is the head, link 1 the tail. ``offset`` selects where the VHC offset φ0 acts:
    ``"neck"`` (b = [0 … 0 1], book eq. 1.29, the default) or ``"all"`` (b = ones, eq. 1.27).
    """

    n: int = 10
    mass: float = 1.0
    half_length: float = 0.07
    inertia: float = 1.6e-3
    offset: str = "neck"
    torque_limit: float = 7.0

    def __post_init__(self) -> None:
        p = "robot"
        check_fields_not_nan(self, p)
        if isinstance(self.n, bool) or not isinstance(self.n, int) or self.n < 2:
            raise ParameterError(f"{p}.n", self.n, "a snake needs an integer n >= 2 links")
        positive(p, "mass", self.mass)
        positive(p, "half_length", self.half_length)
        positive(p, "inertia", self.inertia)
        positive(p, "torque_limit", self.torque_limit, allow_inf=True)
        if self.offset not in OFFSETS:
            raise ParameterError(f"{p}.offset", self.offset, f"must be one of {OFFSETS}")

    @property
    def link_length(self) -> float:
        """Full link length 2l (m)."""
        return 2.0 * self.half_length


def channel_robot(n: int = 10, **kw: object) -> RobotParams:
    """The channel robot of book Table 6.1 (l = b = 0.1 m, J = 0.0026 kg m², no torque limit)."""
    base: dict[str, object] = dict(
        n=n, mass=1.0, half_length=0.1, inertia=0.0026, torque_limit=math.inf
    )
    base.update(kw)
    return RobotParams(**base)  # type: ignore[arg-type]


@dataclass(frozen=True)
class GroundFriction:
    """Anisotropic ground friction of the planar model (book eqs. 1.6-1.7; the Coulomb ellipse is
    the project's MuJoCo-matched law).

    ``law="viscous"`` uses (ct, cn) in N s/m (book eqs. 1.6-1.7); ``law="coulomb"`` uses the
    friction ellipse with (mu_t, mu_n), normal load m g per link and regularization eps_v.
    """

    law: str = "viscous"
    ct: float = 0.5
    cn: float = 3.0
    mu_t: float = 0.1
    mu_n: float = 0.6
    eps_v: float = 1e-4

    def __post_init__(self) -> None:
        p = "friction"
        check_fields_not_nan(self, p)
        if self.law not in GROUND_LAWS:
            raise ParameterError(f"{p}.law", self.law, f"must be one of {GROUND_LAWS}")
        for name in ("ct", "cn", "mu_t", "mu_n"):
            nonnegative(p, name, getattr(self, name))
        positive(p, "eps_v", self.eps_v)
        t, nrm = (self.ct, self.cn) if self.law == "viscous" else (self.mu_t, self.mu_n)
        if nrm <= t:
            warnings.warn(
                f"{p}: normal coefficient {nrm} <= tangential {t}: the snake cannot propel "
                "by lateral undulation",
                FrictionWarning,
                stacklevel=3,
            )

    def coefficients(self) -> tuple[float, float]:
        """The (tangential, normal) pair the active law uses."""
        return (self.ct, self.cn) if self.law == "viscous" else (self.mu_t, self.mu_n)


@dataclass(frozen=True)
class ChannelParams:
    """Channel, link-ellipse and wall-contact parameters of book Table 6.1 (eqs. 6.8-6.10)."""

    a: float = 0.02
    b: float = 0.1
    width: float = 0.15
    modulus: float = 0.05e6
    poisson: float = 0.49
    r_rub: float = 1e-3
    mu_fric: float = 0.5
    mu_tau: float = 0.4
    k_con: float = 1000.0
    k_fric: float = 150.0
    wall_law: str = "book"
    eps_slip: float = 1e-4
    damping: str = "link"

    def __post_init__(self) -> None:
        p = "channel"
        check_fields_not_nan(self, p)
        for name in ("a", "b", "width", "modulus", "r_rub", "k_con", "k_fric", "eps_slip"):
            positive(p, name, getattr(self, name))
        nonnegative(p, "mu_fric", self.mu_fric)
        nonnegative(p, "mu_tau", self.mu_tau)
        if not (0.0 <= self.poisson < 0.5):
            raise ParameterError(f"{p}.poisson", self.poisson, "must lie in [0, 0.5)")
        if self.a > self.b:
            raise ParameterError(f"{p}.a", self.a, f"semi-minor axis exceeds semi-major b = {self.b}")
        if self.width <= 2 * self.a:
            raise ParameterError(
                f"{p}.width", self.width, f"channel must be wider than a link (2a = {2 * self.a})"
            )
        if self.wall_law not in WALL_LAWS:
            raise ParameterError(f"{p}.wall_law", self.wall_law, f"must be one of {WALL_LAWS}")
        if self.damping not in DAMPING_FORMS:
            raise ParameterError(f"{p}.damping", self.damping, f"must be one of {DAMPING_FORMS}")

    @property
    def e_star(self) -> float:
        """Effective modulus E* = E_rub / (1 − ν²) of a rubber link on a rigid wall (Pa)."""
        return self.modulus / (1.0 - self.poisson**2)

    @property
    def curvature_radius(self) -> float:
        """Contact radius of curvature R = b²/a used by the book (m)."""
        return self.b**2 / self.a

    @property
    def hertz_coefficient(self) -> float:
        """c in P(δ) = c δ^{3/2}, c = (4/3) E* sqrt(R) (N/m^{3/2})."""
        return 4.0 / 3.0 * self.e_star * math.sqrt(self.curvature_radius)


@dataclass(frozen=True)
class GaitParams:
    """Serpenoid gait Φ_i(λ) = α sin(λ + (i−1)δ) (book eq. 1.28)."""

    alpha: float = math.radians(30.0)
    delta: float = math.radians(72.0)

    def __post_init__(self) -> None:
        check_fields_not_nan(self, "gait")


BOOK_CHANNEL = ChannelParams()

__all__ = [
    "BOOK_CHANNEL",
    "ChannelParams",
    "DAMPING_FORMS",
    "FrictionWarning",
    "GRAVITY",
    "GaitParams",
    "GroundFriction",
    "RobotParams",
    "channel_robot",
]
