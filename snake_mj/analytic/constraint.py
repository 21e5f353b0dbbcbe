"""Serpenoid VHC and the constraint system on the VHC manifold (book eqs. 1.28-1.38).

On the manifold h ≡ 0 the head angle obeys ``θ̈_n = ψ1 + ψ2 u_λ + ψ3 u_φ0`` and, for viscous
friction at the link CM, the CM obeys ``p̈ = Ψ4 ṗ + ψ5 θ̇_n + ψ6 λ̇ + ψ7 φ̇0``. The body-frame
CM velocity (v_t, v_n) along/across the head link has ``v̇_t = f2``, ``v̇_n = f3``.
These quantities are computed here once, from one nominal model, for every controller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from snake_mj.analytic.chain import ChainModel
from snake_mj.analytic.operators import Operators
from snake_mj.analytic.planar import PlanarModel


@dataclass(frozen=True)
class Serpenoid:
    """Φ_i(λ) = α sin(λ + (i−1) δ), i = 1..n−1 (book eq. 1.28); Φ' = ∂Φ/∂λ, Φ'' = −Φ."""

    alpha: float
    delta: float
    n: int

    def _arg(self, lam: float) -> np.ndarray:
        return lam + np.arange(self.n - 1) * self.delta

    def phi(self, lam: float) -> np.ndarray:
        """Φ(λ)."""
        return self.alpha * np.sin(self._arg(lam))

    def dphi(self, lam: float) -> np.ndarray:
        """Φ'(λ) = α cos(λ + (i−1)δ)."""
        return self.alpha * np.cos(self._arg(lam))


@dataclass(frozen=True)
class ConstraintTerms:
    """Everything the book's controllers need at one measured state.

    Attributes:
        M, W: inertia and Coriolis matrices at θ.
        bias: W θ̇² + l SCθᵀ f̂_R + τ̂_e (the non-actuated right side of the θ̈ equation).
        p_ddot: p̈ = (1/nm) Eᵀ f̂_R at the state (model in use).
        psi1, psi2, psi3: head-angle dynamics θ̈_n = ψ1 + ψ2 u_λ + ψ3 u_φ0 (eq. 1.33).
        Psi4, psi5, psi6, psi7: CM dynamics on the manifold (viscous at CM only; else None).
        vt, vn: head-frame CM velocity; f2, f3 their derivatives (eqs. 1.36-1.37).
        g_sigma: [[ψ2, ψ3], [1, 0]] (book eq. 2.11).
        h, h_dot: VHC error and its rate; Phi, dPhi, ddPhi: the gait at λ.
    """

    M: np.ndarray
    W: np.ndarray
    bias: np.ndarray
    p_ddot: np.ndarray
    psi1: float
    psi2: float
    psi3: float
    Psi4: np.ndarray | None
    psi5: np.ndarray | None
    psi6: np.ndarray | None
    psi7: np.ndarray | None
    vt: float
    vn: float
    f2: float
    f3: float
    g_sigma: np.ndarray
    h: np.ndarray
    h_dot: np.ndarray
    Phi: np.ndarray
    dPhi: np.ndarray
    ddPhi: np.ndarray


def vhc_error(
    model: ChainModel,
    gait: Serpenoid,
    theta: np.ndarray,
    theta_dot: np.ndarray,
    lam: float,
    lam_dot: float,
    phi0: float,
    phi0_dot: float,
) -> tuple[np.ndarray, np.ndarray]:
    """h = Dθ − Φ(λ) − b φ0 and ḣ = Dθ̇ − Φ'(λ) λ̇ − b φ̇0 (book eq. 1.29)."""
    b = model.ops.b
    h = -np.diff(theta) - gait.phi(lam) - b * phi0
    h_dot = -np.diff(theta_dot) - gait.dphi(lam) * lam_dot - b * phi0_dot
    return h, h_dot


def manifold_state(
    model: ChainModel,
    gait: Serpenoid,
    theta_n: float,
    theta_n_dot: float,
    lam: float,
    lam_dot: float,
    phi0: float,
    phi0_dot: float,
) -> tuple[np.ndarray, np.ndarray]:
    """θ = H(Φ(λ) + b φ0) + e θ_n and its rate: a posture exactly on the VHC manifold."""
    H, b, e = model.ops.H, model.ops.b, model.ops.e
    theta = H @ (gait.phi(lam) + b * phi0) + e * theta_n
    theta_dot = H @ (gait.dphi(lam) * lam_dot + b * phi0_dot) + e * theta_n_dot
    return theta, theta_dot


def _qbar(model: PlanarModel, theta: np.ndarray, coef: tuple[float, float], vx: np.ndarray, vy: np.ndarray):
    """Q̄θ [vx; vy] for the viscous law (book eq. 1.7): returns the two halves."""
    ct, cn = coef
    c, s = np.cos(theta), np.sin(theta)
    xx = ct * c * c + cn * s * s
    yy = ct * s * s + cn * c * c
    xy = (ct - cn) * s * c
    return xx * vx + xy * vy, xy * vx + yy * vy


