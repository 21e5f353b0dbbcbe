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

from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers import _tdc_kernel as tk
from controllers._tdc_kernel import dual_rate, margin_sigma, sat
from controllers.base import (
    COMPENSATOR_SIGNALS,
    Compensator,
    ControlContext,
    Controller,
    ReferenceVector,
    require,
    require_signs,
    warn,
)
from controllers.laws import loop_bounds
from snake_mj.analytic import PlanarModel, Serpenoid
from snake_mj.analytic.fast import prepare
from snake_mj.analytic.kernels import kernels
from snake_mj.backend import choose
from snake_mj.params import GroundFriction
from snake_mj.protocol import CompiledLaw, ControlOutput, Measurement, Signal
from snake_mj.tunable import Bound, gains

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
        require_signs(self, positive=("Kn", "Kv"))  # the surface slopes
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


def tde_margin(g_sigma: np.ndarray, g1: np.ndarray) -> float:
    """1 − ‖I − g_σ ḡ1‖₂, the margin of condition (3.22) (negative = violated)."""
    return float(margin_sigma(float(g_sigma[0, 0]), float(g_sigma[0, 1]), np.asarray(g1, dtype=float)))


TDC_SIGNALS = COMPENSATOR_SIGNALS + (
    Signal("sigma", "-", "‖σ‖", plot=True, figure="sliding_surface", logy=True),
    Signal("tde_margin_h", "-", "1 − ‖I − M_h⁻¹M̄_h‖₂ (eq. 3.9)", plot=True, summary=("min",)),
    Signal("tde_margin_sigma", "-", "1 − ‖I − g_σḡ1‖₂ (eq. 3.22)", plot=True, summary=("min",)),
    Signal("xi", "rad/s²", "‖ξ‖, ξ = ḧ + K_P h + K_D ḣ", plot=True, figure="tde_error_xi", logy=True,
           summary=("rms", "max_initial")),
    Signal("eps_sigma", "1/s", "‖ε_σ‖, ε_σ = σ̇ + K σ", plot=True, figure="tde_error_sigma", logy=True,
           summary=("rms", "max_initial")),
)
"""C4's signals: the compensator's, σ, the TDE margins (3.9), (3.22) and the TDE errors (Fig. 3.9)."""

