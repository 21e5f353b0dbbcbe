"""The three laws of the book's VHC controllers, each with its own gains (book §1.5-1.6).

C1 (:mod:`controllers.baseline`) and C8 (:mod:`controllers.channel_baseline`) compose them; the
robust controllers of chapters 2-6 reuse the pieces they keep (e.g. the body-shape law with a
sliding-mode or time-delay term in place of the head-angle loop)::

    head angle (1.40):  u_φ0 = −(θ̃̇_n + k_n θ̃_n) / (ε ψ3) − k1 φ0 − k2 φ̇0
    velocity   (1.45):  u_λ  = −K_z (λ̇ + K_λ ṽ_t) − K_λ (f2 − v̇_ref)
    body shape (1.31):  τ = (D M⁻¹ Dᵀ)⁻¹ [ −D M⁻¹ bias + Φ'' λ̇² + Φ' u_λ + b u_φ0 − K_P h − K_D ḣ ]

with θ̃_n = θ_n − θ_ref, θ̃̇_n = θ̇_n − θ̇_ref, ṽ_t = v_t − v_ref.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from controllers.base import Compensator, ReferenceVector, require
from snake_mj.analytic.constraint import ConstraintTerms, Serpenoid, body_shape_torque
from snake_mj.analytic.operators import Operators
from snake_mj.protocol import CompiledLaw, ControlOutput, Measurement
from snake_mj.tunable import Bound, sampled_data_bound


@dataclass(frozen=True)
class HeadingGains:
    """Gains of the head-angle law (1.40): ε (singular-perturbation parameter, > 0), k_n (1/s),
    k1 (1/s²), k2 (1/s) of the offset compensator."""

    eps: float
    kn: float
    k1: float
    k2: float

    def __post_init__(self) -> None:
        require("eps", self.eps > 0, self.eps, "must be > 0")


@dataclass(frozen=True)
class VelocityGains:
    """Gains of the velocity law (1.45): K_z (1/s), K_λ (rad/m)."""

    Kz: float
    Klam: float


@dataclass(frozen=True)
class BodyShapeGains:
    """Gains of the body-shape law (1.31): K_P (1/s²), K_D (1/s), scalars times I."""

    KP: float
    KD: float


def head_angle_law(g: HeadingGains, comp: Compensator, psi3: float, th_err: float, th_err_dot: float) -> float:
    """u_φ0 of book eq. 1.40."""
    return -(th_err_dot + g.kn * th_err) / (g.eps * psi3) - g.k1 * comp.phi0 - g.k2 * comp.phi0_dot


def velocity_law(g: VelocityGains, comp: Compensator, vt_err: float, f2: float, speed_dot_ref: float) -> float:
    """u_λ of book eq. 1.45 (f2 = v̇_t of eq. 1.37)."""
    return -g.Kz * (comp.lam_dot + g.Klam * vt_err) - g.Klam * (f2 - speed_dot_ref)


def body_shape_law(g: BodyShapeGains, terms: ConstraintTerms, ops: Operators, comp: Compensator, u_lam: float,
                   u_phi0: float, *, torque: Callable = body_shape_torque) -> np.ndarray:
    """τ of book eq. 1.31: ḧ = −K_P h − K_D ḣ on the nominal model (``torque``: the numpy or the
    compiled implementation of :func:`snake_mj.analytic.constraint.body_shape_torque`)."""
    return torque(terms, ops, comp.lam_dot, u_lam, u_phi0, KP=g.KP, KD=g.KD)


def loop_bounds(control_dt: float, *keys: str) -> dict[str, Bound]:
    """The sampled-data bound K·Te < 2 on the damping or first-order gains of loops that a law
    closes on its nominal model with the input held over Te: the body shape's K_D (1.31 inverts
    the nominal inertia, so ḧ + K_D ḣ + K_P h = 0 and Jury's test of its held-input
    discretization needs K_D Te < 2), the velocity loop's K_z (1.45: first order in λ̇ + K_λ ṽ_t),
    and the same roles in the other laws (TDC's K, the flat outputs' K_a1, K_n1, K_{n+1})."""
    return sampled_data_bound(control_dt, *keys, what=" (held input over Te)")


def f2_of(terms: ConstraintTerms, form: str, p_dot: np.ndarray, theta_n_dot: float, theta_n: float,
          comp: Compensator) -> float:
    """f2 = v̇_t (book eq. 1.37) in the chosen form (see the module docstring)."""
    if form == "manifold" and terms.Psi4 is not None:
        p_ddot = terms.Psi4 @ p_dot + terms.psi5 * theta_n_dot + terms.psi6 * comp.lam_dot + terms.psi7 * comp.phi0_dot
        u = np.array([np.cos(theta_n), np.sin(theta_n)])
        return float(theta_n_dot * terms.vn + u @ p_ddot)
    return terms.f2


def c1_step(heading: HeadingGains, velocity: VelocityGains, body: BodyShapeGains, dt: float, comp: Compensator,
            terms: ConstraintTerms, ops, meas: Measurement, f2: float, *, torque=body_shape_torque) -> ControlOutput:
    """One period of C1's three laws on evaluated constraint terms; advances ``comp``.

    Shared by C1 and C8 (which differ only in the nominal loads inside ``terms`` and in f2).
    """
    ref = meas.reference
    th_err = float(meas.theta[-1] - ref.heading)
    th_err_dot = float(meas.theta_dot[-1] - ref.heading_dot)
    vt_err = terms.vt - ref.speed
    u_phi0 = head_angle_law(heading, comp, terms.psi3, th_err, th_err_dot)
    u_lam = velocity_law(velocity, comp, vt_err, f2, ref.speed_dot)
    tau = body_shape_law(body, terms, ops, comp, u_lam, u_phi0, torque=torque)
    signals = dict(u_lam=u_lam, u_phi0=u_phi0, lam=comp.lam, lam_dot=comp.lam_dot, phi0=comp.phi0,
                   phi0_dot=comp.phi0_dot, h=terms.h, psi3=terms.psi3)
    comp.advance(u_lam, u_phi0, dt)
    return ControlOutput(tau=tau, signals=signals)


EMPTY_LOADS = np.empty(0)
"""The nominal loads :class:`FusedC1` takes when its model computes its own (C1, C2, C3; C8 passes the channel's)."""


class FusedC1:
    """A VHC controller's step through :func:`controllers._c1_kernel.c1_kernel` (``kernels =
    "numba"``): C1 (ground friction of the nominal model), C8 (the channel's nominal loads passed
    in) and, with ``mode = 1``, the sliding-mode law of C2/C3 (its switching gain η set by
    :meth:`set_eta`)."""

    mode = 0

    def __init__(self, model, gait: Serpenoid, gains: np.ndarray, dt: float) -> None:
        from controllers._c1_kernel import GAINS, c1_kernel, c1_params
        from snake_mj.analytic import fast

        self.kernel = c1_kernel
        prep = fast.prepare(model)
        gains = np.asarray(gains, dtype=float)
        self.prm = c1_params(prep.coef[0], prep.coef[1], float(gait.alpha), float(gait.delta), float(dt), gains,
                             model.ops.b, prep.cst)
        self.gains = self.prm[GAINS]  # a view: the kernel reads the gains from prm
        self.dt = dt
        self._nj = model.n - 1
        self._ref = ReferenceVector()  # the kernel's reference input
        self._eta = float(self.gains[2])

    def set_eta(self, eta: float) -> None:
        """The sliding-mode switching gain η of this period (mode 1)."""
        self.gains[2] = eta
        self._eta = float(eta)

    @classmethod
    def c1(cls, model, gait: Serpenoid, heading: HeadingGains, velocity: VelocityGains, body: BodyShapeGains,
           dt: float) -> FusedC1:
        return cls(model, gait, [heading.eps, heading.kn, heading.k1, heading.k2, velocity.Kz, velocity.Klam,
                                 body.KP, body.KD], dt)

    def __call__(self, meas: Measurement, c: Compensator, loads: np.ndarray, want_psi: bool,
                 manifold_f2: bool) -> ControlOutput:
        r = meas.reference
        rv = self._ref
        ref = rv.array if r is rv._last else rv.fill(r)  # the same Reference object every step of a run
        lam, lam_dot, phi0, phi0_dot = c.lam, c.lam_dot, c.phi0, c.phi0_dot
        nj = self._nj
        tau, h = np.empty(nj), np.empty(nj)
        # the kernel also advances the compensator (Compensator.advance's operations)
        u_lam, u_phi0, psi3, s1, s2, c.lam, c.lam_dot, c.phi0, c.phi0_dot = self.kernel(
            meas.theta, meas.theta_dot, meas.p_dot, self.prm, lam, lam_dot, phi0, phi0_dot, ref, loads,
            want_psi, manifold_f2, self.mode, tau, h)
        signals = {"u_lam": u_lam, "u_phi0": u_phi0, "lam": lam, "lam_dot": lam_dot, "phi0": phi0,
                   "phi0_dot": phi0_dot, "h": h, "psi3": psi3}
        if self.mode == 1:
            signals["sigma"] = np.array((s1, s2))
            signals["eta"] = self._eta
        return ControlOutput(tau, signals)


def c1_compiled_law(controller, fused: FusedC1, want_psi: bool, manifold_f2: bool,
                    adaptive: tuple[float, float] | None = None, loads=None) -> CompiledLaw:
    """The law of ``fused`` (C1 in mode 0, C2/C3 in mode 1) as the loop's compiled blocks run it
    (:class:`snake_mj.protocol.CompiledLaw`, family ``"c1"``): the state is the compensator of
    ``controller.comp`` and, in mode 1, the switching gain ``controller.gain()``; ``adaptive`` =
    (μ, η̄) for C3's η̇ of book eq. 2.34, whose η the block advances and stores as ``controller.eta``.
    With ``loads`` (C8's :class:`snake_mj.analytic.fast.ChannelLoads`) the family is ``"c8"``: the
    block computes the nominal wall loads at each period's measurement, as C8's step does."""
    state = np.zeros(5)
    mu, eta_bar = adaptive if adaptive is not None else (0.0, 0.0)
    opts = np.array([want_psi, manifold_f2, fused.mode, adaptive is not None, mu, eta_bar, fused.dt], dtype=float)
    sliding = fused.mode == 1

    def load() -> None:
        c = controller.comp
        state[0], state[1], state[2], state[3] = c.lam, c.lam_dot, c.phi0, c.phi0_dot
        state[4] = controller.gain() if sliding else 0.0

    def store() -> None:
        c = controller.comp
        c.lam, c.lam_dot, c.phi0, c.phi0_dot = state[:4].tolist()
        if sliding:
            fused.set_eta(float(fused.gains[2]))  # the η of the block's last period, as set_eta left it
        if adaptive is not None:
            controller.eta = float(state[4])

    if loads is None:
        return CompiledLaw("c1", (fused.prm, opts, state, EMPTY_LOADS), load, store)
    prm, mu, out = loads.kernel_args()
    return CompiledLaw("c8", (fused.prm, opts, state, out, np.empty(2 * fused._nj + 6), prm, mu), load, store)


__all__ = ["EMPTY_LOADS", "BodyShapeGains", "FusedC1", "HeadingGains", "VelocityGains", "body_shape_law",
           "c1_compiled_law", "c1_step", "f2_of", "head_angle_law", "loop_bounds", "velocity_law"]
