"""C1: the state-of-the-art maneuvering controller (book §1.5-1.6; Mohammadi et al. 2016).

The three laws of :mod:`controllers.laws` on the nominal (viscous) model: body shape (1.31),
head angle (1.40), velocity (1.45). Table 2.3 gains; the extracted text of Table 2.3 lost the
ε row, and ε = 0.1 is the project's reading (it reproduces the book's Fig. 2.4; see the README's
modelling decisions). ``f2_form`` chooses how f2 = v̇_t is evaluated: ``"manifold"`` uses the
book's eq. 1.37 with Ψ4…ψ7 and the compensator rates (λ̇, φ̇0) (the constraint system, valid on
h = 0), ``"state"`` uses p̈ = (1/nm) Eᵀ f̂_R at the measured state. Both agree on the manifold.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.base import (
    COMPENSATOR_SIGNALS,
    F2_FORMS,
    Compensator,
    ControlContext,
    Controller,
    ReferenceVector,
    require,
    require_signs,
)
from controllers.laws import (
    BodyShapeGains,
    HeadingGains,
    VelocityGains,
    body_shape_law,
    head_angle_law,
    loop_bounds,
    velocity_law,
)
from snake_mj.analytic import PlanarModel, Serpenoid, body_shape_torque
from snake_mj.analytic.constraint import ConstraintTerms
from snake_mj.analytic.kernels import kernels
from snake_mj.params import GroundFriction
from snake_mj.protocol import ControlOutput, Measurement
from snake_mj.search_space import gains


@dataclass(frozen=True)
class BaselineParams:
    """Scenario keys of C1 (book Table 2.3 gains, Table 2.2 nominal friction).

    Attributes:
        KP: K_P (1/s²), body-shape proportional gain (times I), Table 2.3: 10.
        KD: K_D (1/s), body-shape derivative gain (times I), Table 2.3: 10.
        eps: ε (-), singular-perturbation parameter of the head-angle law, 0.1 (row lost in the
            text; the project's reading).
        kn: k_n (1/s), head-angle error gain, Table 2.3: 10.
        k1: k1 (1/s²), offset compensator stiffness, Table 2.3: 1.
        k2: k2 (1/s), offset compensator damping, Table 2.3: 1.
        Kz: K_z (1/s), velocity law gain, Table 2.3: 30.
        Klam: K_λ (rad/m), velocity error gain, Table 2.3: 12.
        nominal_ct, nominal_cn: ĉ_t, ĉ_n (N s/m), the nominal model's friction, Table 2.2: 1, 4.
        nominal_law: "viscous" (the book's) or "coulomb" (nominal μ = ĉ).
        f2_form: "manifold" (eq. 1.37) or "state" (see the module docstring).
    """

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
        require("f2_form", self.f2_form in F2_FORMS, self.f2_form, "must be 'manifold' or 'state'")
        if self.nominal_law not in ("viscous", "coulomb"):
            raise ValueError(f"controller.nominal_law = {self.nominal_law!r}: must be 'viscous' or 'coulomb'")
        HeadingGains(self.eps, self.kn, self.k1, self.k2)  # validates ε > 0
        # Hurwitz error dynamics (eqs. 1.31, 1.40, 1.45) and a nominal friction of the right sign
        require_signs(self, positive=("KP", "KD", "kn", "k1", "k2", "Kz", "Klam"),
                      nonnegative=("nominal_ct", "nominal_cn"))

    @property
    def heading(self) -> HeadingGains:
        return HeadingGains(self.eps, self.kn, self.k1, self.k2)

    @property
    def velocity(self) -> VelocityGains:
        return VelocityGains(self.Kz, self.Klam)

    @property
    def body(self) -> BodyShapeGains:
        return BodyShapeGains(self.KP, self.KD)


def f2_of(terms: ConstraintTerms, form: str, p_dot: np.ndarray, theta_n_dot: float, theta_n: float,
          comp: Compensator) -> float:
    """f2 = v̇_t (book eq. 1.37) in the chosen form (see the module docstring)."""
    if form == "manifold" and terms.Psi4 is not None:
        p_ddot = terms.Psi4 @ p_dot + terms.psi5 * theta_n_dot + terms.psi6 * comp.lam_dot + terms.psi7 * comp.phi0_dot
        u = np.array([np.cos(theta_n), np.sin(theta_n)])
        return float(theta_n_dot * terms.vn + u @ p_ddot)
    return terms.f2


def c1_step(heading: HeadingGains, velocity: VelocityGains, body: BodyShapeGains, dt: float, comp: Compensator,
            terms: ConstraintTerms, ops, meas: Measurement, f2: float, *, torque=body_shape_torque) -> ControlOutput:
    """One period of C1's three laws on evaluated constraint terms; advances ``comp``.

    Shared by C1 and C8 (which differ only in the nominal loads inside ``terms`` and in f2).
    """
    ref = meas.reference
    th_err = float(meas.theta[-1] - ref.heading)
    th_err_dot = float(meas.theta_dot[-1] - ref.heading_dot)
    vt_err = terms.vt - ref.speed
    u_phi0 = head_angle_law(heading, comp, terms.psi3, th_err, th_err_dot)
    u_lam = velocity_law(velocity, comp, vt_err, f2, ref.speed_dot)
    tau = body_shape_law(body, terms, ops, comp, u_lam, u_phi0, torque=torque)
    signals = dict(u_lam=u_lam, u_phi0=u_phi0, lam=comp.lam, lam_dot=comp.lam_dot, phi0=comp.phi0,
                   phi0_dot=comp.phi0_dot, h=terms.h, psi3=terms.psi3)
    comp.advance(u_lam, u_phi0, dt)
    return ControlOutput(tau=tau, signals=signals)


_EMPTY = np.empty(0)


class FusedC1:
    """A VHC controller's step through :func:`controllers._c1_kernel.c1_kernel` (``kernels =
    "numba"``): C1 (ground friction of the nominal model), C8 (the channel's nominal loads passed
    in) and, with ``mode = 1``, the sliding-mode law of C2/C3 (its switching gain η set by
    :meth:`set_eta`)."""

    mode = 0

    def __init__(self, model, gait: Serpenoid, gains: np.ndarray, dt: float) -> None:
        from controllers._c1_kernel import GAINS, c1_kernel, c1_params
        from snake_mj.analytic import fast

        self.kernel = c1_kernel
        prep = fast.prepare(model)
        gains = np.asarray(gains, dtype=float)
        self.prm = c1_params(prep.coef[0], prep.coef[1], float(gait.alpha), float(gait.delta), float(dt), gains,
                             model.ops.b, prep.cst)
        self.gains = self.prm[GAINS]  # a view: the kernel reads the gains from prm
        self.dt = dt
        self._nj = model.n - 1
        self._ref = ReferenceVector()  # the kernel's reference input
        self._eta = float(self.gains[2])

    def set_eta(self, eta: float) -> None:
        """The sliding-mode switching gain η of this period (mode 1)."""
        self.gains[2] = eta
        self._eta = float(eta)

    @classmethod
    def c1(cls, model, gait: Serpenoid, heading: HeadingGains, velocity: VelocityGains, body: BodyShapeGains,
           dt: float) -> FusedC1:
        return cls(model, gait, [heading.eps, heading.kn, heading.k1, heading.k2, velocity.Kz, velocity.Klam,
                                 body.KP, body.KD], dt)

    def __call__(self, meas: Measurement, c: Compensator, loads: np.ndarray, want_psi: bool,
                 manifold_f2: bool) -> ControlOutput:
        ref = self._ref.fill(meas.reference)
        lam, lam_dot, phi0, phi0_dot = c.lam, c.lam_dot, c.phi0, c.phi0_dot
        nj = self._nj
        tau, h = np.empty(nj), np.empty(nj)
        # the kernel also advances the compensator (Compensator.advance's operations)
        u_lam, u_phi0, psi3, s1, s2, c.lam, c.lam_dot, c.phi0, c.phi0_dot = self.kernel(
            meas.theta, meas.theta_dot, meas.p_dot, self.prm, lam, lam_dot, phi0, phi0_dot, ref, loads,
            want_psi, manifold_f2, self.mode, tau, h)
        signals = {"u_lam": u_lam, "u_phi0": u_phi0, "lam": lam, "lam_dot": lam_dot, "phi0": phi0,
                   "phi0_dot": phi0_dot, "h": h, "psi3": psi3}
        if self.mode == 1:
            signals["sigma"] = np.array((s1, s2))
            signals["eta"] = self._eta
        return ControlOutput(tau, signals)


class BaselineController(Controller):
    """C1 (see the module docstring)."""

    kind = "baseline"
    kernel_family = "c1_kernel"  # controllers/_c1_kernel.py
    Params = BaselineParams
    signals = COMPENSATOR_SIGNALS
    tunable = gains("KP", "KD", "eps", "kn", "k1", "k2", "Kz", "Klam")

    @classmethod
    def stability_bounds(cls, ctx: ControlContext, values: dict) -> dict:
        return loop_bounds(ctx.control_dt, "KD", "Kz")

    def __init__(self, ctx: ControlContext, params: BaselineParams | None = None) -> None:
        p = params or BaselineParams()
        law = p.nominal_law
        fr = GroundFriction(law=law, ct=p.nominal_ct, cn=p.nominal_cn, mu_t=p.nominal_ct, mu_n=p.nominal_cn)
        self.model = PlanarModel(ctx.robot, fr)
        self.gait = Serpenoid(ctx.gait.alpha, ctx.gait.delta, ctx.robot.n)
        self.comp = Compensator()
        self._gains = (p.heading, p.velocity, p.body)
        self.kernel_set = kernels(ctx.kernels)
        self._fused = FusedC1.c1(self.model, self.gait, p.heading, p.velocity, p.body, ctx.control_dt) \
            if self.kernel_set.name == "numba" else None
        self._want_psi = self.model.law == "viscous" and self.model.contact_s is None
        self._manifold = p.f2_form == "manifold"
        super().__init__(ctx, p)

    def reset(self) -> None:
        self.comp = Compensator()

    def terms(self, meas: Measurement) -> ConstraintTerms:
        c = self.comp
        return self.kernel_set.constraint_terms(self.model, self.gait, meas.theta, meas.theta_dot, meas.p_dot,
                                       c.lam, c.lam_dot, c.phi0, c.phi0_dot)

    def step(self, meas: Measurement) -> ControlOutput:
        if self._fused is not None:
            return self._fused(meas, self.comp, _EMPTY, self._want_psi, self._manifold)
        p, c = self.params, self.comp
        t = self.terms(meas)
        f2 = f2_of(t, p.f2_form, meas.p_dot, float(meas.theta_dot[-1]), float(meas.theta[-1]), c)
        return c1_step(*self._gains, self.ctx.control_dt, c, t, self.model.ops, meas, f2,
                       torque=self.kernel_set.body_shape_torque)
