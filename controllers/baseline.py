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

from controllers.base import (
    COMPENSATOR_SIGNALS,
    F2_FORMS,
    Compensator,
    ControlContext,
    Controller,
    bind_step,
    require,
    require_signs,
)
from controllers.laws import (
    EMPTY_LOADS,
    BodyShapeGains,
    FusedC1,
    HeadingGains,
    VelocityGains,
    c1_compiled_law,
    c1_step,
    f2_of,
    loop_bounds,
)
from snake_mj.analytic import PlanarModel, Serpenoid
from snake_mj.analytic.constraint import ConstraintTerms
from snake_mj.analytic.kernels import kernels
from snake_mj.backend import choose
from snake_mj.params import GroundFriction
from snake_mj.protocol import CompiledLaw, ControlOutput, Measurement
from snake_mj.tunable import gains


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


class BaselineController(Controller):
    """C1 (see the module docstring)."""

    kind = "baseline"
    kernel_family = "c1_kernel"  # controllers/_c1_kernel.py
    Params = BaselineParams
    signals = COMPENSATOR_SIGNALS
    tunable = gains("KP", "KD", "eps", "kn", "k1", "k2", "Kz", "Klam")
    speed_gain = "Klam"  # u_λ = −K_z (λ̇ + K_λ ṽ_t) − …, eq. 1.45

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
        self._want_psi = self.model.law == "viscous" and self.model.contact_s is None
        self._manifold = p.f2_form == "manifold"
        self._step = choose(ctx.kernels, lambda: self._bind_compiled(p, ctx.control_dt), lambda: self._step_reference)
        bind_step(self, BaselineController, self._step)
        super().__init__(ctx, p)

    def _bind_compiled(self, p: BaselineParams, dt: float):
        self._fused = FusedC1.c1(self.model, self.gait, p.heading, p.velocity, p.body, dt)
        return self._step_compiled

    def reset(self) -> None:
        self.comp = Compensator()

    def terms(self, meas: Measurement) -> ConstraintTerms:
        c = self.comp
        return self.kernel_set.constraint_terms(self.model, self.gait, meas.theta, meas.theta_dot, meas.p_dot,
                                       c.lam, c.lam_dot, c.phi0, c.phi0_dot)

    def step(self, meas: Measurement) -> ControlOutput:
        return self._step(meas)

    def compiled_law(self) -> CompiledLaw | None:
        """The three laws of :meth:`_step_compiled` for the loop's compiled blocks (C1 itself, on
        the numba kernels; None otherwise)."""
        if type(self) is not BaselineController or vars(self).get("step") != getattr(self, "_step_compiled", None) \
                or not hasattr(self, "_fused"):
            return None
        return c1_compiled_law(self, self._fused, self._want_psi, self._manifold)

    def _step_compiled(self, meas: Measurement) -> ControlOutput:
        """The three laws in one compiled call (:class:`controllers.laws.FusedC1`)."""
        return self._fused(meas, self.comp, EMPTY_LOADS, self._want_psi, self._manifold)

    def _step_reference(self, meas: Measurement) -> ControlOutput:
        """The three laws of :mod:`controllers.laws` on the kernel set's nominal terms."""
        p, c = self.params, self.comp
        t = self.terms(meas)
        f2 = f2_of(t, p.f2_form, meas.p_dot, float(meas.theta_dot[-1]), float(meas.theta[-1]), c)
        return c1_step(*self._gains, self.ctx.control_dt, c, t, self.model.ops, meas, f2,
                       torque=self.kernel_set.body_shape_torque)
