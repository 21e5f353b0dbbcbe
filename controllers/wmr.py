"""Flatness-based tracking control of the wheeled mobile robot in error coordinates (book §5.2).

With the posture error e = (e_x, e_y, e_θ) in the body frame (eq. 5.6) and the inputs
v = v_r cos e_θ + v_b, ω = ω_r + ω_b (eq. 5.8), the error model is (eq. 5.9)

    ė_x = ω_r e_y − v_b + e_y ω_b,   ė_y = −ω_r e_x + v_r sin e_θ − e_x ω_b,   ė_θ = −ω_b,

flat in F = (e_x, e_y) (eq. 5.11). The control law (eq. 5.15)

    ω_b = −ω_r + v_r sin(e_θ)/F1 + a3 + a4 F2/F1,
    v_b = ω_r F2 + F2 ω_b + a1 F1 + a2 F2

gives Ḟ = A_c F with A_c = −[[a1, a2], [a3, a4]] (eq. 5.16; the book's gains a = (2, 3, −2, 7),
eigenvalues −4 and −5), exactly (``tests/test_wmr.py`` checks it at random errors). F1 = 0 is a
singular point (eq. 5.17): there the inputs are the negative of the reference ones, u_b = −u_r
(v_b = −v_r, ω_b = −ω_r), so that Ḟ = (v_r, v_r sin e_θ) exactly as the book's eq. 5.18 prints
it, which carries F1 out of the band again: the errors are uniformly ultimately bounded (book
§5.2.5), not asymptotically zero.

**Facing forward.** The law leaves e_θ as its zero dynamics, ė_θ = −ω_b ≈ −v_r sin(e_θ)/F1 as
F1 → 0: e_θ = 0 attracts when F1 v_r > 0, and e_θ = π (the robot driving backwards along its
path) when F1 v_r < 0. The band's u_b = −u_r gives Ḟ1 = v_r, which carries F1 out of the band on
the side of forward motion, as the book prints eq. 5.18. An earlier reading of the band, u = 0
(v_b = −v_r cos e_θ), gave Ḟ1 = v_r cos e_θ instead, negative once e_θ had swung past π/2 in the
start's transient (ω reaches 10² rad/s as F1 nears 0 with F2 ≠ 0), and left the cubic on both
engines facing backwards (measured: final e_θ = π; now 2e-4 and 4e-3 rad). On MuJoCo's circle
the robot still ends facing backwards: its servos lag the start's commands (3.6 m/s and 12 rad/s
at t = 0 from rest), which carries F1 past the band to −0.16 m in one sweep, and F settles at
(−5.3e-4, 1e-4) m, just outside the band, with e_θ = π; turning round from there would take
ω ≈ v_r/ε = 800 rad/s, which the torque-limited wheels cannot give (measured with a band kept on
the forward side: the cubic on MuJoCo then loses its path, 1.2 m off at 20 s, under commands of
up to 2e4 m/s). The side-example study reports it as the heading claim's verdict.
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
        if abs(ex) < p.eps:  # eqs. 5.17-5.18: u_b = −u_r, so that Ḟ1 = v_r (module docstring)
            wb, vb, band = -ref.omega, -ref.v, True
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
