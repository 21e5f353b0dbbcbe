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

import numba
import numpy as np
from numba.extending import overload, register_jitable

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
from snake_mj.analytic.fast import constraint_kernel, prepare
from snake_mj.analytic.kernels import kernels
from snake_mj.params import GroundFriction
from snake_mj.protocol import ControlOutput, Measurement, Signal
from snake_mj.search_space import Bound, gains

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


@register_jitable
def sat(x: np.ndarray, delta: float) -> np.ndarray:
    """sat(x) = x/‖x‖ if ‖x‖ > δ, x/δ otherwise (book eqs. 4.12, 4.21)."""
    nx = np.sqrt(np.sum(x * x))
    return x / nx if nx > delta else x / delta


@register_jitable
def dual_rate(eta: float, x: np.ndarray, x_dot: np.ndarray, delta: float, rate1: float, rate2: float) -> float:
    """η̇ of the dual-rate law (book eqs. 4.13, 4.22)::

        η̇ = +η_i ‖x‖  if (η > 0 and xᵀẋ > 0) or η ≤ 0;   −η_i ‖x‖  if η > 0 and xᵀẋ ≤ 0,
        i = 1 if ‖x‖ ≤ δ, 2 otherwise.
    """
    nx = np.sqrt(np.sum(x * x))
    rate = rate1 if nx <= delta else rate2
    if eta <= 0 or np.sum(x * x_dot) > 0:
        return rate * nx
    return -rate * nx


