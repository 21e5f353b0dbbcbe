"""C8: the in-channel controller (book ch. 6, eqs. 6.27, 6.29, 6.33; spec 30 "C8-C9").

C1 with the channel model's loads in place of ground friction: the nominal wall forces F̂, their
moments τ̂_e and the joint damping d̂(θ̇) come from the analytic channel model evaluated at the
measured state with the nominal parameters (Table 6.1 here: C8 assumes a known system)::

    τ = (D M⁻¹ Dᵀ)⁻¹ [ −D M⁻¹ (W θ̇² + b SCθᵀ F̂ + τ̂_e − d̂(θ̇)) + Φ'' λ̇² + Φ' u_λ + b u_φ0 − K_P h − K_D ḣ ]
    u_φ0 = −(θ̃̇_n + k_N θ̃_n)/(ε ψ3) − k1 φ0 − k2 φ̇0,     u_λ = −k_z (λ̇ + k_λ ṽ_t) − k_λ f_v

with f_v = uᵀ p̂̈ + vᵀ ṗ θ̇_n (= f2 from the nominal loads). Table 6.2 gains. The book says the
gait (6.25) has no offset while the head-angle loop uses φ0: we read this as the serpenoid
having no constant term, the VHC keeping b φ0 as in C1 (otherwise u_φ0 would act on nothing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.base import Compensator, ControlContext, ControlOutput, Controller, Measurement
from controllers.baseline import c1_law
from snake_mj.analytic import ChannelModel, Serpenoid, constraint_terms
from snake_mj.params import ChannelParams


@dataclass(frozen=True)
class ChannelBaselineParams:
    """Scenario keys of C8 (book Table 6.2)."""

    KP: float = 10.0
    KD: float = 10.0
    eps: float = 0.1
    kN: float = 20.0
    k1: float = 1.0
    k2: float = 1.0
    kz: float = 30.0
    klam: float = 15.0

    def __post_init__(self) -> None:
        if self.eps <= 0:
            raise ValueError(f"controller.eps = {self.eps!r}: must be > 0")


class ChannelBaselineController(Controller):
    """C8 (see the module docstring)."""

    kind = "channel-baseline"
    Params = ChannelBaselineParams
    robot_kinds = ("channel",)

    def __init__(self, ctx: ControlContext, params: ChannelBaselineParams | None = None) -> None:
        self.model = ChannelModel(ctx.robot, ctx.channel or ChannelParams())
        self.gait = Serpenoid(ctx.gait.alpha, ctx.gait.delta, ctx.robot.n)
        self.comp = Compensator()
        super().__init__(ctx, params)

    def reset(self) -> None:
        self.comp = Compensator()

    def step(self, meas: Measurement) -> ControlOutput:
        p, c, m = self.params, self.comp, self.model
        x = np.concatenate([meas.theta, meas.p, meas.theta_dot, meas.p_dot])
        loads = m.loads(x)  # F̂_x, F̂_y, τ̂_e − d̂ (damping folded into the moments)
        t = constraint_terms(m, self.gait, meas.theta, meas.theta_dot, meas.p_dot,
                             c.lam, c.lam_dot, c.phi0, c.phi0_dot, loads=loads)
        # f_v = uᵀ p̂̈ + vᵀ ṗ θ̇_n is f2 evaluated with the nominal wall loads
        return c1_law(self.ctx, c, t, m.ops, meas, t.f2, p.eps, p.kN, p.k1, p.k2, p.kz, p.klam, p.KP, p.KD)
