"""C2 sliding-mode control (book §2.3) and C3 adaptive sliding-mode control (book §2.4).

The head-angle and velocity loops of C1 are replaced by one sliding surface (book eqs. 2.10-2.15)::

    σ   = [ θ̃̇_n + K_n θ̃_n ;  λ̇ + K_v ṽ_t ]
    σ̇   = f_σ + g_σ [u_λ; u_φ0],   f_σ = [ ψ1 − θ̈_ref + K_n θ̃̇_n ;  K_v (f2 − v̇_ref) ],
    g_σ = [[ψ2, ψ3], [1, 0]]  (det = −ψ3 ≠ 0)
    [u_λ; u_φ0] = −g_σ⁻¹ ( f_σ + η sign(σ) )          ⇒ σ̇ = −η sign(σ) on the exact nominal model

and τ comes from C1's body-shape law (1.31) with these inputs. Table 2.3: K_n = 1, K_v = 12,
η = 12, K_P = K_D = 10; nominal ĉ_t = 1, ĉ_n = 4 (Table 2.2). An optional boundary layer replaces
sign(σ) by sat(σ/φ_b) (``boundary_layer`` = φ_b; 0, the book's form, by default).

C3 makes η adaptive (book eq. 2.34, Plestan et al.)::

    η̇ = η̄ ‖σ‖ sign(‖σ‖ − ε_η)   if η > μ,        η̇ = μ   if η ≤ μ,        ε_η = 4 η Te

integrated with the period's η̇ held (explicit Euler: the law is discontinuous). Table 2.4:
μ = 1.5, η̄ = 0.5. The book does not give η(0); the project's default is η(0) = μ = 1.5, the
law's lower bound (see the README's modelling decisions: η(0) decides the result).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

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
    body_shape_law,
    c1_compiled_law,
    f2_of,
    loop_bounds,
)
from snake_mj.analytic import PlanarModel, Serpenoid
from snake_mj.analytic.constraint import ConstraintTerms
from snake_mj.analytic.kernels import kernels
from snake_mj.backend import choose
from snake_mj.params import GroundFriction
from snake_mj.protocol import CompiledLaw, ControlOutput, Measurement, Signal
from snake_mj.tunable import gains


@dataclass(frozen=True)
class _SlidingParams:
    """Keys common to C2 and C3 (book Table 2.3 gains, Table 2.2 nominal friction).

    Attributes:
        KP: K_P (1/s²), body-shape proportional gain (times I), Table 2.3: 10.
        KD: K_D (1/s), body-shape derivative gain (times I), Table 2.3: 10.
        Kn: K_n (1/s), head-angle surface slope, Table 2.3: 1.
        Kv: K_v (rad/m), velocity surface slope, Table 2.3: 12.
        boundary_layer: φ_b (σ units), 0 = sign(σ) (the book), > 0 = sat(σ/φ_b).
        nominal_ct, nominal_cn: ĉ_t, ĉ_n (N s/m), nominal viscous friction, Table 2.2: 1, 4.
        f2_form: "manifold" (eq. 1.37) or "state" (p̈ of the nominal model at the state).
    """

    KP: float = 10.0
    KD: float = 10.0
    Kn: float = 1.0
    Kv: float = 12.0
    boundary_layer: float = 0.0
    nominal_ct: float = 1.0
    nominal_cn: float = 4.0
    f2_form: str = "manifold"

    def __post_init__(self) -> None:
        require("boundary_layer", self.boundary_layer >= 0, self.boundary_layer, "must be >= 0 (0: sign)")
        require_signs(self, positive=("KP", "KD", "Kn", "Kv"), nonnegative=("nominal_ct", "nominal_cn"))
        require("f2_form", self.f2_form in F2_FORMS, self.f2_form, "must be 'manifold' or 'state'")


@dataclass(frozen=True)
class SMCParams(_SlidingParams):
    """Scenario keys of C2: the common keys and η (switching gain, 1/s² on σ̇, Table 2.3: 12, ≥ 0)."""

    eta: float = 12.0

    def __post_init__(self) -> None:
        super().__post_init__()
        require("eta", self.eta >= 0, self.eta, "the switching gain must be >= 0")


@dataclass(frozen=True)
class ASMCParams(_SlidingParams):
    """Scenario keys of C3: the common keys and the adaptation law (book Table 2.4).

    Attributes:
        eta0: η(0) (1/s²), not given by the book; default μ (the law's lower bound).
        mu: μ (1/s²), lower bound and rate of the lower branch, Table 2.4: 1.5; > 0.
        eta_bar: η̄ (-), adaptation rate, Table 2.4: 0.5; ≥ 0.
    """

    eta0: float = 1.5
    mu: float = 1.5
    eta_bar: float = 0.5

    def __post_init__(self) -> None:
        super().__post_init__()
        require("eta0", self.eta0 >= 0, self.eta0, "must be >= 0")
        require("mu", self.mu > 0, self.mu, "must be > 0")
        require("eta_bar", self.eta_bar >= 0, self.eta_bar, "must be >= 0")


def sliding_surface(meas: Measurement, terms: ConstraintTerms, comp: Compensator, f2: float, Kn: float,
                    Kv: float) -> tuple[np.ndarray, np.ndarray]:
    """σ and f_σ of book eqs. 2.10-2.12 (σ̇ = f_σ + g_σ u)."""
    ref = meas.reference
    th_err = float(meas.theta[-1] - ref.heading)
    th_err_dot = float(meas.theta_dot[-1] - ref.heading_dot)
    vt_err = terms.vt - ref.speed
    sigma = np.array([th_err_dot + Kn * th_err, comp.lam_dot + Kv * vt_err])
    f_sigma = np.array([terms.psi1 - ref.heading_ddot + Kn * th_err_dot, Kv * (f2 - ref.speed_dot)])
    return sigma, f_sigma


def switching(sigma: np.ndarray, boundary_layer: float) -> np.ndarray:
    """sign(σ), or sat(σ/φ_b) with a boundary layer φ_b > 0."""
    if boundary_layer > 0:
        return np.clip(sigma / boundary_layer, -1.0, 1.0)
    return np.sign(sigma)


def smc_inputs(g_sigma: np.ndarray, f_sigma: np.ndarray, eta: float, sw: np.ndarray) -> np.ndarray:
    """[u_λ; u_φ0] = −g_σ⁻¹ (f_σ + η sw) (book eq. 2.15)."""
    return -np.linalg.solve(g_sigma, f_sigma + eta * sw)


def asmc_rate(eta: float, sigma_norm: float, mu: float, eta_bar: float, dt: float) -> float:
    """η̇ of book eq. 2.34 with ε_η = 4 η Te."""
    if eta > mu:
        x = sigma_norm - 4.0 * eta * dt
        sign = 1.0 if x > 0 else (-1.0 if x < 0 else (0.0 if x == 0 else math.nan))  # = np.sign(x), without its call
        return eta_bar * sigma_norm * sign
    return mu


SMC_SIGNALS = COMPENSATOR_SIGNALS + (
    Signal("sigma", "-", "‖σ‖", plot=True, figure="sliding_surface", logy=True),
    Signal("eta", "1/s²", "η (switching gain)", plot=True, figure="gain_eta", summary=("final", "max", "mean")),
)


class SMCController(Controller):
    """C2 (see the module docstring)."""

    kind = "smc"
    kernel_family = "c1_kernel"  # controllers/_c1_kernel.py
    Params = SMCParams
    signals = SMC_SIGNALS
    tunable = gains("KP", "KD", "Kn", "Kv", "eta")
    speed_gain = "Kv"  # σ₂ = λ̇ + K_v ṽ_t, the velocity row of the sliding surface (module docstring)

    @classmethod
    def stability_bounds(cls, ctx: ControlContext, values: dict) -> dict:
        return loop_bounds(ctx.control_dt, "KD")

    def __init__(self, ctx: ControlContext, params: SMCParams | None = None) -> None:
        p = params or self.Params()
        fr = GroundFriction(ct=p.nominal_ct, cn=p.nominal_cn)
        self.model = PlanarModel(ctx.robot, fr)
        self.gait = Serpenoid(ctx.gait.alpha, ctx.gait.delta, ctx.robot.n)
        self.kernel_set = kernels(ctx.kernels)
        self.body = BodyShapeGains(p.KP, p.KD)
        self.comp = Compensator()
        self._manifold = p.f2_form == "manifold"
        self._step = choose(ctx.kernels, lambda: self._bind_compiled(p, ctx.control_dt), lambda: self._step_reference)
        bind_step(self, SMCController, self._step)
        super().__init__(ctx, p)

    def _bind_compiled(self, p: SMCParams, dt: float):
        self._fused = FusedC1(self.model, self.gait, [p.Kn, p.Kv, 0.0, p.boundary_layer, 0.0, 0.0, p.KP, p.KD], dt)
        self._fused.mode = 1
        return self._step_compiled

    def reset(self) -> None:
        self.comp = Compensator()

    def gain(self) -> float:
        """The switching gain of this period (constant for C2, the adaptive state for C3)."""
        return self.params.eta  # type: ignore[attr-defined]

    def step(self, meas: Measurement) -> ControlOutput:
        return self._step(meas)

    def compiled_law(self) -> CompiledLaw | None:
        """The sliding-mode law of :meth:`_step_compiled` for the loop's compiled blocks (C2 and C3
        themselves, on the numba kernels; None otherwise, a subclass included)."""
        adaptive = type(self) is ASMCController
        if not (adaptive or type(self) is SMCController) or not hasattr(self, "_fused") \
                or vars(self).get("step") != self._step_compiled:
            return None
        p = self.params
        return c1_compiled_law(self, self._fused, True, self._manifold, (p.mu, p.eta_bar) if adaptive else None)

    def _step_compiled(self, meas: Measurement) -> ControlOutput:
        """The same laws in one compiled call (:class:`controllers.laws.FusedC1`, its sliding-mode form)."""
        self._fused.set_eta(self.gain())
        out = self._fused(meas, self.comp, EMPTY_LOADS, True, self._manifold)
        self.after_step(out.signals["sigma"])
        return out

    def _step_reference(self, meas: Measurement) -> ControlOutput:
        p, c = self.params, self.comp
        t = self.kernel_set.constraint_terms(self.model, self.gait, meas.theta, meas.theta_dot, meas.p_dot,
                                    c.lam, c.lam_dot, c.phi0, c.phi0_dot)
        f2 = f2_of(t, p.f2_form, meas.p_dot, float(meas.theta_dot[-1]), float(meas.theta[-1]), c)
        sigma, f_sigma = sliding_surface(meas, t, c, f2, p.Kn, p.Kv)
        eta = self.gain()
        u_lam, u_phi0 = smc_inputs(t.g_sigma, f_sigma, eta, switching(sigma, p.boundary_layer))
        tau = body_shape_law(self.body, t, self.model.ops, c, u_lam, u_phi0, torque=self.kernel_set.body_shape_torque)
        signals = dict(u_lam=u_lam, u_phi0=u_phi0, lam=c.lam, lam_dot=c.lam_dot, phi0=c.phi0, phi0_dot=c.phi0_dot,
                       h=t.h, psi3=t.psi3, sigma=sigma, eta=eta)
        c.advance(u_lam, u_phi0, self.ctx.control_dt)
        self.after_step(sigma)
        return ControlOutput(tau=tau, signals=signals)

    def after_step(self, sigma: np.ndarray) -> None:
        """Advance adaptive states over the period (none for C2)."""


class ASMCController(SMCController):
    """C3 (see the module docstring)."""

    kind = "asmc"
    Params = ASMCParams
    tunable = gains("KP", "KD", "Kn", "Kv", "eta0", "mu", "eta_bar")

    def reset(self) -> None:
        super().reset()
        self.eta = float(self.params.eta0)

    def gain(self) -> float:
        return self.eta

    def after_step(self, sigma: np.ndarray) -> None:
        p = self.params
        s1, s2 = sigma.tolist()
        norm = math.sqrt(s1 * s1 + s2 * s2)  # = np.linalg.norm(σ) (sqrt of σ·σ) without its call overhead
        self.eta += asmc_rate(self.eta, norm, p.mu, p.eta_bar, self.ctx.control_dt) * self.ctx.control_dt


__all__ = ["ASMCController", "ASMCParams", "SMCController", "SMCParams", "asmc_rate", "sliding_surface",
           "smc_inputs", "switching"]
