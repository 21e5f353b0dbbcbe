"""Flatness-based tracking control of the wheeled mobile robot in error coordinates (book §5.2).

With the posture error e = (e_x, e_y, e_θ) in the body frame (eq. 5.6) and the inputs
v = v_r cos e_θ + v_b, ω = ω_r + ω_b (eq. 5.8), the error model is (eq. 5.9)

    ė_x = ω_r e_y − v_b + e_y ω_b,   ė_y = −ω_r e_x + v_r sin e_θ − e_x ω_b,   ė_θ = −ω_b,

flat in F = (e_x, e_y) (eq. 5.11). The control law (eq. 5.15)

    ω_b = −ω_r + v_r sin(e_θ)/F1 + a3 + a4 F2/F1,
    v_b = ω_r F2 + F2 ω_b + a1 F1 + a2 F2

gives Ḟ = A_c F with A_c = −[[a1, a2], [a3, a4]] (eq. 5.16; the book's gains a = (2, 3, −2, 7),
eigenvalues −4 and −5), exactly (``tests/test_wmr.py`` checks it at random errors). F1 = 0 is a
singular point: while |F1| < ε (eq. 5.17) the inputs are the negative of the reference ones,
v_b = −v_r cos e_θ, ω_b = −ω_r (the robot holds still: u = 0), so that Ḟ = (v_r cos e_θ,
v_r sin e_θ), the book's eq. 5.18 with cos e_θ ≈ 1, which carries F1 out of the band again: the
errors are uniformly ultimately bounded (book §5.2.5), not asymptotically zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.base import ControlContext, Controller, require
from snake_mj.protocol import ControlOutput, Measurement, Signal
from snake_mj.robots.wmr.model import posture_error


@dataclass(frozen=True)
class WMRFlatParams:
    """Scenario keys of the ``wmr`` controller (book §5.2.4, §5.2.6).

    Attributes:
        a1, a2, a3, a4: gains of A_c = −[[a1, a2], [a3, a4]] (1/s; book: 2, 3, −2, 7); A_c must
            be Hurwitz.
        eps: ε (m), the half-width of the band around the singular point F1 = 0 (book: 5e-4).
    """

    a1: float = 2.0
    a2: float = 3.0
    a3: float = -2.0
    a4: float = 7.0
    eps: float = 5e-4

    def __post_init__(self) -> None:
        ac = self.ac
        eig = np.linalg.eigvals(ac)
        require("a1..a4", bool(np.all(eig.real < 0)), [self.a1, self.a2, self.a3, self.a4],
                f"A_c = −[[a1, a2], [a3, a4]] must be Hurwitz (eigenvalues {np.round(eig, 4).tolist()})")
        require("eps", self.eps > 0, self.eps, "must be > 0 (m)")

    @property
    def ac(self) -> np.ndarray:
        """A_c (1/s)."""
        return -np.array([[self.a1, self.a2], [self.a3, self.a4]])


class WMRFlatController(Controller):
    """Book eq. 5.15 with the singularity band of eqs. 5.17-5.18 (module docstring)."""

    kind = "wmr"
    Params = WMRFlatParams
    robot_kinds = ("wmr",)
    signals = (
        Signal("v_cmd", "m/s", "v [m/s]", plot=True, figure="inputs"),
        Signal("omega_cmd", "rad/s", "ω [rad/s]"),
        Signal("singular_band", "-", "|F1| < ε (1: inputs held at zero)", summary=("max",)),
    )

    def __init__(self, ctx: ControlContext, params: WMRFlatParams | None = None) -> None:
        super().__init__(ctx, params)

    def reset(self) -> None:
        pass

    def inputs(self, ref, ex: float, ey: float, eth: float) -> tuple[float, float, bool]:
        """(v, ω, in the band) of eqs. 5.8 and 5.15 at the posture error (e_x, e_y, e_θ)."""
        p = self.params
        if abs(ex) < p.eps:  # eq. 5.17-5.18
            wb, vb, band = -ref.omega, -ref.v * np.cos(eth), True
        else:
            wb = -ref.omega + ref.v * np.sin(eth) / ex + p.a3 + p.a4 * ey / ex
            vb = ref.omega * ey + ey * wb + p.a1 * ex + p.a2 * ey
            band = False
        return ref.v * np.cos(eth) + vb, ref.omega + wb, band

    def step(self, meas: Measurement) -> ControlOutput:
        ex, ey, eth = posture_error(meas.reference, meas.p, float(meas.theta[0]))
        v, w, band = self.inputs(meas.reference, ex, ey, eth)
        return ControlOutput(np.array([v, w]), {"v_cmd": v, "omega_cmd": w, "singular_band": float(band)})


__all__ = ["WMRFlatController", "WMRFlatParams"]
