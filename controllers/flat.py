"""C6 flatness-based feedback (book §5.3-5.4), C7 flatness-based adaptive robust control (§5.5)
and C9, C7 on the channel model (ch. 6).

Flat outputs (book eqs. 5.33-5.37): ``F_t = h`` (n−1), ``F_n = θ̃_n``, ``F_{n+1} = K_v ṽ_t + λ̇``;
with ``u_F = [τ; u_φ0; u_λ]``::

    [F̈_t; F̈_n; Ḟ_{n+1}] = f_F + g_F u_F
    f_F = [ D M⁻¹ (W θ̇² + l SCθᵀ f̂_R) − Φ'' λ̇² ;  ψ1 − θ̈_ref ;  K_v (f2 − v̇_ref) ]
    g_F = [[D M⁻¹ Dᵀ, −b, −Φ'], [0ᵀ, ψ3, ψ2], [0ᵀ, 0, 1]]      (det g_F = det(D M⁻¹ Dᵀ) ψ3)

C6 (eq. 5.38) sets ``u_F = g_F⁻¹ (−f_F − [K_a2 F_t + K_a1 Ḟ_t; K_n2 F_n + K_n1 Ḟ_n; K_{n+1} F_{n+1}])``.
g_F is block upper triangular, so the solve is explicit: u_λ from the last row, u_φ0 from the
second, τ from the first, which is C1's body-shape law (1.31) with K_P = K_a2, K_D = K_a1.

The second row is exact on the VHC manifold only: the head equation (eᵀ of eq. 1.8) gives, at any
state, ``θ̈_n = ψ1 + ψ2 u_λ + ψ3 u_φ0 + c ḧ`` with ``c = −eᵀMH/eᵀMe``. Under C6 the closed loop
(5.41) is therefore ``F̈_t + K_a1 Ḟ_t + K_a2 F_t = 0`` and ``Ḟ_{n+1} + K_{n+1} F_{n+1} = 0``
exactly on the nominal model, and ``F̈_n + K_n1 Ḟ_n + K_n2 F_n = c F̈_t``, which vanishes as the
body shape reaches its VHC (``tests/test_flat.py`` checks all three). f2 = v̇_t is evaluated at
the state (``f2_form = "state"``) so that the last row is exact.

C7 (eqs. 5.45-5.54) uses the filtered outputs ``F = [Ḟ_t + K_t F_t; Ḟ_n + K_n F_n; F_{n+1}]``
(K_t = K_a1 I, K_n = K_n1), ``Ḟ = f'_F + g_F u_F`` with ``f'_F = f_F + [K_t Ḟ_t; K_n Ḟ_n; 0]``::

    u_F = ĝ_F⁻¹ ( −f̂'_F − K_F F − η0 sat(F) ),    K_F = diag(K_a2 I, K_n2, K_{n+1})     (5.52)
    sat(F) = F/‖F‖ if ‖F‖ ≥ ε_F else F/ε_F
    η̇0 = +η̄_{0,i} ‖F‖ if (η0 > 0 and FᵀḞ > 0) or η0 ≤ 0;  −½ η̄_{0,i} ‖F‖ if η0 > 0 and FᵀḞ ≤ 0  (5.54)

(i = 1 if ‖F‖ ≤ δ, else 2; Ḟ a backward difference over the last period, zero on the first step;
η0 advanced by explicit Euler). The book's extracted eq. 5.52 drops where ĝ_F⁻¹ applies; this is
its stable reading (ĝ_F⁻¹ applied to the whole bracket, as written above).

Gains: Table 5.2 (C6): K_a1 = K_a2 = K_n1 = K_n2 = 10, K_{n+1} = 30, K_v = 14, nominal ĉ = 0.5 / 3
(ch. 5.4's known system). Tables 5.3-5.4 (C7): 20, 20, 20, 20, 50, K_v = 20, ε_F = δ = 0.01,
η0(0) = 3, η̄_{0,1} = 0.1, η̄_{0,2} = 0.3. Table 6.4 (C9): 20, 20, 20, 20, 20, K_v = 30,
ε_F = δ = 0.01, η0(0) = 0.1, η̄_{0,1} = 0.05, η̄_{0,2} = 0.1, nominal channel parameters of
Table 6.3 (μ̂_τ = 0.45, Ê = 0.04 MPa, ν̂ = 0.45, μ̂_fric = 0.3), never the plant's.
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
    bind_step,
    require,
    require_signs,
)
from controllers.channel_baseline import nominal_channel
from controllers.laws import f2_of, loop_bounds
from snake_mj.analytic import ChannelModel, PlanarModel, Serpenoid
from snake_mj.analytic.constraint import ConstraintTerms
from snake_mj.analytic.kernels import kernels
from snake_mj.backend import choose
from snake_mj.params import ChannelParams, GroundFriction
from snake_mj.protocol import CompiledLaw, ControlOutput, Measurement, Signal
from snake_mj.tunable import gains

_GAINS = ("Ka1", "Ka2", "Kn1", "Kn2", "Kn_plus_1", "Kv")
_ARC_GAINS = ("eps_F", "delta", "eta0", "eta_bar1", "eta_bar2")
_EMPTY = np.empty(0)


@dataclass(frozen=True)
class _FlatGains:
    """The flat-output gains (all > 0, 1/s or 1/s² as their error dynamics need).

    Attributes:
        Ka1, Ka2: K_a1 (1/s), K_a2 (1/s²) of the body shape F̈_t + K_a1 Ḟ_t + K_a2 F_t = 0.
        Kn1, Kn2: K_n1 (1/s), K_n2 (1/s²) of the head angle.
        Kn_plus_1: K_{n+1} (1/s) of the velocity output Ḟ_{n+1} + K_{n+1} F_{n+1} = 0.
        Kv: K_v (rad/m) in F_{n+1} = K_v ṽ_t + λ̇.
        f2_form: v̇_t at the state ("state", exact on the nominal model) or on the manifold.
    """

    Ka1: float = 10.0
    Ka2: float = 10.0
    Kn1: float = 10.0
    Kn2: float = 10.0
    Kn_plus_1: float = 30.0
    Kv: float = 14.0
    f2_form: str = "state"

    def __post_init__(self) -> None:
        for k in _GAINS:
            require(k, getattr(self, k) > 0, getattr(self, k), "must be > 0")
        require("f2_form", self.f2_form in F2_FORMS, self.f2_form, "must be 'manifold' or 'state'")


@dataclass(frozen=True)
class FlatParams(_FlatGains):
    """Scenario keys of C6 (Table 5.2) and the nominal friction ĉ_t, ĉ_n (N s/m, Table 5.1: 0.5, 3)."""

    nominal_ct: float = 0.5
    nominal_cn: float = 3.0

    def __post_init__(self) -> None:
        super().__post_init__()
        require_signs(self, nonnegative=("nominal_ct", "nominal_cn"))


def _check_arc(p) -> None:
    require("eps_F", p.eps_F > 0, p.eps_F, "must be > 0")
    require("delta", p.delta > 0, p.delta, "must be > 0")
    require("eta0", p.eta0 >= 0, p.eta0, "must be >= 0")
    require("eta_bar1", p.eta_bar1 >= 0, p.eta_bar1, "must be >= 0")
    require("eta_bar2", p.eta_bar2 >= 0, p.eta_bar2, "must be >= 0")


@dataclass(frozen=True)
class FlatARCParams(FlatParams):
    """Scenario keys of C7 (Tables 5.3-5.4): C6's and the adaptation of η0 (5.54).

    Attributes:
        eps_F: ε_F, boundary of sat(F); > 0.
        delta: δ, the ‖F‖ below which the slow rate η̄_{0,1} applies; > 0.
        eta0: η0(0) (units of Ḟ); ≥ 0.
        eta_bar1, eta_bar2: η̄_{0,1}, η̄_{0,2}, the two adaptation rates; ≥ 0.
    """

    Ka1: float = 20.0
    Ka2: float = 20.0
    Kn1: float = 20.0
    Kn2: float = 20.0
    Kn_plus_1: float = 50.0
    Kv: float = 20.0
    eps_F: float = 0.01
    delta: float = 0.01
    eta0: float = 3.0
    eta_bar1: float = 0.1
    eta_bar2: float = 0.3

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_arc(self)


@dataclass(frozen=True)
class ChannelFlatARCParams(_FlatGains):
    """Scenario keys of C9 (Table 6.4) and its nominal channel parameters (Table 6.3).

    Attributes:
        eps_F, delta, eta0, eta_bar1, eta_bar2: as in C7 (Table 6.4: 0.01, 0.01, 0.1, 0.05, 0.1).
        nominal_mu_tau: μ̂_τ (N m s/rad), joint damping, 0.45.
        nominal_modulus_pa: Ê (Pa), rubber modulus, 0.04e6.
        nominal_poisson: ν̂ (-), 0.45.
        nominal_mu_fric: μ̂_fric (-), wall friction, 0.3.
    """

    Ka1: float = 20.0
    Ka2: float = 20.0
    Kn1: float = 20.0
    Kn2: float = 20.0
    Kn_plus_1: float = 20.0
    Kv: float = 30.0
    eps_F: float = 0.01
    delta: float = 0.01
    eta0: float = 0.1
    eta_bar1: float = 0.05
    eta_bar2: float = 0.1
    nominal_mu_tau: float = 0.45
    nominal_modulus_pa: float = 0.04e6
    nominal_poisson: float = 0.45
    nominal_mu_fric: float = 0.3

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_arc(self)
        require("nominal_mu_tau", self.nominal_mu_tau >= 0, self.nominal_mu_tau, "must be >= 0")
        require("nominal_modulus_pa", self.nominal_modulus_pa > 0, self.nominal_modulus_pa, "must be > 0")
        require("nominal_poisson", 0 <= self.nominal_poisson < 0.5, self.nominal_poisson, "must lie in [0, 0.5)")
        require("nominal_mu_fric", self.nominal_mu_fric >= 0, self.nominal_mu_fric, "must be >= 0")


def flat_system(t: ConstraintTerms, ops, f2: float, meas: Measurement, comp: Compensator,
                Kv: float) -> tuple[np.ndarray, np.ndarray]:
    """f_F and g_F of book eq. 5.38 at a state (for the record and the tests; the laws solve the
    triangular system row by row)."""
    n1 = len(t.h)
    ref = meas.reference
    sol = np.linalg.solve(t.M, np.column_stack([t.bias, ops.D.T]))
    DMb, A = -np.diff(sol[:, 0]), -np.diff(sol[:, 1:], axis=0)
    f = np.concatenate([DMb - t.ddPhi * comp.lam_dot**2, [t.psi1 - ref.heading_ddot, Kv * (f2 - ref.speed_dot)]])
    g = np.zeros((n1 + 2, n1 + 2))
    g[:n1, :n1], g[:n1, n1], g[:n1, n1 + 1] = A, -ops.b, -t.dPhi
    g[n1, n1], g[n1, n1 + 1] = t.psi3, t.psi2
    g[n1 + 1, n1 + 1] = 1.0
    return f, g


def flat_outputs(t: ConstraintTerms, meas: Measurement, comp: Compensator, Kv: float) -> tuple[float, float, float]:
    """F_n = θ̃_n, Ḟ_n = θ̃̇_n and F_{n+1} = K_v ṽ_t + λ̇ (F_t = h, Ḟ_t = ḣ are in ``t``)."""
    ref = meas.reference
    return (float(meas.theta[-1] - ref.heading), float(meas.theta_dot[-1] - ref.heading_dot),
            Kv * (t.vt - ref.speed) + comp.lam_dot)


def solve_flat(t: ConstraintTerms, meas: Measurement, f2: float, Kv: float, want_n: float,
               want_v: float) -> tuple[float, float]:
    """(u_λ, u_φ0) that give Ḟ_{n+1} = want_v and F̈_n = want_n through rows 3 and 2 of g_F."""
    ref = meas.reference
    u_lam = want_v - Kv * (f2 - ref.speed_dot)
    u_phi0 = (want_n - (t.psi1 - ref.heading_ddot) - t.psi2 * u_lam) / t.psi3
    return u_lam, u_phi0


def sat_F(F: np.ndarray, eps: float) -> np.ndarray:
    """sat(F) = F/‖F‖ if ‖F‖ ≥ ε_F, F/ε_F otherwise (book eq. 5.52)."""
    nF = float(np.linalg.norm(F))
    return F / nF if nF >= eps else F / eps


def eta0_rate(eta0: float, F: np.ndarray, F_dot: np.ndarray, delta: float, rate1: float, rate2: float) -> float:
    """η̇0 of book eq. 5.54 (grow at η̄_i‖F‖, shrink at half that rate)."""
    nF = float(np.linalg.norm(F))
    rate = rate1 if nF <= delta else rate2
    if eta0 <= 0 or float(F @ F_dot) > 0:
        return rate * nF
    return -0.5 * rate * nF


FLAT_SIGNALS = COMPENSATOR_SIGNALS + (
    Signal("F_np1", "rad/s", "F_{n+1} = K_v ṽ_t + λ̇", plot=True),
    Signal("F", "-", "‖F‖ = ‖[F_t; F_n; F_{n+1}]‖", plot=True, figure="flat_outputs", logy=True),
    # the augmented flat outputs F_a = [F_n; F_{n+1}] of eq. 5.36, whose norm is Fig. 5.16
    Signal("F_a", "-", "‖F_a‖ = ‖[F_n; F_{n+1}]‖", plot=True, summary=("growth",)),
)
FLAT_ARC_SIGNALS = COMPENSATOR_SIGNALS + (
    Signal("F_np1", "rad/s", "F_{n+1} = K_v ṽ_t + λ̇", plot=True),
    Signal("F", "-", "‖F‖, filtered flat outputs (5.52)", plot=True, figure="flat_outputs", logy=True),
    Signal("F_a", "-", "‖F_a‖, the filtered augmented outputs [Ḟ_n + K_n1 F_n; F_{n+1}] (5.52)", plot=True,
           summary=("growth",)),
    Signal("eta0", "-", "η0 (switching gain, 5.54)", plot=True, figure="gain_eta0",
           summary=("final", "max", "growth")),
)


class FlatController(Controller):
    """C6 (see the module docstring)."""

    kind = "flat"
    kernel_family = "flat_kernel"  # controllers/_flat_kernel.py
    Params = FlatParams
    signals = FLAT_SIGNALS
    robust = False
    tunable = gains(*_GAINS)
    speed_gain = "Kv"  # F_{n+1} = K_v ṽ_t + λ̇ (eqs. 5.33-5.37)

    @classmethod
    def stability_bounds(cls, ctx: ControlContext, values: dict) -> dict:
        return loop_bounds(ctx.control_dt, "Ka1", "Kn1", "Kn_plus_1")

    def __init__(self, ctx: ControlContext, params: FlatParams | None = None) -> None:
        p = params or self.Params()
        self.model = self._nominal_model(ctx, p)
        self.gait = Serpenoid(ctx.gait.alpha, ctx.gait.delta, ctx.robot.n)
        self.kernel_set = kernels(ctx.kernels)
        self._step = choose(ctx.kernels, lambda: self._bind_compiled(ctx, p), lambda: self._step_reference)
        bind_step(self, FlatController, self._step)
        super().__init__(ctx, p)

    def _bind_compiled(self, ctx: ControlContext, p: FlatParams):
        """The whole step in one compiled call (controllers/_flat_kernel.py)."""
        from controllers._flat_kernel import flat_kernel, flat_params
        from snake_mj.analytic import fast

        prep = fast.prepare(self.model)
        channel = prep.kind == "channel"
        g = lambda k: float(getattr(p, k, 0.0))  # noqa: E731 (C6 has no adaptation keys)
        self._fused = flat_kernel
        self._prm = flat_params([p.Ka1, p.Ka2, p.Kn1, p.Kn2, p.Kn_plus_1, p.Kv, g("eps_F"), g("delta"),
                                 g("eta_bar1"), g("eta_bar2")], ctx.control_dt, prep.coef, self.gait.alpha,
                                self.gait.delta, self.robust, p.f2_form == "manifold",
                                prep.want_psi and not channel, self.model.ops.b, prep.cst)
        self._comp_in, self._ref_in = np.zeros(5), ReferenceVector()
        self._no_prev = np.zeros(ctx.robot.n + 1)
        self._bind_loads()
        return self._step_compiled

    def _bind_loads(self) -> None:
        """The compiled nominal loads of the fused step (none here: the model's ground friction)."""

    @staticmethod
    def _nominal_model(ctx: ControlContext, p):
        return PlanarModel(ctx.robot, GroundFriction(ct=p.nominal_ct, cn=p.nominal_cn))

    def _terms(self, meas: Measurement, c: Compensator) -> ConstraintTerms:
        return self.kernel_set.constraint_terms(self.model, self.gait, meas.theta, meas.theta_dot, meas.p_dot, c.lam,
                                       c.lam_dot, c.phi0, c.phi0_dot)

    def reset(self) -> None:
        self.comp = Compensator()
        self.eta0 = float(getattr(self.params, "eta0", 0.0))
        self.F_prev: np.ndarray | None = None

    def _step_compiled(self, meas: Measurement) -> ControlOutput:
        c, comp = self.comp, self._comp_in
        ref = self._ref_in.fill(meas.reference)
        lam, lam_dot, phi0, phi0_dot = c.lam, c.lam_dot, c.phi0, c.phi0_dot
        comp[0], comp[1], comp[2], comp[3], comp[4] = lam, lam_dot, phi0, phi0_dot, lam_dot**2
        nj = self._no_prev.shape[0] - 2
        buf = np.empty(3 * nj + 2)  # [τ, h, F]
        prev = self.F_prev
        eta0 = self.eta0
        u_lam, u_phi0, psi3, Fv, eta_next = self._fused(
            meas.theta, meas.theta_dot, meas.p_dot, self._prm, comp, ref, eta0,
            self._no_prev if prev is None else prev, prev is not None, self._loads_vector(meas), buf)
        F = buf[2 * nj:]
        signals = {"u_lam": u_lam, "u_phi0": u_phi0, "lam": lam, "lam_dot": lam_dot, "phi0": phi0,
                   "phi0_dot": phi0_dot, "h": buf[nj: 2 * nj], "psi3": psi3, "F_np1": Fv, "F": F,
                   "F_a": F[-2:]}
        if self.robust:
            signals["eta0"] = eta0
            self.eta0 = eta_next
            self.F_prev = F
        c.advance(u_lam, u_phi0, self.ctx.control_dt)
        return ControlOutput(buf[:nj], signals)

    def _loads_vector(self, meas: Measurement) -> np.ndarray:
        """The nominal loads [F_x; F_y; τ_e] of the fused step (empty: the model's ground friction)."""
        return _EMPTY

    def compiled_law(self) -> CompiledLaw | None:
        """:meth:`_step_compiled` for the loop's compiled blocks (C6, C7 and C9 themselves, on the
        numba kernels; None otherwise). The state: the compensator, C7's and C9's η0 and F of the
        last period; C9's nominal wall loads are computed in the block (:meth:`_block_loads`)."""
        if type(self) not in (FlatController, FlatARCController, ChannelFlatARCController) or vars(self).get(
                "step") != getattr(self, "_step_compiled", None):
            return None
        n = self.ctx.robot.n
        state, F_prev = np.zeros(6), np.zeros(n + 1)
        opts = np.array([self.robust, self.ctx.control_dt, 2.0])

        def load() -> None:
            c = self.comp
            state[0], state[1], state[2], state[3], state[4] = c.lam, c.lam_dot, c.phi0, c.phi0_dot, self.eta0
            state[5] = self.F_prev is not None
            F_prev[:] = 0.0 if self.F_prev is None else self.F_prev

        def store() -> None:
            c = self.comp
            c.lam, c.lam_dot, c.phi0, c.phi0_dot = state[:4].tolist()
            if self.robust:
                self.eta0 = float(state[4])
                self.F_prev = F_prev.copy() if state[5] else None

        family, loads, compute = self._block_loads()
        args = (self._prm, state, F_prev, opts, np.zeros(5), loads, np.empty(3 * (n - 1) + 2), *compute)
        return CompiledLaw(family, args, load, store)

    def _block_loads(self) -> tuple[str, np.ndarray, tuple]:
        """(the block law's family, the nominal loads array its kernel reads, what the block
        computes them from at each measurement): ``"flat"`` and none here (the model's ground
        friction)."""
        return "flat", _EMPTY, ()

    def step(self, meas: Measurement) -> ControlOutput:
        return self._step(meas)

    def _step_reference(self, meas: Measurement) -> ControlOutput:
        p, c, dt = self.params, self.comp, self.ctx.control_dt
        t = self._terms(meas, c)
        f2 = f2_of(t, p.f2_form, meas.p_dot, float(meas.theta_dot[-1]), float(meas.theta[-1]), c)
        Fn, dFn, Fv = flat_outputs(t, meas, c, p.Kv)
        h, hd = np.asarray(t.h), np.asarray(t.h_dot)
        signals: dict = {}
        if not self.robust:  # eq. 5.38: the linear error dynamics of (5.41)
            want_h = -p.Ka2 * h - p.Ka1 * hd
            want_n = -p.Kn2 * Fn - p.Kn1 * dFn
            want_v = -p.Kn_plus_1 * Fv
            F = np.concatenate([h, [Fn, Fv]])
        else:  # eq. 5.52 on the filtered outputs, η0 by eq. 5.54
            F = np.concatenate([hd + p.Ka1 * h, [dFn + p.Kn1 * Fn, Fv]])
            d = -np.concatenate([p.Ka2 * F[:-2], [p.Kn2 * F[-2], p.Kn_plus_1 * F[-1]]]) - self.eta0 * sat_F(F, p.eps_F)
            want_h = d[:-2] - p.Ka1 * hd
            want_n = float(d[-2]) - p.Kn1 * dFn
            want_v = float(d[-1])
            signals["eta0"] = self.eta0
            F_dot = np.zeros_like(F) if self.F_prev is None else (F - self.F_prev) / dt
            self.eta0 += eta0_rate(self.eta0, F, F_dot, p.delta, p.eta_bar1, p.eta_bar2) * dt
            self.F_prev = F
        u_lam, u_phi0 = solve_flat(t, meas, f2, p.Kv, want_n, want_v)
        phi_ddot = t.ddPhi * c.lam_dot**2 + t.dPhi * u_lam + self.model.ops.b * u_phi0 + want_h  # row 1: ḧ = want_h
        tau = self.kernel_set.joint_acceleration_torque(t.M, t.bias, self.model.ops, phi_ddot)
        signals.update(u_lam=u_lam, u_phi0=u_phi0, lam=c.lam, lam_dot=c.lam_dot, phi0=c.phi0, phi0_dot=c.phi0_dot,
                       h=h.copy(), psi3=t.psi3, F_np1=Fv, F=F, F_a=F[-2:])
        c.advance(u_lam, u_phi0, dt)
        return ControlOutput(tau=tau, signals=signals)


class FlatARCController(FlatController):
    """C7 (see the module docstring)."""

    kind = "flat-arc"
    Params = FlatARCParams
    signals = FLAT_ARC_SIGNALS
    robust = True
    tunable = gains(*_GAINS, *_ARC_GAINS)


class ChannelFlatARCController(FlatController):
    """C9: C7 on the channel model with the nominal parameters of Table 6.3 (see the module docstring).

    The nominal model is the scenario's channel geometry (a, b, width; known) with μ̂_τ, Ê, ν̂ and
    μ̂_fric from the controller's own keys: the plant's parameters never reach it."""

    kind = "channel-flat-arc"
    Params = ChannelFlatARCParams
    signals = FLAT_ARC_SIGNALS
    robot_kinds = ("channel",)
    robust = True
    tunable = gains(*_GAINS, *_ARC_GAINS)

    @staticmethod
    def _nominal_model(ctx: ControlContext, p):
        return ChannelModel(ctx.robot, nominal_channel(ctx.channel or ChannelParams(), p))

    def _bind_loads(self) -> None:
        from snake_mj.analytic.fast import ChannelLoads

        self._loads = ChannelLoads(self.model)  # the compiled nominal wall loads

    def _loads_vector(self, meas: Measurement) -> np.ndarray:
        return self._loads(np.concatenate([meas.theta, meas.p, meas.theta_dot, meas.p_dot]))

    def _block_loads(self) -> tuple[str, np.ndarray, tuple]:
        """Family ``"c9"``: the block computes the nominal wall loads at each period's measurement
        into the array :meth:`_loads_vector` returns (:meth:`ChannelLoads.kernel_args`)."""
        prm, mu, out = self._loads.kernel_args()
        return "c9", out, (np.empty(2 * self.ctx.robot.n + 4), prm, mu)

    def _terms(self, meas: Measurement, c: Compensator) -> ConstraintTerms:
        x = np.concatenate([meas.theta, meas.p, meas.theta_dot, meas.p_dot])
        loads = self.model.loads(x)  # the nominal wall forces, moments and joint damping
        return self.kernel_set.constraint_terms(self.model, self.gait, meas.theta, meas.theta_dot, meas.p_dot, c.lam,
                                       c.lam_dot, c.phi0, c.phi0_dot, loads=loads)


__all__ = ["ChannelFlatARCController", "ChannelFlatARCParams", "FlatARCController", "FlatARCParams", "FlatController",
           "FlatParams", "eta0_rate", "flat_outputs", "flat_system", "sat_F", "solve_flat"]