ARTDC_SIGNALS = TDC_SIGNALS + (
    Signal("s", "-", "‖s‖, s = Γ21 h + Γ22 ḣ", plot=True, figure="sliding_surface_s", logy=True),
    Signal("eta_h", "1/s²", "η_h", plot=True, figure="gain_eta_h", summary=("final", "max", "first", "mean")),
    Signal("eta_sigma", "1/s²", "η_σ", plot=True, figure="gain_eta_sigma", summary=("final", "max", "first", "mean")),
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


def inverse_inertia(robot) -> np.ndarray:
    """M_h⁻¹ = D M⁻¹ Dᵀ of ``robot`` at the straight posture (θ = 0)."""
    model = PlanarModel(robot, GroundFriction())
    D = model.ops.D
    return D @ np.linalg.solve(model.mass_matrix(np.zeros(robot.n)), D.T)


class TDCController(Controller):
    """C4 (see the module docstring)."""

    kind = "tdc"
    kernel_family = "tdc_kernel"  # controllers/_tdc_kernel.py
    Params = TDCParams
    signals = TDC_SIGNALS
    robust = False
    tunable = gains("KP", "KD", "Kn", "Kv", "K", "Mbar")
    speed_gain = "Kv"  # σ₂ = λ̇ + K_v ṽ_t, as in C2 (the inner layer, eq. 3.20)
    stability_metrics = ("min_tde_margin_h", "min_tde_margin_sigma")

    @classmethod
    def stability_bounds(cls, ctx: ControlContext, values: dict[str, Any]) -> dict[str, Bound]:
        """K·Te < 2 (the inner loop ε_σ = σ̇ + K σ, held over Te) and, for a scalar M̄_h = m̄ I,
        condition (3.9) at the straight posture: ‖I − m̄ M_h⁻¹‖ < 1 ⇔ m̄ < 2/λmax(M_h⁻¹)."""
        hi = 2.0 / float(np.linalg.eigvalsh(inverse_inertia(ctx.robot)).max())
        return {**loop_bounds(ctx.control_dt, "K"),
                "Mbar": Bound(hi=hi, why=f"eq. 3.9 at the straight posture: Mbar < 2/λmax(M_h⁻¹) = {hi:.4g}")}

    def stability_violations(self) -> list[str]:
        """Conditions (3.9) and (3.22) at the initial (straight) posture."""
        out = []
        nj = self.ctx.robot.n - 1
        m_h = 1.0 - float(np.linalg.norm(np.eye(nj) - inverse_inertia(self.ctx.robot) @ self.Mbar, 2))
        if m_h <= 0:
            out.append(f"eq. 3.9 broken at the straight posture: 1 − ‖I − M_h⁻¹M̄_h‖ = {m_h:.3g}")
        m_s = tde_margin(self._g_straight, self.g1)
        if m_s <= 0:
            out.append(f"eq. 3.22 broken at the straight posture: 1 − ‖I − g_σḡ1‖ = {m_s:.3g}")
        return out

    def __init__(self, ctx: ControlContext, params: TDCParams | None = None) -> None:
        p = params or self.Params()
        n = ctx.robot.n
        self.model = PlanarModel(ctx.robot, GroundFriction())  # inertia only: friction loads are zero
        self.gait = Serpenoid(ctx.gait.alpha, ctx.gait.delta, n)
        self.kernel_set = kernels(ctx.kernels)
        self._zero_loads = (np.zeros(n), np.zeros(n), np.zeros(n))
        self.Mbar = _as_matrix(p.Mbar, n - 1, "Mbar")
        ev = np.linalg.eigvalsh(0.5 * (self.Mbar + self.Mbar.T))
        require("Mbar", bool(np.allclose(self.Mbar, self.Mbar.T)) and ev[0] > 0, p.Mbar,
                f"M̄_h must be symmetric positive definite (eigenvalues {ev.min():.3g}..{ev.max():.3g})")
        self._margin_mode = 1 if np.array_equal(self.Mbar, self.Mbar[0, 0] * np.eye(n - 1)) else 2
        g_straight = self.kernel_set.constraint_terms(self.model, self.gait, np.zeros(n), np.zeros(n), np.zeros(2), 0.0,
                                                      0.0, 0.0, 0.0, loads=self._zero_loads).g_sigma
        self._g_straight = g_straight
        if p.g1 == "auto":
            self.g1 = np.array(BOOK_G1) if ctx.robot.offset == "neck" else p.g1_scale * np.linalg.inv(g_straight)
        else:
            self.g1 = np.asarray(p.g1, dtype=float)
            m0 = tde_margin(g_straight, self.g1)
            if m0 <= 0:
                warn(f"controller.g1 = {p.g1}: violates the TDE condition (3.22) at the initial posture "
                     f"(1 − ‖I − g_σ ḡ1‖ = {m0:.3f}); the inner loop may diverge")
        self.g1 = np.ascontiguousarray(self.g1)
        g = lambda k, d=0.0: float(getattr(p, k, d))  # noqa: E731 (C5 keys; C4 has none)
        self._prm = np.array([p.KP, p.KD, p.Kn, p.Kv, p.K, g("delta_h", 1.0), g("eta_h1"), g("eta_h2"),
                              g("delta_sigma", 1.0), g("eta_sigma1"), g("eta_sigma2"), g("Gamma12"), g("Gamma22")])
        self._b = np.array(self.model.ops.b, dtype=float)
        self._ref, self._comp = ReferenceVector(), np.zeros(4)
        self._zero_tau = np.zeros(n - 1)
        # the step's strategy, chosen once: the whole step compiled, or the nominal terms of the kernel
        # set and then tdc_core as numpy
        self._core = choose(ctx.kernels, lambda: self._bind_compiled(n, ctx.control_dt), lambda: self._core_reference)
        super().__init__(ctx, p)

    def _bind_compiled(self, n: int, dt: float):
        self._cst = prepare(self.model).cst
        self._loads_vec = np.zeros(3 * n)
        self._kernel_prm = tk.kernel_params(self._prm, self.gait.alpha, self.gait.delta, dt, self._b)
        return self._core_compiled

    def reset(self) -> None:
        n = self.ctx.robot.n
        self.comp = Compensator()
        self.first = True
        self._history = np.zeros(tk.history_size(n - 1))
        self._history[tk.ETA_H] = float(getattr(self.params, "eta_h0", 0.0))
        self._history[tk.ETA_S] = float(getattr(self.params, "eta_sigma0", 0.0))

    def history(self, **values: Any) -> None:
        """Set entries of the one-period history (for tests): u_prev, sigma_prev, r_prev, eta_h,
        eta_sigma, fphi_prev, hdot_prev, v_prev, s_prev; also marks the history as present."""
        nj = self.ctx.robot.n - 1
        where = tk.history_slices(nj)
        for k, v in values.items():
            self._history[where[k]] = v
        self.first = False

    @property
    def eta_h(self) -> float:
        return float(self._history[tk.ETA_H])

    @property
    def eta_sigma(self) -> float:
        return float(self._history[tk.ETA_S])

    def _core_compiled(self, meas: Measurement, ref: np.ndarray, tau_applied: np.ndarray, lam: float, lam_dot: float,
                       phi0: float, phi0_dot: float) -> tuple:
        """The step after the compensator, as one compiled call (:func:`controllers._tdc_kernel.tdc_kernel`)."""
        comp = self._comp
        comp[0], comp[1], comp[2], comp[3] = lam, lam_dot, phi0, phi0_dot
        nj = self._zero_tau.shape[0]
        buf = np.empty(4 * nj + 4)
        u_lam, u_phi0, m_h, m_s, psi3, eta_h, eta_s = tk.tdc_kernel(
            meas.theta, meas.theta_dot, meas.p_dot, self._cst, self._kernel_prm, self.Mbar, self.g1, comp, ref,
            self._history, tau_applied, self.first, self.robust, self._margin_mode, self._loads_vec, buf)
        tau, h, xi, s = buf[:nj], buf[nj: 2 * nj], buf[2 * nj: 3 * nj], buf[3 * nj: 4 * nj]
        sigma, eps = buf[4 * nj: 4 * nj + 2], buf[4 * nj + 2:]
        return tau, u_lam, u_phi0, h, psi3, sigma, m_h, m_s, xi, eps, s, eta_h, eta_s

    def _core_reference(self, meas: Measurement, ref: np.ndarray, tau_applied: np.ndarray, lam: float,
                        lam_dot: float, phi0: float, phi0_dot: float) -> tuple:
        """The step after the compensator: the kernel set's nominal terms, then
        :func:`controllers._tdc_kernel.tdc_core` as numpy."""
        t = self.kernel_set.constraint_terms(self.model, self.gait, meas.theta, meas.theta_dot, meas.p_dot, lam,
                                             lam_dot, phi0, phi0_dot, loads=self._zero_loads)
        h, psi3 = np.array(t.h), t.psi3
        tau, u_lam, u_phi0, sigma, m_h, m_s, xi, eps, s, eta_h, eta_s = tk.tdc_core(
            t.M, h, np.array(t.h_dot), t.dPhi, t.ddPhi, self._b, t.vt, t.psi2, t.psi3, float(meas.theta[-1]),
            float(meas.theta_dot[-1]), lam_dot, ref, self._prm, self.Mbar, self.g1, self._history, tau_applied,
            self.first, self.robust, self._margin_mode, self.ctx.control_dt)
        return tau, u_lam, u_phi0, h, psi3, sigma, m_h, m_s, xi, eps, s, eta_h, eta_s

    def compiled_law(self) -> CompiledLaw | None:
        """The step on its compiled core (:meth:`_core_compiled`, then the compensator's advance)
        for the loop's compiled blocks (C4 and C5 themselves, on the numba kernels; None
        otherwise). The state: the compensator, the first-period flag and the one-period history
        (this run's array: the blocks are made after :meth:`reset`)."""
        if type(self) not in (TDCController, ARTDCController) or "step" in vars(self) \
                or self._core != getattr(self, "_core_compiled", None):
            return None
        nj = self.ctx.robot.n - 1
        state = np.zeros(5)
        # the periods of a block log no margin; its logged form (the period after it) logs (3.9) in this mode
        opts = np.array([self.robust, self.ctx.control_dt, self._margin_mode], dtype=float)

        def load() -> None:
            c = self.comp
            state[0], state[1], state[2], state[3], state[4] = c.lam, c.lam_dot, c.phi0, c.phi0_dot, self.first

        def store() -> None:
            c = self.comp
            c.lam, c.lam_dot, c.phi0, c.phi0_dot = state[:4].tolist()
            self.first = bool(state[4])

        args = (self._cst, self._kernel_prm, self.Mbar, self.g1, state, self._history, np.empty_like(self._history),
                opts, self._loads_vec, np.empty(4 * nj + 4), self._comp)
        return CompiledLaw("tdc", args, load, store, (tk.logged_size(nj), self._logged_output))

    def step(self, meas: Measurement) -> ControlOutput:
        c = self.comp
        ref = self._ref.fill(meas.reference)
        tau_applied = self._zero_tau if meas.tau_applied is None else np.asarray(meas.tau_applied, dtype=float)
        lam, lam_dot, phi0, phi0_dot = c.lam, c.lam_dot, c.phi0, c.phi0_dot
        tau, u_lam, u_phi0, h, psi3, sigma, m_h, m_s, xi, eps, s, eta_h, eta_s = self._core(
            meas, ref, tau_applied, lam, lam_dot, phi0, phi0_dot)
        signals = self._signals(u_lam, u_phi0, lam, lam_dot, phi0, phi0_dot, h, psi3, sigma, m_h, m_s, xi, eps, s,
                                eta_h, eta_s)
        c.advance(u_lam, u_phi0, self.ctx.control_dt)
        self.first = False
        return ControlOutput(tau, signals)

    def _signals(self, u_lam, u_phi0, lam, lam_dot, phi0, phi0_dot, h, psi3, sigma, m_h, m_s, xi, eps, s, eta_h,
                 eta_s) -> dict[str, Any]:
        """The step's logged signals (:data:`TDC_SIGNALS`, and C5's)."""
        signals = {"u_lam": u_lam, "u_phi0": u_phi0, "lam": lam, "lam_dot": lam_dot, "phi0": phi0,
                   "phi0_dot": phi0_dot, "h": h, "psi3": psi3, "sigma": sigma, "tde_margin_h": m_h,
                   "tde_margin_sigma": m_s, "xi": xi, "eps_sigma": eps}
        if self.robust:
            signals["s"], signals["eta_h"], signals["eta_sigma"] = s, eta_h, eta_s
        return signals

    def _logged_output(self, buf: np.ndarray) -> ControlOutput:
        """The step's output from a block's logged form of it (:data:`controllers._tdc_kernel.LOGGED_HEAD`'s
        layout): the torque and the signals, its arrays views of ``buf``."""
        nj = self._zero_tau.shape[0]
        u_lam, u_phi0, lam, lam_dot, phi0, phi0_dot, m_h, m_s, psi3, eta_h, eta_s = buf[1:tk.LOGGED_HEAD].tolist()
        o = tk.LOGGED_HEAD
        tau, h, xi, s = buf[o:o + nj], buf[o + nj:o + 2 * nj], buf[o + 2 * nj:o + 3 * nj], buf[o + 3 * nj:o + 4 * nj]
        sigma, eps = buf[o + 4 * nj:o + 4 * nj + 2], buf[o + 4 * nj + 2:o + 4 * nj + 4]
        return ControlOutput(tau, self._signals(u_lam, u_phi0, lam, lam_dot, phi0, phi0_dot, h, psi3, sigma, m_h, m_s,
                                                xi, eps, s, eta_h, eta_s))


class ARTDCController(TDCController):
    """C5 (see the module docstring)."""

    kind = "artdc"
    Params = ARTDCParams
    signals = ARTDC_SIGNALS
    robust = True
    tunable = gains("KP", "KD", "Kn", "Kv", "K", "Mbar", "delta_h", "eta_h0", "eta_h1", "eta_h2", "delta_sigma",
                    "eta_sigma0", "eta_sigma1", "eta_sigma2")

    @classmethod
    def derived_gains(cls, values: dict[str, Any], tuned: dict[str, Any]) -> dict[str, Any]:
        """Γ for the tuned K_P, K_D: the solution of K̄ᵀΓ + ΓK̄ = −Λ (eq. 4.9) with the Λ of the
        scenario's own K_P, K_D and Γ (the book's: Λ = diag(5, 4.6)), so that Λ > 0 holds."""
        if "KP" not in tuned and "KD" not in tuned:
            return {}
        d = {**cls.param_defaults(), **values}
        lam = lyapunov_residual(d["KP"], d["KD"], d["Gamma11"], d["Gamma12"], d["Gamma22"])
        kp, kd = float(tuned.get("KP", d["KP"])), float(tuned.get("KD", d["KD"]))
        g12 = lam[0, 0] / (2 * kp)  # the blocks of −Λ = K̄ᵀΓ + ΓK̄, solved in turn
        g22 = (lam[1, 1] / 2 + g12) / kd
        return {"Gamma11": float(kp * g22 + kd * g12 - lam[0, 1]), "Gamma12": float(g12), "Gamma22": float(g22)}


__all__ = ["ARTDCController", "ARTDCParams", "BOOK_G1", "TDCController", "TDCParams", "dual_rate",
           "inverse_inertia", "lyapunov_residual", "sat", "tde_margin"]
