"""The double pendulum's task: enforce the VHC θ1 = A sin 2θ2 (book §1.4.2, Fig. 1.3)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from snake_mj.protocol import Signal
from snake_mj.robots.double_pendulum.model import DoublePendulumModel, PendulumParams, VHCReference
from snake_mj.state import BookState
from snake_mj.stats import finite_maxabs, finite_mean, finite_rms, settle_time
from snake_mj.task import Task

VHC_TOLERANCE_RAD = 0.01
"""|e| below which the VHC counts as enforced (``vhc_convergence_time_s``): 0.6° of θ1."""


class DoublePendulumTask(Task):
    """Enforce the VHC θ1 = A sin 2θ2 on the double pendulum (book §1.4.2, Fig. 1.3).

    Errors: e = θ1 − φ(θ2) (book eq. 1.24), ė, and the mechanical energy. Metrics:
    ``final_abs_vhc_error_rad``, ``max_abs_vhc_error_after_settle_rad`` (t ≥ t_settle),
    ``vhc_convergence_time_s`` (from then on |e| < :data:`VHC_TOLERANCE_RAD`; None if never),
    ``rms_vhc_error_rad``, ``mean_theta2_after_settle_rad`` (the passive link's mean angle),
    ``max_abs_theta2_from_pi_after_settle_rad`` (its largest swing from θ2 = π), ``final_theta_rad``.

    Args:
        initial: the state at t = 0.
        reference: the constraint.
        params: the true pendulum (for the logged energy).
    """

    robot_kind = "double-pendulum"
    signals = (
        Signal("vhc_error", "rad", "VHC error e = θ1 − sin(2θ2)/4 [rad]", plot=True),
        Signal("vhc_error_rate", "rad/s", "ė [rad/s]"),
        Signal("mech_energy", "J", "mechanical energy T + V [J]"),
    )
    main_metrics: ClassVar[tuple[str, ...]] = ("final_abs_vhc_error_rad", "max_abs_vhc_error_after_settle_rad",
                                               "vhc_convergence_time_s", "mean_theta2_after_settle_rad")

    def __init__(self, initial: BookState, reference: VHCReference, params: PendulumParams) -> None:
        self._initial = initial
        self._ref = reference
        self._model = DoublePendulumModel(params)

    def initial_state(self) -> BookState:
        return self._initial

    def reference(self, t: float) -> VHCReference:
        return self._ref

    def errors(self, state: BookState, ref: Any) -> dict[str, float]:
        th, thd = state.theta, state.theta_dot
        phi, dphi, _ = ref.phi(th[1])
        return dict(vhc_error=th[0] - phi, vhc_error_rate=thd[0] - dphi * thd[1],
                    mech_energy=self._model.energy(th, thd))

    def metrics(self, ts: dict[str, np.ndarray], window: np.ndarray) -> dict[str, Any]:
        e = ts["vhc_error"]
        fin = e[np.isfinite(e)]
        return {
            "final_abs_vhc_error_rad": float(abs(fin[-1])) if fin.size else None,
            "max_abs_vhc_error_after_settle_rad": finite_maxabs(e[window]),
            "rms_vhc_error_rad": finite_rms(e[window]),
            "vhc_convergence_time_s": settle_time(ts["t"], e, VHC_TOLERANCE_RAD),
            "mean_theta2_after_settle_rad": finite_mean(ts["theta"][window, 1]),
            # how far the passive link swings from hanging down (θ2 = π), the angle wrapped to (−π, π]
            "max_abs_theta2_from_pi_after_settle_rad": finite_maxabs(np.remainder(ts["theta"][window, 1], 2 * np.pi)
                                                                      - np.pi),
            "final_theta_rad": [float(v) for v in ts["theta"][-1]],
        }


__all__ = ["DoublePendulumTask", "VHC_TOLERANCE_RAD"]
