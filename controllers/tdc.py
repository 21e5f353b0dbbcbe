"""C4 time-delayed control (book ch. 3) and C5 adaptive robust time-delayed control (book ch. 4).

Neither uses a friction model: the unknown dynamics are estimated from the last control period
(time-delay estimation, TDE). With ``M_h = (D M⁻¹ Dᵀ)⁻¹`` (inertia is known) the body shape obeys
``M_h ḧ = τ + N + f_φ``, ``f_φ = M_h (−Φ'' λ̇² − Φ' u_λ − b u_φ0)``, N unknown (friction, Coriolis).

Outer layer, body shape (book eq. 3.10; C5 adds the robust term of eq. 4.12)::

    τ(t) = τ(t−γ) + f_φ(t−γ) − M̄_h ḧ(t−γ) − f_φ(t) − M̄_h (K_P h + K_D ḣ [+ η_h sat(s)])

Inner layer, head angle and velocity, σ as in C2 (eq. 3.20; C5: eq. 4.21)::

    u_σ(t) = u_σ(t−γ) − ḡ1 K σ(t) − ḡ1 σ̇(t−γ) [− ḡ1 η_σ sat(σ)],     u_σ = [u_λ; u_φ0]

τ(t−γ) is the torque applied during the last period after the actuator's saturation
(``Measurement.tau_applied``), u_σ(t−γ) and f_φ(t−γ) the controller's own last values; the delayed
derivatives are backward differences over that period, ḧ(t−γ) ≈ (ḣ(t) − ḣ(t−γ))/γ and
σ̇(t−γ) ≈ (σ(t) − σ(t−γ))/γ. On the first step all delayed values are zero (the robot is at rest).

When the state does not change over a period, the TDE errors ξ = ḧ + K_P h + K_D ḣ and
ε_σ = σ̇ + K σ obey ξ(t) = (I − M_h⁻¹ M̄_h) ξ(t−γ) and ε_σ(t) = (I − g_σ ḡ1) ε_σ(t−γ): the
boundedness conditions (3.9) ‖I − M_h⁻¹ M̄_h‖ < 1 and (3.22) ‖I − g_σ ḡ1‖ < 1 make them
contractions. Both are logged every step as margins 1 − ‖·‖₂ (negative = violated), and the
run's minimum goes to metrics.json; ξ and ε_σ (book Fig. 3.9) are logged too.

C5's sliding variable of the body shape is s = Bᵀ Γ h̄ = Γ21 h + Γ22 ḣ with Γ the solution of
K̄ᵀ Γ + Γ K̄ = −Λ, K̄ = [[0, I], [−K_P, −K_D]] (eq. 4.9; Γ = [[5.05 I, 0.25 I], [0.25 I, 0.255 I]]
for K_P = K_D = 10, Λ = diag(5, 4.6) > 0, checked at construction); ``sat(x) = x/‖x‖`` if
‖x‖ > δ else x/δ; the gains η_h and η_σ follow the dual-rate law (4.13, 4.22), see
:func:`dual_rate`.

Table 3.2 / eq. 3.29 (C4): M̄_h = 5e-4 I, ḡ1 = [[0, 0.6], [−0.6, 0.2]], K_P = K_D = 10, K_n = 1,
K_v = 14.8, K = 30. Table 4.2 (C5): K_v = 15.2, K = 1, δ_h = 0.001, η_h(0) = 1, η_h1 = 10,
η_h2 = 20, δ_σ = 0.01, η_σ(0) = 2, η_σ1 = 1, η_σ2 = 5.

ḡ1 ≈ g_σ⁻¹: the book's matrix is 0.6 g_σ⁻¹ at the straight posture with the neck offset (ψ2 ≈
1/3, ψ3 ≈ −1 there). With ``offset = "all"`` it violates (3.22), so ``g1 = "auto"`` (the default)
takes ḡ1 = ``g1_scale`` · g_σ⁻¹ at the straight posture for that offset (the book's matrix for
the neck offset); an explicit ``g1`` that violates (3.22) at the initial posture is a warning.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from controllers.base import (COMPENSATOR_SIGNALS, Compensator, ControlContext, ControlOutput, Controller,
                              Measurement, Signal, require, warn)
from snake_mj.analytic import PlanarModel, Serpenoid
from snake_mj.analytic.kernels import kernels
from snake_mj.params import GroundFriction

BOOK_G1 = ((0.0, 0.6), (-0.6, 0.2))
"""ḡ1 of book eq. 3.29 (neck offset)."""


def _matrix_ok(v: Any) -> bool:
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return True
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        return False
    return a.ndim in (1, 2) and a.size > 0 and bool(np.all(np.isfinite(a)))


@dataclass(frozen=True)
class TDCParams:
    """Scenario keys of C4 (book Table 3.2, eq. 3.29).

    Attributes:
        KP: K_P (1/s²), body-shape proportional gain (times I), 10; > 0.
        KD: K_D (1/s), body-shape derivative gain (times I), 10; > 0.
        Kn: K_n (1/s), head-angle surface slope, 1.
        Kv: K_v (rad/m), velocity surface slope, 14.8.
        K: K (1/s), inner error dynamics ε_σ = σ̇ + K σ (times I₂), 30; > 0.
        Mbar: M̄_h (kg m²), TDE inertia: a number (times I), a list (the diagonal) or a matrix;
            symmetric positive definite. 5e-4.
        g1: ḡ1 (2×2, units of g_σ⁻¹), or "auto": the book's matrix for the neck offset,
            ``g1_scale`` · g_σ⁻¹(straight posture) for ``offset = "all"``.
        g1_scale: the scale κ ∈ (0, 1] of the automatic ḡ1 for ``offset = "all"`` (the book's
            ḡ1 is 0.6 g_σ⁻¹ for the neck offset). Not ``friction.kappa``.
    """

    KP: float = 10.0
    KD: float = 10.0
    Kn: float = 1.0
    Kv: float = 14.8
    K: float = 30.0
    Mbar: Any = 5e-4
    g1: Any = "auto"
    g1_scale: float = 0.6

    def __post_init__(self) -> None:
        require("KP", self.KP > 0, self.KP, "must be > 0")
        require("KD", self.KD > 0, self.KD, "must be > 0")
        require("K", self.K > 0, self.K, "must be > 0 (ε_σ = σ̇ + K σ)")
        require("Mbar", _matrix_ok(self.Mbar), self.Mbar, "must be a number, a list or a matrix of finite numbers")
        if isinstance(self.Mbar, (int, float)):
            require("Mbar", self.Mbar > 0, self.Mbar, "M̄_h must be positive definite")
        require("g1", self.g1 == "auto" or (_matrix_ok(self.g1) and np.shape(self.g1) == (2, 2)), self.g1,
                "must be 'auto' or a 2×2 matrix")
        require("g1_scale", 0 < self.g1_scale <= 1, self.g1_scale, "must lie in (0, 1]")


@dataclass(frozen=True)
class ARTDCParams(TDCParams):
    """Scenario keys of C5: those of C4 (K_v = 15.2, K = 1 here) and the adaptation (Table 4.2).

    Attributes:
        delta_h, delta_sigma: δ_h, δ_σ, boundary of sat(s), sat(σ) and the rate switch; > 0.
        eta_h0, eta_sigma0: η_h(0) (1/s²), η_σ(0) (1/s²): 1, 2.
        eta_h1, eta_h2: η_h1, η_h2 (1/s² per unit ‖s‖ per s): 10, 20; ≥ 0.
        eta_sigma1, eta_sigma2: η_σ1, η_σ2: 1, 5; ≥ 0.
        Gamma11, Gamma12, Gamma22: the blocks of Γ (times I), 5.05, 0.25, 0.255; Λ > 0 required.
    """

    Kv: float = 15.2
    K: float = 1.0
    delta_h: float = 0.001
    eta_h0: float = 1.0
    eta_h1: float = 10.0
    eta_h2: float = 20.0
    delta_sigma: float = 0.01
    eta_sigma0: float = 2.0
    eta_sigma1: float = 1.0
    eta_sigma2: float = 5.0
    Gamma11: float = 5.05
    Gamma12: float = 0.25
    Gamma22: float = 0.255

    def __post_init__(self) -> None:
        super().__post_init__()
        for k in ("delta_h", "delta_sigma"):
            require(k, getattr(self, k) > 0, getattr(self, k), "must be > 0")
        for k in ("eta_h0", "eta_sigma0", "eta_h1", "eta_h2", "eta_sigma1", "eta_sigma2"):
            require(k, getattr(self, k) >= 0, getattr(self, k), "must be >= 0")
        lam = lyapunov_residual(self.KP, self.KD, self.Gamma11, self.Gamma12, self.Gamma22)
        ev = np.linalg.eigvalsh(lam)
        require("Gamma11", bool(ev[0] > 0) and self.Gamma11 * self.Gamma22 > self.Gamma12**2, 
                (self.Gamma11, self.Gamma12, self.Gamma22),
                f"Γ must be positive definite with Λ = −(K̄ᵀΓ + ΓK̄) > 0 (eq. 4.9); eigenvalues of Λ: {ev}")


def lyapunov_residual(KP: float, KD: float, g11: float, g12: float, g22: float) -> np.ndarray:
    """Λ = −(K̄ᵀ Γ + Γ K̄) per scalar block (book eq. 4.9), K̄ = [[0, 1], [−K_P, −K_D]]."""
    Kbar = np.array([[0.0, 1.0], [-KP, -KD]])
    G = np.array([[g11, g12], [g12, g22]])
    return -(Kbar.T @ G + G @ Kbar)


def sat(x: np.ndarray, delta: float) -> np.ndarray:
    """sat(x) = x/‖x‖ if ‖x‖ > δ, x/δ otherwise (book eqs. 4.12, 4.21)."""
    nx = float(np.linalg.norm(x))
    return x / nx if nx > delta else x / delta


def dual_rate(eta: float, x: np.ndarray, x_dot: np.ndarray, delta: float, rate1: float, rate2: float) -> float:
    """η̇ of the dual-rate law (book eqs. 4.13, 4.22)::

        η̇ = +η_i ‖x‖  if (η > 0 and xᵀẋ > 0) or η ≤ 0;   −η_i ‖x‖  if η > 0 and xᵀẋ ≤ 0,
        i = 1 if ‖x‖ ≤ δ, 2 otherwise.
    """
    nx = float(np.linalg.norm(x))
    rate = rate1 if nx <= delta else rate2
    if eta <= 0 or float(x @ x_dot) > 0:
        return rate * nx
    return -rate * nx


def _outer(M, w, h_dot, hdd_prev, tau_prev, fphi_prev, Mbar, v, margin):
    """Outer TDC law (book eq. 3.10 / 4.12) and the margin of condition (3.9).

    ``w`` = −Φ'' λ̇² − Φ' u_λ − b u_φ0, ``v`` = K_P h + K_D ḣ (+ η_h sat(s)). Returns
    (τ, f_φ = M_h w, 1 − ‖I − M_h⁻¹ M̄_h‖₂), M_h⁻¹ = D M⁻¹ Dᵀ. ``margin``: 0 skips it (nan),
    1 for M̄_h = m̄ I (I − m̄ M_h⁻¹ is symmetric: its spectral norm is its largest |eigenvalue|),
    2 for any M̄_h (largest singular value). Written for numpy and numba alike (the numba path
    is this function compiled).
    """
    n = M.shape[0]
    Dt = np.zeros((n, n - 1))
    for i in range(n - 1):
        Dt[i, i] = 1.0
        Dt[i + 1, i] = -1.0
    X = np.linalg.solve(M, Dt)
    A = X[: n - 1, :] - X[1:, :]  # D M⁻¹ Dᵀ = M_h⁻¹
    fphi = np.linalg.solve(A, w)
    tau = tau_prev + fphi_prev - Mbar @ hdd_prev - fphi - Mbar @ v
    m = np.nan
    if margin == 1:
        ev = np.linalg.eigvalsh(np.eye(n - 1) - Mbar[0, 0] * A)
        m = 1.0 - max(abs(ev[0]), abs(ev[-1]))
    elif margin == 2:
        m = 1.0 - np.linalg.norm(np.eye(n - 1) - A @ Mbar, 2)
    return tau, fphi, m


_outer_jit = numba.njit(cache=True)(_outer)


def norm2x2(a: float, b: float, c: float, d: float) -> float:
    """Spectral norm of [[a, b], [c, d]] (largest singular value, closed form)."""
    t = a * a + b * b + c * c + d * d
    det = a * d - b * c
    return math.sqrt(0.5 * (t + math.sqrt(max(t * t - 4.0 * det * det, 0.0))))


def tde_margin(g_sigma: np.ndarray, g1: np.ndarray) -> float:
    """1 − ‖I − g_σ ḡ1‖₂, the margin of condition (3.22) (negative = violated)."""
    (p2, p3), (one, zero) = g_sigma.tolist()
    (a, b), (c, d) = g1.tolist()
    return 1.0 - norm2x2(1.0 - (p2 * a + p3 * c), -(p2 * b + p3 * d), -(one * a + zero * c), 1.0 - (one * b + zero * d))


def inner_inputs(u_prev: np.ndarray, g1: np.ndarray, K: float, sigma: np.ndarray, sdot_prev: np.ndarray,
                 robust: np.ndarray | float = 0.0) -> np.ndarray:
    """u_σ(t) = u_σ(t−γ) − ḡ1 (K σ + σ̇(t−γ) + robust) (book eq. 3.20; 4.21 with robust = η_σ sat(σ))."""
    return u_prev - g1 @ (K * sigma + sdot_prev + robust)


TDC_SIGNALS = COMPENSATOR_SIGNALS + (
    Signal("sigma", "-", "‖σ‖", plot=True, figure="sliding_surface", logy=True),
    Signal("tde_margin_h", "-", "1 − ‖I − M_h⁻¹M̄_h‖₂ (eq. 3.9)", plot=True, summary=("min",)),
    Signal("tde_margin_sigma", "-", "1 − ‖I − g_σḡ1‖₂ (eq. 3.22)", plot=True, summary=("min",)),
    Signal("xi", "rad/s²", "‖ξ‖, ξ = ḧ + K_P h + K_D ḣ", plot=True, figure="tde_error_xi", logy=True,
           summary=("rms",)),
    Signal("eps_sigma", "1/s", "‖ε_σ‖, ε_σ = σ̇ + K σ", plot=True, figure="tde_error_sigma", logy=True,
           summary=("rms",)),
)
"""C4's signals: the compensator's, σ, the TDE margins (3.9), (3.22) and the TDE errors (Fig. 3.9)."""

ARTDC_SIGNALS = TDC_SIGNALS + (
    Signal("s", "-", "‖s‖, s = Γ21 h + Γ22 ḣ", plot=True, figure="sliding_surface_s", logy=True),
    Signal("eta_h", "1/s²", "η_h", plot=True, figure="gain_eta_h", summary=("final", "max")),
    Signal("eta_sigma", "1/s²", "η_σ", plot=True, figure="gain_eta_sigma", summary=("final", "max")),
)
"""C5's signals: C4's, s and the adaptive gains η_h, η_σ (eqs. 4.13, 4.22)."""


def _as_matrix(v: Any, size: int, key: str) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.ndim == 0:
        return float(a) * np.eye(size)
    if a.ndim == 1:
        require(key, a.shape == (size,), v, f"a diagonal needs {size} entries")
        return np.diag(a)
    require(key, a.shape == (size, size), v, f"must be {size}×{size}")
    return a


class TDCController(Controller):
    """C4 (see the module docstring)."""

    kind = "tdc"
    Params = TDCParams
    signals = TDC_SIGNALS
    robust = False

    def __init__(self, ctx: ControlContext, params: TDCParams | None = None) -> None:
        p = params or self.Params()
        n = ctx.robot.n
        self.model = PlanarModel(ctx.robot, GroundFriction())  # inertia only: friction loads are zero
        self.gait = Serpenoid(ctx.gait.alpha, ctx.gait.delta, n)
        self.k = kernels(ctx.kernels)
        self._outer = _outer_jit if self.k.name == "numba" else _outer
        self._zero_loads = (np.zeros(n), np.zeros(n), np.zeros(n))
        self.Mbar = _as_matrix(p.Mbar, n - 1, "Mbar")
        self._margin_mode = 1 if np.array_equal(self.Mbar, self.Mbar[0, 0] * np.eye(n - 1)) else 2
        ev = np.linalg.eigvalsh(0.5 * (self.Mbar + self.Mbar.T))
        require("Mbar", bool(np.allclose(self.Mbar, self.Mbar.T)) and ev[0] > 0, p.Mbar,
                f"M̄_h must be symmetric positive definite (eigenvalues {ev.min():.3g}..{ev.max():.3g})")
        g_straight = self._terms(np.zeros(n), np.zeros(n), np.zeros(2), Compensator()).g_sigma
        if p.g1 == "auto":
            self.g1 = np.array(BOOK_G1) if ctx.robot.offset == "neck" else p.g1_scale * np.linalg.inv(g_straight)
        else:
            self.g1 = np.asarray(p.g1, dtype=float)
            m0 = tde_margin(g_straight, self.g1)
            if m0 <= 0:
                warn(f"controller.g1 = {p.g1}: violates the TDE condition (3.22) at the initial posture "
                     f"(1 − ‖I − g_σ ḡ1‖ = {m0:.3f}); the inner loop may diverge")
        super().__init__(ctx, p)

    def _terms(self, theta, theta_dot, p_dot, c: Compensator):
        return self.k.constraint_terms(self.model, self.gait, theta, theta_dot, p_dot, c.lam, c.lam_dot, c.phi0,
                                       c.phi0_dot, loads=self._zero_loads)

    def reset(self) -> None:
        n = self.ctx.robot.n
        self.comp = Compensator()
        self.first = True
        self.u_prev = np.zeros(2)
        self.fphi_prev = np.zeros(n - 1)
        self.sigma_prev = np.zeros(2)
        self.hdot_prev = np.zeros(n - 1)
        self.v_prev = np.zeros(n - 1)  # desired −ḧ and −σ̇ of the last period (K_P h + K_D ḣ [+ η_h sat s], ...)
        self.r_prev = np.zeros(2)
        self.s_prev = np.zeros(n - 1)
        self.eta_h = float(getattr(self.params, "eta_h0", 0.0))
        self.eta_sigma = float(getattr(self.params, "eta_sigma0", 0.0))

    def step(self, meas: Measurement) -> ControlOutput:
        p, c, dt = self.params, self.comp, self.ctx.control_dt
        ref = meas.reference
        t = self._terms(meas.theta, meas.theta_dot, meas.p_dot, c)
        h, h_dot = np.array(t.h), np.array(t.h_dot)
        th_err = float(meas.theta[-1] - ref.heading)
        sigma = np.array([float(meas.theta_dot[-1] - ref.heading_dot) + p.Kn * th_err,
                          c.lam_dot + p.Kv * (t.vt - ref.speed)])
        if self.first:  # no history: delayed values zero (spec 30), robot at rest
            hdd_prev, sdot_prev = np.zeros_like(h), np.zeros(2)
            tau_prev = np.zeros_like(h)
        else:
            hdd_prev = (h_dot - self.hdot_prev) / dt
            sdot_prev = (sigma - self.sigma_prev) / dt
            tau_prev = np.asarray(meas.tau_applied, dtype=float)
        # TDE errors of the last period (book Fig. 3.9): its achieved minus its desired ḧ, σ̇
        xi = hdd_prev + self.v_prev
        eps_sigma = sdot_prev + self.r_prev
        robust_sigma, robust_h, s = 0.0, 0.0, None
        if self.robust:
            s = p.Gamma12 * h + p.Gamma22 * h_dot  # Bᵀ Γ h̄ (eq. 4.12)
            robust_h = self.eta_h * sat(s, p.delta_h)
            robust_sigma = self.eta_sigma * sat(sigma, p.delta_sigma)
        u = inner_inputs(self.u_prev, self.g1, p.K, sigma, sdot_prev, robust_sigma)
        self.r_prev = p.K * sigma + robust_sigma
        u_lam, u_phi0 = float(u[0]), float(u[1])
        w = -(t.ddPhi * c.lam_dot**2 + t.dPhi * u_lam + self.model.ops.b * u_phi0)
        v = p.KP * h + p.KD * h_dot + robust_h
        self.v_prev = v
        tau, fphi, margin_h = self._outer(t.M, w, h_dot, hdd_prev, tau_prev, self.fphi_prev, self.Mbar, v,
                                             self._margin_mode)
        signals = dict(u_lam=u_lam, u_phi0=u_phi0, lam=c.lam, lam_dot=c.lam_dot, phi0=c.phi0, phi0_dot=c.phi0_dot,
                       h=h, psi3=t.psi3, sigma=sigma, tde_margin_h=margin_h,
                       tde_margin_sigma=tde_margin(t.g_sigma, self.g1), xi=xi, eps_sigma=eps_sigma)
        if self.robust:
            signals.update(s=s, eta_h=self.eta_h, eta_sigma=self.eta_sigma)
            s_dot = np.zeros_like(s) if self.first else (s - self.s_prev) / dt
            self.eta_h += dual_rate(self.eta_h, s, s_dot, p.delta_h, p.eta_h1, p.eta_h2) * dt
            self.eta_sigma += dual_rate(self.eta_sigma, sigma, sdot_prev, p.delta_sigma, p.eta_sigma1,
                                        p.eta_sigma2) * dt
            self.s_prev = s
        c.advance(u_lam, u_phi0, dt)
        self.first = False
        self.u_prev, self.fphi_prev, self.sigma_prev = u, fphi, sigma
        self.hdot_prev = h_dot
        return ControlOutput(tau=tau, signals=signals)


class ARTDCController(TDCController):
    """C5 (see the module docstring)."""

    kind = "artdc"
    Params = ARTDCParams
    signals = ARTDC_SIGNALS
    robust = True


__all__ = ["ARTDCController", "ARTDCParams", "BOOK_G1", "TDCController", "TDCParams", "dual_rate", "inner_inputs",
           "lyapunov_residual", "sat", "tde_margin"]
