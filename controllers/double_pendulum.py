"""VHC control of the double pendulum (book §1.4.2, eq. 1.26).

The constraint θ1 = φ(θ2) (the task's :class:`~snake_mj.robots.double_pendulum.model.VHCReference`;
book eq. 1.23: φ = sin(2θ2)/4) has the error e = θ1 − φ(θ2) (eq. 1.24). Along the dynamics
M q̈ + C q̇ + G = B τ, ë = [1, −φ'] q̈ − φ'' θ̇2², so with M̄ = [1, −φ'] M⁻¹ and B̄ = M̄ B

    τ = B̄⁻¹ (M̄ (C q̇ + G) + φ'' θ̇2² − k_d ė − k_p e)        (book eq. 1.26)

gives ë + k_d ė + k_p e = 0 exactly on the nominal model (``tests/test_double_pendulum.py``
checks the identity at random states). B̄ = (1 + φ' cos(θ1 − θ2)) / det(M) / (m l²) is never zero
for |φ'| = |cos 2θ2|/2 < 1: the VHC is regular (the book's condition 1.25); ``b_bar`` is logged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.base import ControlContext, Controller, require
from snake_mj.protocol import ControlOutput, Measurement, Signal
from snake_mj.robots.double_pendulum.model import DoublePendulumModel, PendulumParams


@dataclass(frozen=True)
class DoublePendulumParams:
    """Scenario keys of the ``double-pendulum`` controller (book §1.4.2).

    Attributes:
        kp: k_p (1/s²), the VHC error's stiffness (book: 5).
        kd: k_d (1/s), its damping (the book's k_v = K_d = 5).
    """

    kp: float = 5.0
    kd: float = 5.0

    def __post_init__(self) -> None:
        require("kp", self.kp > 0, self.kp, "must be > 0 (the error dynamics ë + k_d ė + k_p e = 0)")
        require("kd", self.kd > 0, self.kd, "must be > 0 (the error dynamics ë + k_d ė + k_p e = 0)")


class DoublePendulumVHCController(Controller):
    """Book eq. 1.26 on the nominal pendulum (``ctx.model``, a
    :class:`~snake_mj.robots.double_pendulum.model.PendulumParams`)."""

    kind = "double-pendulum"
    Params = DoublePendulumParams
    robot_kinds = ("double-pendulum",)
    signals = (
        Signal("b_bar", "1/(kg m²)", "B̄ = M̄ B", summary=("min_abs",)),
        Signal("vhc_error_accel_cmd", "rad/s²", "ë commanded = −k_d ė − k_p e"),
    )

    def __init__(self, ctx: ControlContext, params: DoublePendulumParams | None = None) -> None:
        if not isinstance(ctx.model, PendulumParams):
            raise ValueError("the double-pendulum controller needs the nominal pendulum (ControlContext.model)")
        self.model = DoublePendulumModel(ctx.model)
        super().__init__(ctx, params)

    def reset(self) -> None:
        pass

    def torque(self, q: np.ndarray, qd: np.ndarray, ref) -> tuple[float, float, float]:
        """(τ, B̄, ë commanded) of eq. 1.26 at (q, q̇)."""
        phi, dphi, ddphi = ref.phi(q[1])
        e, ed = q[0] - phi, qd[0] - dphi * qd[1]
        m = self.model
        Mbar = np.linalg.solve(m.mass_matrix(q).T, np.array([1.0, -dphi]))  # [1, −φ'] M⁻¹ (M symmetric)
        bbar = float(Mbar @ m.B)
        acc = -self.params.kd * ed - self.params.kp * e
        tau = (float(Mbar @ (m.coriolis(q, qd) + m.gravity(q))) + ddphi * qd[1] ** 2 + acc) / bbar
        return tau, bbar, acc

    def step(self, meas: Measurement) -> ControlOutput:
        tau, bbar, acc = self.torque(meas.theta, meas.theta_dot, meas.reference)
        return ControlOutput(np.array([tau]), {"b_bar": bbar, "vhc_error_accel_cmd": acc})


__all__ = ["DoublePendulumParams", "DoublePendulumVHCController"]