def _outer(M, w, h_dot, hdd_prev, tau_prev, fphi_prev, Mbar, v, margin):
    """Outer TDC law (book eq. 3.10 / 4.12) and the margin of condition (3.9).

    ``w`` = −Φ'' λ̇² − Φ' u_λ − b u_φ0, ``v`` = K_P h + K_D ḣ (+ η_h sat(s)). Returns
    (τ, f_φ = M_h w, 1 − ‖I − M_h⁻¹ M̄_h‖₂), M_h⁻¹ = D M⁻¹ Dᵀ. ``margin``: 0 skips it (nan),
    1 for M̄_h = m̄ I (I − m̄ M_h⁻¹ is symmetric: its spectral norm is its largest |eigenvalue|),
    2 for any M̄_h (largest singular value).

    This is the reference (numpy's LAPACK solves and eigenvalues); compiled code that calls it
    (:func:`_tdc_core` inside :func:`tdc_kernel`) gets :func:`_outer_fast` instead.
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


# ------------------------------------------------------------- the compiled outer law's linear algebra
# numba's LAPACK calls copy, query workspaces and check their inputs: for these 9×9 and 10×10
# matrices that overhead is most of their cost (measured: two solves and the eigenvalues 15 µs a
# step, the hand-written Cholesky factorizations and Sturm bisection below about 3 µs).
@register_jitable
def _cholesky(A):
    """Lower L with L Lᵀ = A (A symmetric positive definite; NaN where it is not)."""
    n = A.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        d = np.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, n):
            acc = A[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / d
    return L


@register_jitable
def _chol_solve(L, b):
    """x with L Lᵀ x = b."""
    n = L.shape[0]
    y = np.empty(n)
    for i in range(n):
        acc = b[i]
        for k in range(i):
            acc -= L[i, k] * y[k]
        y[i] = acc / L[i, i]
    x = np.empty(n)
    for i in range(n - 1, -1, -1):
        acc = y[i]
        for k in range(i + 1, n):
            acc -= L[k, i] * x[k]
        x[i] = acc / L[i, i]
    return x


@register_jitable
def _extreme_eigenvalues(S):
    """(smallest, largest) eigenvalue of the symmetric matrix S: Householder reduction to a
    tridiagonal T (the same eigenvalues), then bisection on Sturm counts (the number of negative
    pivots of T − x I = the number of eigenvalues below x) down to adjacent floating-point numbers."""
    n = S.shape[0]
    A = S.copy()
    v = np.empty(n)
    p = np.empty(n)
    for k in range(n - 2):  # zero column k below the subdiagonal: A ← H A H, H = I − 2 v vᵀ / vᵀv
        sq = 0.0
        for i in range(k + 1, n):
            sq += A[i, k] * A[i, k]
        if sq == 0.0:
            continue
        alpha = -np.sqrt(sq) if A[k + 1, k] >= 0.0 else np.sqrt(sq)
        vv = 0.0
        for i in range(k + 1, n):
            v[i] = A[i, k]
        v[k + 1] -= alpha
        for i in range(k + 1, n):
            vv += v[i] * v[i]
        if vv == 0.0:
            continue
        beta = 2.0 / vv
        for i in range(k + 1, n):  # p = β A v, then q = p − (β vᵀp / 2) v, A ← A − v qᵀ − q vᵀ
            acc = 0.0
            for j in range(k + 1, n):
                acc += A[i, j] * v[j]
            p[i] = beta * acc
        K = 0.0
        for i in range(k + 1, n):
            K += v[i] * p[i]
        K *= 0.5 * beta
        for i in range(k + 1, n):
            p[i] -= K * v[i]
        for i in range(k + 1, n):
            for j in range(k + 1, n):
                A[i, j] -= v[i] * p[j] + p[i] * v[j]
        A[k + 1, k] = alpha
        A[k, k + 1] = alpha
    d = np.empty(n)
    e2 = np.zeros(n)
    lo = np.inf
    hi = -np.inf
    for i in range(n):  # Gershgorin bounds of T
        d[i] = A[i, i]
        r = 0.0
        if i > 0:
            r += abs(A[i, i - 1])
            e2[i] = A[i, i - 1] * A[i, i - 1]
        if i < n - 1:
            r += abs(A[i + 1, i])
        lo = min(lo, d[i] - r)
        hi = max(hi, d[i] + r)
    pivmin = 1e-300 * max(1.0, np.max(e2))
    # bisect both ends at once: λ_1 = the smallest x with count(x) ≥ 1, λ_n with count(x) ≥ n
    a1, b1, a2, b2 = lo, hi, lo, hi
    for _ in range(200):
        m1 = 0.5 * (a1 + b1)
        m2 = 0.5 * (a2 + b2)
        done1 = m1 <= a1 or m1 >= b1
        done2 = m2 <= a2 or m2 >= b2
        if done1 and done2:
            break
        c1 = 0
        c2 = 0
        q1 = d[0] - m1
        q2 = d[0] - m2
        for i in range(n):
            if i > 0:
                q1 = d[i] - m1 - e2[i] / q1
                q2 = d[i] - m2 - e2[i] / q2
            if abs(q1) < pivmin:
                q1 = -pivmin
            if abs(q2) < pivmin:
                q2 = -pivmin
            if q1 < 0.0:
                c1 += 1
            if q2 < 0.0:
                c2 += 1
        if not done1:
            if c1 >= 1:
                b1 = m1
            else:
                a1 = m1
        if not done2:
            if c2 >= n:
                b2 = m2
            else:
                a2 = m2
    return 0.5 * (a1 + b1), 0.5 * (a2 + b2)


def _outer_fast(M, w, h_dot, hdd_prev, tau_prev, fphi_prev, Mbar, v, margin):
    """:func:`_outer` with Cholesky solves and the extreme eigenvalues by bisection (compiled only).

    M = L Lᵀ, Y = L⁻¹ Dᵀ, M_h⁻¹ = D M⁻¹ Dᵀ = Yᵀ Y (symmetric by construction), f_φ from the
    Cholesky factor of Yᵀ Y; margin 1: the eigenvalues of I − m̄ M_h⁻¹ are 1 − m̄ λ(M_h⁻¹);
    margin 2: ‖B‖₂ = √λ_max(BᵀB), B = I − M_h⁻¹ M̄_h. Agrees with :func:`_outer` to rounding."""
    n = M.shape[0]
    nj = n - 1
    L = _cholesky(M)
    Y = np.zeros((n, nj))  # column c of Dᵀ is e_c − e_{c+1}: the forward solve starts at row c
    for c in range(nj):
        for i in range(c, n):
            acc = 1.0 if i == c else (-1.0 if i == c + 1 else 0.0)
            for k in range(c, i):
                acc -= L[i, k] * Y[k, c]
            Y[i, c] = acc / L[i, i]
    A = np.empty((nj, nj))
    for i in range(nj):
        for j in range(i, nj):
            acc = 0.0
            for k in range(n):
                acc += Y[k, i] * Y[k, j]
            A[i, j] = acc
            A[j, i] = acc
    fphi = _chol_solve(_cholesky(A), w)
    tau = np.empty(nj)
    for i in range(nj):
        mh = 0.0
        mv = 0.0
        for j in range(nj):
            mh += Mbar[i, j] * hdd_prev[j]
            mv += Mbar[i, j] * v[j]
        tau[i] = tau_prev[i] + fphi_prev[i] - mh - fphi[i] - mv
    m = np.nan
    if margin == 1:
        lo, hi = _extreme_eigenvalues(A)
        mb = Mbar[0, 0]
        m = 1.0 - max(abs(1.0 - mb * lo), abs(1.0 - mb * hi))
    elif margin == 2:
        B = np.empty((nj, nj))  # I − M_h⁻¹ M̄_h
        for i in range(nj):
            for j in range(nj):
                acc = 0.0
                for k in range(nj):
                    acc += A[i, k] * Mbar[k, j]
                B[i, j] = (1.0 if i == j else 0.0) - acc
        BtB = np.empty((nj, nj))
        for i in range(nj):
            for j in range(nj):
                acc = 0.0
                for k in range(nj):
                    acc += B[k, i] * B[k, j]
                BtB[i, j] = acc
        lo, hi = _extreme_eigenvalues(BtB)
        m = 1.0 - np.sqrt(max(hi, 0.0))
    return tau, fphi, m


@overload(_outer, jit_options={"error_model": "numpy"})
def _outer_jit(M, w, h_dot, hdd_prev, tau_prev, fphi_prev, Mbar, v, margin):
    return _outer_fast



@register_jitable
def norm2x2(a: float, b: float, c: float, d: float) -> float:
    """Spectral norm of [[a, b], [c, d]] (largest singular value, closed form)."""
    t = a * a + b * b + c * c + d * d
    det = a * d - b * c
    return np.sqrt(0.5 * (t + np.sqrt(max(t * t - 4.0 * det * det, 0.0))))


@register_jitable
def _margin_sigma(psi2: float, psi3: float, g1: np.ndarray) -> float:
    """1 − ‖I − g_σ ḡ1‖₂ with g_σ = [[ψ2, ψ3], [1, 0]] (condition 3.22)."""
    return 1.0 - norm2x2(1.0 - (psi2 * g1[0, 0] + psi3 * g1[1, 0]), -(psi2 * g1[0, 1] + psi3 * g1[1, 1]),
                         -g1[0, 0], 1.0 - g1[0, 1])


def tde_margin(g_sigma: np.ndarray, g1: np.ndarray) -> float:
    """1 − ‖I − g_σ ḡ1‖₂, the margin of condition (3.22) (negative = violated)."""
    return float(_margin_sigma(float(g_sigma[0, 0]), float(g_sigma[0, 1]), np.asarray(g1, dtype=float)))


def _put(dst: np.ndarray, start: int, src: np.ndarray) -> None:
    """dst[start : start + len(src)] = src (numpy; compiled code gets :func:`_put_jit`'s loop)."""
    dst[start: start + src.shape[0]] = src


@overload(_put, jit_options={"error_model": "numpy"})
def _put_jit(dst, start, src):
    # numba compiles an array slice assignment with its shape-mismatch error message, i.e. its
    # string formatting: the seven of _tdc_core cost about 3 s of the first compilation (measured
    # with cProfile, numba 0.68); the loop writes the same values
    def impl(dst, start, src):
        for i in range(src.shape[0]):
            dst[start + i] = src[i]

    return impl


# the history vector of one controller: [u_σ(t−γ) (2), σ(t−γ) (2), desired −σ̇ of the last period (2),
# η_h, η_σ, f_φ(t−γ), ḣ(t−γ), desired −ḧ of the last period, s(t−γ) (n−1 each)]
_U, _SIG, _R, _ETA_H, _ETA_S, _VEC = 0, 2, 4, 6, 7, 8


@register_jitable
def _tdc_core(M, h, h_dot, dPhi, ddPhi, b, vt, psi2, psi3, thn, thn_dot, lam_dot, ref, prm, Mbar, g1, st,
              tau_applied, first, robust, margin, dt):
    """One step of C4 (``robust`` False) or C5 after the nominal terms (eqs. 3.10, 3.20, 4.12, 4.21,
    4.13, 4.22). ``ref`` = (θ_ref, θ̇_ref, v_ref, v̇_ref, θ̈_ref); ``prm`` = (K_P, K_D, K_n, K_v, K,
    δ_h, η_h1, η_h2, δ_σ, η_σ1, η_σ2, Γ12, Γ22); ``st`` the history vector, advanced in place.
    Returns (τ, u_λ, u_φ0, σ, margin 3.9, margin 3.22, ξ, ε_σ, s, η_h, η_σ) (ξ, ε_σ of the last
    period; η of this one). Runs as numpy and, inside :func:`tdc_kernel`, compiled.
    """
    nj = h.shape[0]
    KP, KD, Kn, Kv, K = prm[0], prm[1], prm[2], prm[3], prm[4]
    fphi_prev = st[_VEC: _VEC + nj]
    hdot_prev = st[_VEC + nj: _VEC + 2 * nj]
    v_prev = st[_VEC + 2 * nj: _VEC + 3 * nj]
    s_prev = st[_VEC + 3 * nj: _VEC + 4 * nj]
    sigma = np.empty(2)
    sigma[0] = (thn_dot - ref[1]) + Kn * (thn - ref[0])
    sigma[1] = lam_dot + Kv * (vt - ref[2])
    if first:  # no history: delayed values zero (spec 30), the robot at rest
        hdd_p, sdot_p, tau_p = np.zeros(nj), np.zeros(2), np.zeros(nj)
    else:  # backward differences over the last period, paired with its applied torque
        hdd_p = (h_dot - hdot_prev) / dt
        sdot_p = (sigma - st[_SIG: _SIG + 2]) / dt
        tau_p = tau_applied
    xi = hdd_p + v_prev  # TDE errors of the last period (Fig. 3.9): achieved minus desired
    eps = sdot_p + st[_R: _R + 2]
    eta_h, eta_s = st[_ETA_H], st[_ETA_S]
    s = np.zeros(nj)
    rh = np.zeros(nj)
    rs = np.zeros(2)
    if robust:
        s = prm[11] * h + prm[12] * h_dot  # Bᵀ Γ h̄ (eq. 4.12)
        rh = eta_h * sat(s, prm[5])
        rs = eta_s * sat(sigma, prm[8])
    r = K * sigma + rs
    u = st[_U: _U + 2] - g1 @ (r + sdot_p)  # eq. 3.20 / 4.21
    w = -(ddPhi * lam_dot * lam_dot + dPhi * u[0] + b * u[1])
    v = KP * h + KD * h_dot + rh
    tau, fphi, m_h = _outer(M, w, h_dot, hdd_p, tau_p, fphi_prev, Mbar, v, margin)  # eq. 3.10 / 4.12
    m_s = _margin_sigma(psi2, psi3, g1)
    if robust:  # dual-rate gains (4.13, 4.22), explicit Euler over the period
        s_dot = np.zeros(nj) if first else (s - s_prev) / dt
        st[_ETA_H] = eta_h + dual_rate(eta_h, s, s_dot, prm[5], prm[6], prm[7]) * dt
        st[_ETA_S] = eta_s + dual_rate(eta_s, sigma, sdot_p, prm[8], prm[9], prm[10]) * dt
        _put(st, _VEC + 3 * nj, s)
    _put(st, _U, u)
    _put(st, _SIG, sigma)
    _put(st, _R, r)
    _put(st, _VEC, fphi)
    _put(st, _VEC + nj, h_dot)
    _put(st, _VEC + 2 * nj, v)
    return tau, u[0], u[1], sigma, m_h, m_s, xi, eps, s, eta_h, eta_s


@numba.njit(cache=True)
def tdc_kernel(theta, theta_dot, p_dot, cst, prm, Mbar, g1, comp, ref, st, tau_applied, first, robust, margin, loads,
               out):
    """The whole C4/C5 step compiled: the nominal terms (:func:`snake_mj.analytic.fast.constraint_kernel`,
    inertia only: ``loads`` zero) and :func:`_tdc_core`. ``prm`` = [_tdc_core's prm (13); α, δ,
    Te; b (n − 1)]. Writes [τ, h, ξ, s (n − 1 each); σ, ε_σ (2 each)] into ``out`` and returns
    (u_λ, u_φ0, margin 3.9, margin 3.22, ψ3, η_h, η_σ): returned arrays would cost about 1 µs each
    to box (measured), a buffer the caller allocates 0.2 µs."""
    n = theta.shape[0]
    nj = n - 1
    alpha, delta, dt = prm[13], prm[14], prm[15]
    b = prm[16: 16 + nj]
    M, W, vec = constraint_kernel(theta, theta_dot, p_dot, cst, 0.0, 0.0, alpha, delta, comp[0], comp[1], comp[2],
                                  comp[3], loads, False)
    o = 23 + n
    h, h_dot = vec[o: o + nj].copy(), vec[o + nj: o + 2 * nj].copy()
    dPhi, ddPhi = vec[o + 3 * nj: o + 4 * nj], vec[o + 4 * nj: o + 5 * nj]
    psi2, psi3, vt = vec[n + 3], vec[n + 4], vec[n + 5]
    tau, u_lam, u_phi0, sigma, m_h, m_s, xi, eps, s, eta_h, eta_s = _tdc_core(
        M, h, h_dot, dPhi, ddPhi, b, vt, psi2, psi3, theta[n - 1], theta_dot[n - 1], comp[1], ref, prm[:13], Mbar, g1,
        st, tau_applied, first, robust, margin, dt)
    for i in range(nj):
        out[i] = tau[i]
        out[nj + i] = h[i]
        out[2 * nj + i] = xi[i]
        out[3 * nj + i] = s[i]
    for i in range(2):
        out[4 * nj + i] = sigma[i]
        out[4 * nj + 2 + i] = eps[i]
    return u_lam, u_phi0, m_h, m_s, psi3, eta_h, eta_s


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
    kernel_family = "tdc_kernel"  # controllers/tdc.py
    Params = TDCParams
    signals = TDC_SIGNALS
    robust = False
    tunable = gains("KP", "KD", "Kn", "Kv", "K", "Mbar")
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
        self.k = kernels(ctx.kernels)
        self._zero_loads = (np.zeros(n), np.zeros(n), np.zeros(n))
        self.Mbar = _as_matrix(p.Mbar, n - 1, "Mbar")
        ev = np.linalg.eigvalsh(0.5 * (self.Mbar + self.Mbar.T))
        require("Mbar", bool(np.allclose(self.Mbar, self.Mbar.T)) and ev[0] > 0, p.Mbar,
                f"M̄_h must be symmetric positive definite (eigenvalues {ev.min():.3g}..{ev.max():.3g})")
        self._margin_mode = 1 if np.array_equal(self.Mbar, self.Mbar[0, 0] * np.eye(n - 1)) else 2
        g_straight = self.k.constraint_terms(self.model, self.gait, np.zeros(n), np.zeros(n), np.zeros(2), 0.0, 0.0,
                                             0.0, 0.0, loads=self._zero_loads).g_sigma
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
        if self.k.name == "numba":
            self._cst = prepare(self.model).cst
            self._loads_vec = np.zeros(3 * n)
            self._kprm = np.concatenate((self._prm, [self.gait.alpha, self.gait.delta, ctx.control_dt], self._b))
        super().__init__(ctx, p)

    def reset(self) -> None:
        n = self.ctx.robot.n
        self.comp = Compensator()
        self.first = True
        self.st = np.zeros(_VEC + 4 * (n - 1))
        self.st[_ETA_H] = float(getattr(self.params, "eta_h0", 0.0))
        self.st[_ETA_S] = float(getattr(self.params, "eta_sigma0", 0.0))

    def history(self, **values: Any) -> None:
        """Set entries of the one-period history (for tests): u_prev, sigma_prev, r_prev, eta_h,
        eta_sigma, fphi_prev, hdot_prev, v_prev, s_prev; also marks the history as present."""
        nj = self.ctx.robot.n - 1
        where = dict(u_prev=slice(_U, _U + 2), sigma_prev=slice(_SIG, _SIG + 2), r_prev=slice(_R, _R + 2),
                     eta_h=slice(_ETA_H, _ETA_H + 1), eta_sigma=slice(_ETA_S, _ETA_S + 1),
                     fphi_prev=slice(_VEC, _VEC + nj), hdot_prev=slice(_VEC + nj, _VEC + 2 * nj),
                     v_prev=slice(_VEC + 2 * nj, _VEC + 3 * nj), s_prev=slice(_VEC + 3 * nj, _VEC + 4 * nj))
        for k, v in values.items():
            self.st[where[k]] = v
        self.first = False

    @property
    def eta_h(self) -> float:
        return float(self.st[_ETA_H])

    @property
    def eta_sigma(self) -> float:
        return float(self.st[_ETA_S])

    def step(self, meas: Measurement) -> ControlOutput:
        c = self.comp
        ref = self._ref.fill(meas.reference)
        tau_applied = self._zero_tau if meas.tau_applied is None else np.asarray(meas.tau_applied, dtype=float)
        lam, lam_dot, phi0, phi0_dot = c.lam, c.lam_dot, c.phi0, c.phi0_dot
        if self.k.name == "numba":
            comp = self._comp
            comp[0], comp[1], comp[2], comp[3] = lam, lam_dot, phi0, phi0_dot
            nj = self._zero_tau.shape[0]
            buf = np.empty(4 * nj + 4)
            u_lam, u_phi0, m_h, m_s, psi3, eta_h, eta_s = tdc_kernel(
                meas.theta, meas.theta_dot, meas.p_dot, self._cst, self._kprm, self.Mbar, self.g1, comp, ref, self.st,
                tau_applied, self.first, self.robust, self._margin_mode, self._loads_vec, buf)
            tau, h, xi, s = buf[:nj], buf[nj: 2 * nj], buf[2 * nj: 3 * nj], buf[3 * nj: 4 * nj]
            sigma, eps = buf[4 * nj: 4 * nj + 2], buf[4 * nj + 2:]
        else:
            t = self.k.constraint_terms(self.model, self.gait, meas.theta, meas.theta_dot, meas.p_dot, lam, lam_dot,
                                        phi0, phi0_dot, loads=self._zero_loads)
            h, psi3 = np.array(t.h), t.psi3
            tau, u_lam, u_phi0, sigma, m_h, m_s, xi, eps, s, eta_h, eta_s = _tdc_core(
                t.M, h, np.array(t.h_dot), t.dPhi, t.ddPhi, self._b, t.vt, t.psi2, t.psi3, float(meas.theta[-1]),
                float(meas.theta_dot[-1]), lam_dot, ref, self._prm, self.Mbar, self.g1, self.st, tau_applied,
                self.first, self.robust, self._margin_mode, self.ctx.control_dt)
        signals = {"u_lam": u_lam, "u_phi0": u_phi0, "lam": lam, "lam_dot": lam_dot, "phi0": phi0,
                   "phi0_dot": phi0_dot, "h": h, "psi3": psi3, "sigma": sigma, "tde_margin_h": m_h,
                   "tde_margin_sigma": m_s, "xi": xi, "eps_sigma": eps}
        if self.robust:
            signals["s"], signals["eta_h"], signals["eta_sigma"] = s, eta_h, eta_s
        c.advance(u_lam, u_phi0, self.ctx.control_dt)
        self.first = False
        return ControlOutput(tau, signals)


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
           "inverse_inertia", "lyapunov_residual", "norm2x2", "sat", "tde_margin", "tdc_kernel"]
