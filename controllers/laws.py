"""The three laws of the book's VHC controllers, each with its own gains (book §1.5-1.6).

C1 (:mod:`controllers.baseline`) and C8 (:mod:`controllers.channel_baseline`) compose them; the
robust controllers of chapters 2-6 reuse the pieces they keep (e.g. the body-shape law with a
sliding-mode or time-delay term in place of the head-angle loop)::

    head angle (1.40):  u_φ0 = −(θ̃̇_n + k_n θ̃_n) / (ε ψ3) − k1 φ0 − k2 φ̇0
    velocity   (1.45):  u_λ  = −K_z (λ̇ + K_λ ṽ_t) − K_λ (f2 − v̇_ref)
    body shape (1.31):  τ = (D M⁻¹ Dᵀ)⁻¹ [ −D M⁻¹ bias + Φ'' λ̇² + Φ' u_λ + b u_φ0 − K_P h − K_D ḣ ]

with θ̃_n = θ_n − θ_ref, θ̃̇_n = θ̇_n − θ̇_ref, ṽ_t = v_t − v_ref.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from controllers.base import Compensator, require
from snake_mj.analytic.constraint import ConstraintTerms, body_shape_torque
from snake_mj.analytic.operators import Operators
from snake_mj.search_space import Bound, sampled_data_bound


@dataclass(frozen=True)
class HeadingGains:
    """Gains of the head-angle law (1.40): ε (singular-perturbation parameter, > 0), k_n (1/s),
    k1 (1/s²), k2 (1/s) of the offset compensator."""

    eps: float
    kn: float
    k1: float
    k2: float

    def __post_init__(self) -> None:
        require("eps", self.eps > 0, self.eps, "must be > 0")


@dataclass(frozen=True)
class VelocityGains:
    """Gains of the velocity law (1.45): K_z (1/s), K_λ (rad/m)."""

    Kz: float
    Klam: float


@dataclass(frozen=True)
class BodyShapeGains:
    """Gains of the body-shape law (1.31): K_P (1/s²), K_D (1/s), scalars times I."""

    KP: float
    KD: float


def head_angle_law(g: HeadingGains, comp: Compensator, psi3: float, th_err: float, th_err_dot: float) -> float:
    """u_φ0 of book eq. 1.40."""
    return -(th_err_dot + g.kn * th_err) / (g.eps * psi3) - g.k1 * comp.phi0 - g.k2 * comp.phi0_dot


def velocity_law(g: VelocityGains, comp: Compensator, vt_err: float, f2: float, speed_dot_ref: float) -> float:
    """u_λ of book eq. 1.45 (f2 = v̇_t of eq. 1.37)."""
    return -g.Kz * (comp.lam_dot + g.Klam * vt_err) - g.Klam * (f2 - speed_dot_ref)


def body_shape_law(g: BodyShapeGains, terms: ConstraintTerms, ops: Operators, comp: Compensator, u_lam: float,
                   u_phi0: float, *, torque: Callable = body_shape_torque) -> np.ndarray:
    """τ of book eq. 1.31: ḧ = −K_P h − K_D ḣ on the nominal model (``torque``: the numpy or the
    compiled implementation of :func:`snake_mj.analytic.constraint.body_shape_torque`)."""
    return torque(terms, ops, comp.lam_dot, u_lam, u_phi0, KP=g.KP, KD=g.KD)


def loop_bounds(control_dt: float, *keys: str) -> dict[str, Bound]:
    """The sampled-data bound K·Te < 2 on the damping or first-order gains of loops that a law
    closes on its nominal model with the input held over Te: the body shape's K_D (1.31 inverts
    the nominal inertia, so ḧ + K_D ḣ + K_P h = 0 and Jury's test of its held-input
    discretization needs K_D Te < 2), the velocity loop's K_z (1.45: first order in λ̇ + K_λ ṽ_t),
    and the same roles in the other laws (TDC's K, the flat outputs' K_a1, K_n1, K_{n+1})."""
    return sampled_data_bound(control_dt, *keys, what=" (held input over Te)")


__all__ = ["BodyShapeGains", "HeadingGains", "VelocityGains", "body_shape_law", "head_angle_law", "loop_bounds",
           "velocity_law"]
