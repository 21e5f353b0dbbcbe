"""Fixed serpenoid gait (book eq. 1.28 as a fixed joint reference): no heading or speed loop.

φ_ref,i(t) = a(t) α sin(ω t + (i−1) δ) + offset, with the amplitude ramp a(t) = min(t/ramp_s, 1).

- ``torque_mode="pd"``: plain joint PD in torque units, τ = kp_t (φ_ref − φ) + kd_t (φ̇_ref − φ̇).
  It needs no model, so both engines see identical control laws (the engine cross-check).
- ``torque_mode="computed"``: computed torque on the nominal model,
  φ̈ = φ̈_ref + kd (φ̇_ref − φ̇) + kp (φ_ref − φ), τ = (D M⁻¹ Dᵀ)⁻¹ (φ̈ − D M⁻¹ bias).

Sampled-data stability of the PD mode: with the torque held for Te, the fastest joint mode has
inertia 1/λ_max(D M⁻¹ Dᵀ) (λ_max ≈ 2346 1/(kg m²) for Table 2.1), and the derivative loop is
stable only for kd_t Te λ_max < 2, i.e. kd_t < 0.85 N m s/rad at 1 ms. The design brief's
kd_t = 2 N m s/rad violates it (measured on the analytic model: torques chatter at the 7 N m limit and the snake
travels 0.30 m instead of 0.47 m in 20 s), so the default here is kd_t = 0.5 and the controller
warns when the bound is broken.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.base import ControlContext, Controller, bind_step, require, require_signs, warn
from snake_mj.analytic import PlanarModel
from snake_mj.analytic.constraint import joint_acceleration_torque
from snake_mj.backend import choose
from snake_mj.params import GroundFriction
from snake_mj.protocol import CompiledLaw, ControlOutput, Measurement, Signal
from snake_mj.tunable import Bound, gains


@dataclass(frozen=True)
class GaitControllerParams:
    """Scenario keys of the ``gait`` controller (the project's own rig, not a book controller).

    Attributes:
        omega_radps: ω (rad/s), gait frequency.
        offset_rad: constant joint offset (rad).
        ramp_s: amplitude ramp time (s), 0 = none.
        torque_mode: "pd" (joint PD in torque units) or "computed" (computed torque, book eq. 1.8).
        kp_t: joint stiffness (N m/rad) of the PD mode.
        kd_t: joint damping (N m s/rad) of the PD mode (sampled-data bound in the module docstring).
        kp, kd: φ̈ gains (1/s², 1/s) of the computed-torque mode.
        nominal_ct, nominal_cn: nominal viscous friction (N s/m) of the computed-torque mode.
    """

    omega_radps: float = 1.0
    offset_rad: float = 0.0
    ramp_s: float = 0.0
    torque_mode: str = "pd"
    kp_t: float = 20.0
    kd_t: float = 0.5
    kp: float = 100.0
    kd: float = 20.0
    nominal_ct: float = 0.5
    nominal_cn: float = 3.0

    def __post_init__(self) -> None:
        if self.torque_mode not in ("pd", "computed"):
            raise ValueError(f"controller.torque_mode = {self.torque_mode!r}: must be 'pd' or 'computed'")
        if self.ramp_s < 0:
            raise ValueError(f"controller.ramp_s = {self.ramp_s!r}: must be >= 0")
        require_signs(self, positive=("kp_t", "kp", "kd"), nonnegative=("kd_t", "nominal_ct", "nominal_cn"))
        require("offset_rad", abs(self.offset_rad) <= math.pi / 2, self.offset_rad,
                "must lie in [-π/2, π/2] (a joint angle; beyond it neighbouring links fold)")


class GaitController(Controller):
    """Fixed serpenoid tracking (see the module docstring)."""

    kind = "gait"
    Params = GaitControllerParams
    signals = (
        Signal("h", "rad", "‖φ − φ_ref‖ [rad]", plot=True, figure="vhc_norm", logy=True),
        Signal("phi_ref", "rad", "φ_ref"),
        Signal("lam", "rad", "ω t"),
        Signal("lam_dot", "rad/s", "λ̇ [rad/s]", plot=True, figure="gait_frequency"),
    )
    robot_kinds = ("planar", "channel")
    kernel_family = "gait_kernel"  # controllers/_gait_kernel.py (the PD mode)
    tunable = gains("kp_t", "kd_t")
    """The PD mode's gains (the computed-torque mode's kp, kd: give them with ``--space``)."""

    @classmethod
    def stability_bounds(cls, ctx: ControlContext, values: dict) -> dict[str, Bound]:
        if values.get("torque_mode", "pd") != "pd":
            return {}
        hi = 2.0 / (ctx.control_dt * cls.fastest_joint_rate(ctx))
        return {"kd_t": Bound(hi=hi, why=f"sampled-data bound kd_t·Te·λmax(DM⁻¹Dᵀ) < 2: kd_t < {hi:.4g}")}

    def stability_violations(self) -> list[str]:
        p, ctx = self.params, self.ctx
        r = p.kd_t * ctx.control_dt * self._lam_max
        return [f"kd_t·Te·λmax(DM⁻¹Dᵀ) = {r:.3g} >= 2: the sampled joint PD is unstable"] \
            if p.torque_mode == "pd" and r >= 2.0 else []

    def __init__(self, ctx: ControlContext, params: GaitControllerParams | None = None) -> None:
        super().__init__(ctx, params)
        p = self.params
        n = ctx.robot.n
        self._i = np.arange(n - 1)
        self.model: PlanarModel | None = None
        if p.torque_mode == "computed":
            self.model = PlanarModel(ctx.robot, GroundFriction(ct=p.nominal_ct, cn=p.nominal_cn))
        lam_max = self._lam_max = self.fastest_joint_rate(ctx)
        if p.torque_mode == "pd":
            bind_step(self, GaitController, choose(ctx.kernels, lambda: self._bind_compiled(ctx),
                                                   lambda: self._step_reference))
        if p.torque_mode == "pd" and p.kd_t * ctx.control_dt * lam_max >= 2.0:
            warn(f"controller.kd_t = {p.kd_t} N m s/rad: kd_t·Te·λmax(DM⁻¹Dᵀ) = "
                 f"{p.kd_t * ctx.control_dt * lam_max:.2f} >= 2, the sampled joint PD is unstable "
                 f"(use kd_t < {2.0 / (ctx.control_dt * lam_max):.3f})")

    @staticmethod
    def fastest_joint_rate(ctx: ControlContext) -> float:
        """λ_max(D M⁻¹ Dᵀ) at the straight posture (1/(kg m²))."""
        from snake_mj.analytic.chain import ChainModel

        ch = ChainModel(ctx.robot)
        M = ch.mass_matrix(np.zeros(ctx.robot.n))
        D = ch.ops.D
        return float(np.linalg.eigvalsh(D @ np.linalg.solve(M, D.T)).max())

    def reset(self) -> None:
        pass

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """φ_ref, φ̇_ref, φ̈_ref at time t (the ramp's own derivative is included)."""
        p, g = self.params, self.ctx.gait
        arg = p.omega_radps * t + self._i * g.delta
        if p.ramp_s > 0 and t < p.ramp_s:
            a, a_dot = t / p.ramp_s, 1.0 / p.ramp_s
        else:
            a, a_dot = 1.0, 0.0
        s, c = g.alpha * np.sin(arg), g.alpha * np.cos(arg)
        w = p.omega_radps
        ref = a * s + p.offset_rad
        ref_dot = a * w * c + a_dot * s
        ref_ddot = -a * w * w * s + 2 * a_dot * w * c
        return ref, ref_dot, ref_ddot

    def _bind_compiled(self, ctx: ControlContext):
        from controllers._gait_kernel import gait_pd_kernel

        p, g = self.params, ctx.gait
        self._kernel = gait_pd_kernel
        self._prm = np.array([p.omega_radps, g.delta, g.alpha, p.offset_rad, p.ramp_s, p.kp_t, p.kd_t], dtype=float)
        self._nj = ctx.robot.n - 1
        return self._step_compiled

    def _step_compiled(self, meas: Measurement) -> ControlOutput:
        """The PD mode in one compiled call (:mod:`controllers._gait_kernel`)."""
        nj = self._nj
        tau, h, ref = np.empty(nj), np.empty(nj), np.empty(nj)
        self._kernel(meas.t, meas.theta, meas.theta_dot, self._prm, tau, h, ref)
        w = self.params.omega_radps
        return ControlOutput(tau, {"h": h, "phi_ref": ref, "lam": w * meas.t, "lam_dot": w})

    def step(self, meas: Measurement) -> ControlOutput:
        return self._step_reference(meas)

    def compiled_law(self) -> CompiledLaw | None:
        """The PD mode of :meth:`_step_compiled` for the loop's compiled blocks (this class itself,
        on the numba kernels; None otherwise). It has no state: nothing to load or store."""
        if type(self) is not GaitController or vars(self).get("step") != getattr(self, "_step_compiled", None):
            return None
        return CompiledLaw("gait", (self._prm, np.empty(self._nj)), lambda: None, lambda: None)

    def _step_reference(self, meas: Measurement) -> ControlOutput:
        p = self.params
        ref, ref_dot, ref_ddot = self.reference(meas.t)
        phi, phi_dot = -np.diff(meas.theta), -np.diff(meas.theta_dot)
        err, err_dot = ref - phi, ref_dot - phi_dot
        if p.torque_mode == "pd":
            tau = p.kp_t * err + p.kd_t * err_dot
        else:
            m = self.model
            assert m is not None
            M, W = m.mw(meas.theta)
            Xd, Yd = m.link_velocities(meas.theta, meas.theta_dot, meas.p_dot)
            Fx, Fy, tau_e = m.ground_friction(meas.theta, meas.theta_dot, Xd, Yd)
            bias = W @ (meas.theta_dot**2) + m.generalized_load(meas.theta, Fx, Fy) + tau_e
            tau = joint_acceleration_torque(M, bias, m.ops, ref_ddot + p.kd * err_dot + p.kp * err)
        return ControlOutput(tau=tau, signals={"h": -err, "phi_ref": ref, "lam": p.omega_radps * meas.t,
                                               "lam_dot": p.omega_radps})


__all__ = ["GaitController", "GaitControllerParams"]
