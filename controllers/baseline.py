"""C1: the state-of-the-art maneuvering controller (book §1.5-1.6; Mohammadi et al. 2016).

Three laws on the nominal (viscous) model, spec 30 "C1"::

    body shape (1.31):  τ = (D M⁻¹ Dᵀ)⁻¹ [ −D M⁻¹ (W θ̇² + l SCθᵀ f̂_R) + Φ'' λ̇² + Φ' u_λ + b u_φ0
                                            − K_P h − K_D ḣ ]
    head angle (1.40):  u_φ0 = −(θ̃̇_n + k_n θ̃_n) / (ε ψ3) − k1 φ0 − k2 φ̇0
    velocity   (1.45):  u_λ  = −K_z (λ̇ + K_λ ṽ_t) − K_λ (f2 − v̇_ref)

Table 2.3 gains (with the lost ε row read as 0.1). ``f2_form`` chooses how f2 = v̇_t is
evaluated: ``"manifold"`` uses the book's eq. 1.37 with Ψ4…ψ7 and the compensator rates
(λ̇, φ̇0) (the constraint system, valid on h = 0), ``"state"`` uses p̈ = (1/nm) Eᵀ f̂_R at the
measured state. Both agree on the manifold.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.base import Compensator, ControlContext, ControlOutput, Controller, Measurement
from snake_mj.analytic import PlanarModel, Serpenoid, body_shape_torque, constraint_terms
from snake_mj.analytic.constraint import ConstraintTerms
from snake_mj.params import GroundFriction


@dataclass(frozen=True)
class BaselineParams:
    """Scenario keys of C1 (book Table 2.3) and its nominal friction (Table 2.2)."""

    KP: float = 10.0
    KD: float = 10.0
    eps: float = 0.1
    kn: float = 10.0
    k1: float = 1.0
    k2: float = 1.0
    Kz: float = 30.0
    Klam: float = 12.0
    nominal_ct: float = 1.0
    nominal_cn: float = 4.0
    nominal_law: str = "viscous"
    f2_form: str = "manifold"

    def __post_init__(self) -> None:
        if self.f2_form not in ("manifold", "state"):
            raise ValueError(f"controller.f2_form = {self.f2_form!r}: must be 'manifold' or 'state'")
        if self.nominal_law not in ("viscous", "coulomb"):
            raise ValueError(f"controller.nominal_law = {self.nominal_law!r}: must be 'viscous' or 'coulomb'")
        if self.eps <= 0:
            raise ValueError(f"controller.eps = {self.eps!r}: must be > 0")


def f2_of(terms: ConstraintTerms, form: str, p_dot: np.ndarray, theta_n_dot: float, theta_n: float,
          comp: Compensator) -> float:
    """f2 = v̇_t (book eq. 1.37) in the chosen form (see the module docstring)."""
    if form == "manifold" and terms.Psi4 is not None:
        p_ddot = terms.Psi4 @ p_dot + terms.psi5 * theta_n_dot + terms.psi6 * comp.lam_dot + terms.psi7 * comp.phi0_dot
        u = np.array([np.cos(theta_n), np.sin(theta_n)])
        return float(theta_n_dot * terms.vn + u @ p_ddot)
    return terms.f2


def c1_law(ctx: ControlContext, comp: Compensator, terms: ConstraintTerms, ops, meas: Measurement, f2: float,
           eps: float, kn: float, k1: float, k2: float, Kz: float, Klam: float, KP: float, KD: float) -> ControlOutput:
    """The three C1 laws (eqs. 1.31, 1.40, 1.45) on evaluated constraint terms; advances ``comp``.

    Shared by C1 and C8 (which differ only in the nominal loads inside ``terms`` and in f2).
    """
    th_err = float(meas.theta[-1] - ctx.heading_ref)
    th_err_dot = float(meas.theta_dot[-1])  # θ_ref constant
    vt_err = terms.vt - ctx.speed_ref
    u_phi0 = -(th_err_dot + kn * th_err) / (eps * terms.psi3) - k1 * comp.phi0 - k2 * comp.phi0_dot
    u_lam = -Kz * (comp.lam_dot + Klam * vt_err) - Klam * f2  # v̇_ref = 0
    tau = body_shape_torque(terms, ops, comp.lam_dot, u_lam, u_phi0, KP, KD)
    signals = dict(u_lam=u_lam, u_phi0=u_phi0, lam=comp.lam, lam_dot=comp.lam_dot, phi0=comp.phi0,
                   phi0_dot=comp.phi0_dot, h=terms.h, head_angle_error=th_err, vt_error=vt_err, psi3=terms.psi3)
    comp.advance(u_lam, u_phi0, ctx.control_dt)
    return ControlOutput(tau=tau, signals=signals)


class BaselineController(Controller):
    """C1 (see the module docstring)."""

    kind = "baseline"
    Params = BaselineParams

    def __init__(self, ctx: ControlContext, params: BaselineParams | None = None) -> None:
        p = params or BaselineParams()
        law = p.nominal_law
        fr = GroundFriction(law=law, ct=p.nominal_ct, cn=p.nominal_cn, mu_t=p.nominal_ct, mu_n=p.nominal_cn)
        self.model = PlanarModel(ctx.robot, fr)
        self.gait = Serpenoid(ctx.gait.alpha, ctx.gait.delta, ctx.robot.n)
        self.comp = Compensator()
        super().__init__(ctx, p)

    def reset(self) -> None:
        self.comp = Compensator()

    def terms(self, meas: Measurement) -> ConstraintTerms:
        c = self.comp
        return constraint_terms(self.model, self.gait, meas.theta, meas.theta_dot, meas.p_dot,
                                c.lam, c.lam_dot, c.phi0, c.phi0_dot)

    def step(self, meas: Measurement) -> ControlOutput:
        p, c = self.params, self.comp
        t = self.terms(meas)
        f2 = f2_of(t, p.f2_form, meas.p_dot, float(meas.theta_dot[-1]), float(meas.theta[-1]), c)
        return c1_law(self.ctx, c, t, self.model.ops, meas, f2, p.eps, p.kn, p.k1, p.k2, p.Kz, p.Klam, p.KP, p.KD)
