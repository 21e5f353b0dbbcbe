"""C8: the in-channel controller (book ch. 6, eqs. 6.27, 6.29, 6.33).

C1 with the channel model's loads in place of ground friction: the nominal wall forces F̂, their
moments τ̂_e and the joint damping d̂(θ̇) come from the analytic channel model evaluated at the
measured state with the nominal parameters (Table 6.1 here: C8 assumes a known system)::

    τ = (D M⁻¹ Dᵀ)⁻¹ [ −D M⁻¹ (W θ̇² + b SCθᵀ F̂ + τ̂_e − d̂(θ̇)) + Φ'' λ̇² + Φ' u_λ + b u_φ0 − K_P h − K_D ḣ ]
    u_φ0 = −(θ̃̇_n + k_N θ̃_n)/(ε ψ3) − k1 φ0 − k2 φ̇0,     u_λ = −k_z (λ̇ + k_λ ṽ_t) − k_λ f_v

with f_v = uᵀ p̂̈ + vᵀ ṗ θ̇_n (= f2 from the nominal loads). Table 6.2 gains. The book says the
gait (6.25) has no offset while the head-angle loop uses φ0: the project reads this as the
serpenoid having no constant term, the VHC keeping b φ0 as in C1 (otherwise u_φ0 would act on
nothing; see the README's modelling decisions).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from controllers.base import (
    COMPENSATOR_SIGNALS,
    Compensator,
    ControlContext,
    Controller,
    bind_step,
    require,
    require_signs,
)
from controllers.laws import BodyShapeGains, FusedC1, HeadingGains, VelocityGains, c1_compiled_law, c1_step, loop_bounds
from snake_mj.analytic import ChannelModel, Serpenoid
from snake_mj.analytic.kernels import kernels
from snake_mj.backend import choose
from snake_mj.params import ChannelParams
from snake_mj.protocol import CompiledLaw, ControlOutput, Measurement
from snake_mj.tunable import gains


@dataclass(frozen=True)
class ChannelBaselineParams:
    """Scenario keys of C8 (book Table 6.2).

    Attributes:
        KP: K_P (1/s²), body-shape proportional gain (times I), Table 6.2: 10.
        KD: K_D (1/s), body-shape derivative gain (times I), Table 6.2: 10.
        eps: ε (-), head-angle singular-perturbation parameter, 0.1 (row lost in the text).
        kN: k_N (1/s), head-angle error gain, Table 6.2: 20.
        k1: k1 (1/s²), offset compensator stiffness, Table 6.2: 1.
        k2: k2 (1/s), offset compensator damping, Table 6.2: 1.
        kz: k_z (1/s), velocity law gain, Table 6.2: 30.
        klam: k_λ (rad/m), velocity error gain, Table 6.2: 15.
        nominal_mu_tau, nominal_modulus_pa, nominal_poisson, nominal_mu_fric: the controller's
            nominal μ̂_τ (N m s/rad), Ê (Pa), ν̂ (-), μ̂_fric (-); "auto" (default) = the channel's
            own value, the book's known system of §6.2; numbers (e.g. Table 6.3) give a mismatch.
    """

    KP: float = 10.0
    KD: float = 10.0
    eps: float = 0.1
    kN: float = 20.0
    k1: float = 1.0
    k2: float = 1.0
    kz: float = 30.0
    klam: float = 15.0
    nominal_mu_tau: Any = "auto"
    nominal_modulus_pa: Any = "auto"
    nominal_poisson: Any = "auto"
    nominal_mu_fric: Any = "auto"

    def __post_init__(self) -> None:
        HeadingGains(self.eps, self.kN, self.k1, self.k2)  # validates ε > 0
        require_signs(self, positive=("KP", "KD", "kN", "k1", "k2", "kz", "klam"))  # Hurwitz error dynamics
        for k in NOMINAL_KEYS:
            v = getattr(self, k)
            require(k, v == "auto" or (isinstance(v, (int, float)) and not isinstance(v, bool) and v >= 0), v,
                    "must be 'auto' (the channel's own value: a known system) or a number >= 0")


NOMINAL_KEYS = {"nominal_mu_tau": "mu_tau", "nominal_modulus_pa": "modulus", "nominal_poisson": "poisson",
                "nominal_mu_fric": "mu_fric"}
"""Controller keys of a nominal channel parameter → the ChannelParams field they replace."""


def nominal_channel(channel: ChannelParams, p: Any) -> ChannelParams:
    """The controller's nominal channel: the scenario's geometry and, for each nominal key that is a
    number, that value (book Table 6.3 for C9; "auto" keeps the scenario's value)."""
    given = {f: float(getattr(p, k)) for k, f in NOMINAL_KEYS.items() if getattr(p, k) != "auto"}
    return replace(channel, **given)


class ChannelBaselineController(Controller):
    """C8 (see the module docstring)."""

    kind = "channel-baseline"
    kernel_family = "c1_kernel"  # controllers/_c1_kernel.py
    Params = ChannelBaselineParams
    signals = COMPENSATOR_SIGNALS
    robot_kinds = ("channel",)
    tunable = gains("KP", "KD", "eps", "kN", "k1", "k2", "kz", "klam")
    speed_gain = "klam"  # u_λ = −k_z (λ̇ + k_λ ṽ_t) − …, eq. 6.33

    @classmethod
    def stability_bounds(cls, ctx: ControlContext, values: dict) -> dict:
        return loop_bounds(ctx.control_dt, "KD", "kz")

    def __init__(self, ctx: ControlContext, params: ChannelBaselineParams | None = None) -> None:
        self.model = ChannelModel(ctx.robot, nominal_channel(ctx.channel or ChannelParams(),
                                                             params or ChannelBaselineParams()))
        self.gait = Serpenoid(ctx.gait.alpha, ctx.gait.delta, ctx.robot.n)
        self.comp = Compensator()
        self.kernel_set = kernels(ctx.kernels)
        super().__init__(ctx, params)
        p = self.params
        self._gains = (HeadingGains(p.eps, p.kN, p.k1, p.k2), VelocityGains(p.kz, p.klam), BodyShapeGains(p.KP, p.KD))
        self._step = choose(ctx.kernels, lambda: self._bind_compiled(ctx.control_dt), lambda: self._step_reference)
        bind_step(self, ChannelBaselineController, self._step)

    def _bind_compiled(self, dt: float):
        from snake_mj.analytic.fast import ChannelLoads

        self._fused = FusedC1.c1(self.model, self.gait, *self._gains, dt)
        self._loads = ChannelLoads(self.model)
        return self._step_compiled

    def reset(self) -> None:
        self.comp = Compensator()

    def step(self, meas: Measurement) -> ControlOutput:
        return self._step(meas)

    def _step_compiled(self, meas: Measurement) -> ControlOutput:
        """C1's laws in one compiled call on the compiled nominal wall loads; f_v = f2 of those
        loads (the state form)."""
        x = np.concatenate([meas.theta, meas.p, meas.theta_dot, meas.p_dot])
        return self._fused(meas, self.comp, self._loads(x), False, False)

    def compiled_law(self) -> CompiledLaw | None:
        """:meth:`_step_compiled` for the loop's compiled blocks (family ``"c8"``: the nominal wall
        loads computed in the block at each period's measurement); C8 itself on the numba kernels
        only, None otherwise."""
        if type(self) is not ChannelBaselineController or vars(self).get("step") != getattr(
                self, "_step_compiled", None) or not hasattr(self, "_fused"):
            return None
        return c1_compiled_law(self, self._fused, False, False, loads=self._loads)

    def _step_reference(self, meas: Measurement) -> ControlOutput:
        c, m = self.comp, self.model
        x = np.concatenate([meas.theta, meas.p, meas.theta_dot, meas.p_dot])
        loads = m.loads(x)  # F̂_x, F̂_y, τ̂_e − d̂ (damping folded into the moments)
        t = self.kernel_set.constraint_terms(m, self.gait, meas.theta, meas.theta_dot, meas.p_dot,
                             c.lam, c.lam_dot, c.phi0, c.phi0_dot, loads=loads)
        # f_v = uᵀ p̂̈ + vᵀ ṗ θ̇_n is f2 evaluated with the nominal wall loads
        return c1_step(*self._gains, self.ctx.control_dt, c, t, m.ops, meas, t.f2,
                       torque=self.kernel_set.body_shape_torque)