def constraint_terms(
    model: PlanarModel | ChainModel,
    gait: Serpenoid,
    theta: np.ndarray,
    theta_dot: np.ndarray,
    p_dot: np.ndarray,
    lam: float,
    lam_dot: float,
    phi0: float,
    phi0_dot: float,
    *,
    loads: tuple[np.ndarray, np.ndarray, np.ndarray | float] | None = None,
    coef: tuple[float, float] | None = None,
) -> ConstraintTerms:
    """Evaluate the constraint-system quantities at a measured state (book eqs. 1.31-1.38).

    Args:
        model: the nominal model. A :class:`PlanarModel` supplies ground friction itself;
            any other chain (the channel model) must pass ``loads``.
        gait: the serpenoid.
        theta, theta_dot, p_dot: measured state (p does not enter).
        lam, lam_dot, phi0, phi0_dot: compensator states.
        loads: per-link (F_x, F_y, τ_e, extra) overriding the model's friction; the channel
            controller passes its nominal wall loads and joint damping here.
        coef: friction coefficients of the nominal model (its own when None).
    """
    ops = model.ops
    n, m, l = model.n, model.m, model.l
    e, H, b = ops.e, ops.H, ops.b
    M, W = model.mw(theta)
    if loads is None:
        assert isinstance(model, PlanarModel)
        Xd, Yd = model.link_velocities(theta, theta_dot, p_dot)
        Fx, Fy, tau_e = model.ground_friction(theta, theta_dot, Xd, Yd, coef)
    else:
        Fx, Fy, tau_e = loads
    bias = W @ (theta_dot * theta_dot) + model.generalized_load(theta, Fx, Fy) + tau_e
    p_ddot = np.array([Fx.sum(), Fy.sum()]) / (n * m)

    Phi, dPhi = gait.phi(lam), gait.dphi(lam)
    ddPhi = -Phi
    eM = e @ M  # eᵀ M (M symmetric)
    eMe = float(eM @ e)
    eMH = eM @ H
    psi1 = float(e @ bias - eMH @ ddPhi * lam_dot**2) / eMe
    psi2 = -float(eMH @ dPhi) / eMe
    psi3 = -float(eMH @ b) / eMe

    Psi4 = psi5 = psi6 = psi7 = None
    if isinstance(model, PlanarModel) and model.law == "viscous" and model.contact_s is None and loads is None:
        cf = model.coef if coef is None else coef
        Nt = ops.Nt
        s, c = np.sin(theta), np.cos(theta)
        k = 1.0 / (n * m)

        def EtQ(vx, vy):
            qx, qy = _qbar(model, theta, cf, vx, vy)
            return np.array([qx.sum(), qy.sum()])

        Psi4 = -k * np.column_stack([EtQ(e, 0 * e), EtQ(0 * e, e)])

        def EtQSC(w):  # Eᵀ Q̄ SCθ w, SCθ w = [Nᵀ(s w); −Nᵀ(c w)]
            return EtQ(Nt @ (s * w), -(Nt @ (c * w)))

        psi5 = -k * l * EtQSC(e)
        psi6 = -k * l * EtQSC(H @ dPhi)
        psi7 = -k * l * EtQSC(H @ b)

    thn = theta[-1]
    u = np.array([np.cos(thn), np.sin(thn)])
    v = np.array([-np.sin(thn), np.cos(thn)])
    vt, vn = float(u @ p_dot), float(v @ p_dot)
    f2 = theta_dot[-1] * vn + float(u @ p_ddot)
    f3 = -theta_dot[-1] * vt + float(v @ p_ddot)
    h, h_dot = vhc_error(model, gait, theta, theta_dot, lam, lam_dot, phi0, phi0_dot)
    g_sigma = np.array([[psi2, psi3], [1.0, 0.0]])
    return ConstraintTerms(
        M=M, W=W, bias=bias, p_ddot=p_ddot, psi1=psi1, psi2=psi2, psi3=psi3,
        Psi4=Psi4, psi5=psi5, psi6=psi6, psi7=psi7, vt=vt, vn=vn, f2=f2, f3=f3,
        g_sigma=g_sigma, h=h, h_dot=h_dot, Phi=Phi, dPhi=dPhi, ddPhi=ddPhi,
    )


def joint_acceleration_torque(
    M: np.ndarray, bias: np.ndarray, ops: Operators, phi_ddot: np.ndarray
) -> np.ndarray:
    """The torque that gives the joint accelerations φ̈ = D θ̈ on the model (head unactuated)::

        τ = (D M⁻¹ Dᵀ)⁻¹ [ φ̈ − D M⁻¹ bias ]

    from M θ̈ = bias + Dᵀ τ (book eq. 1.8). One factorization of M serves both solves.
    """
    sol = np.linalg.solve(M, np.column_stack([bias, ops.D.T]))
    DMinv_bias = -np.diff(sol[:, 0])
    DMDt = -np.diff(sol[:, 1:], axis=0)
    return np.linalg.solve(DMDt, phi_ddot - DMinv_bias)


def body_shape_torque(
    terms: ConstraintTerms,
    ops: Operators,
    lam_dot: float,
    u_lam: float,
    u_phi0: float,
    *,
    KP: np.ndarray | float = 0.0,
    KD: np.ndarray | float = 0.0,
) -> np.ndarray:
    """The body-shape law (book eq. 1.31), giving ḧ = −K_P h − K_D ḣ on the nominal model::

        τ = (D M⁻¹ Dᵀ)⁻¹ [ −D M⁻¹ bias + Φ'' λ̇² + Φ' u_λ + b u_φ0 − K_P h − K_D ḣ ]

    ``ops`` supplies D and the offset vector b. K_P, K_D may be scalars (times I) or
    (n−1)×(n−1) matrices. With zero gains it is the torque that enforces ḧ = 0.
    """
    KPh = KP @ terms.h if np.ndim(KP) == 2 else KP * terms.h
    KDh = KD @ terms.h_dot if np.ndim(KD) == 2 else KD * terms.h_dot
    phi_ddot = terms.ddPhi * lam_dot**2 + terms.dPhi * u_lam + ops.b * u_phi0 - KPh - KDh
    return joint_acceleration_torque(terms.M, terms.bias, ops, phi_ddot)
