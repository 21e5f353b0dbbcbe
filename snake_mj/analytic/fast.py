"""The fast nominal-model API: the analytic models' quantities through compiled kernels.

The numpy models in :mod:`snake_mj.analytic` are the reference. These functions give the same
quantities, with the numpy call signatures, through compiled (numba) kernels, so that a plant or
a controller can switch by changing an import (:mod:`snake_mj.analytic.kernels` makes the choice
for the scenario key ``kernels``); they are also meant for a user's own controller. They agree
with numpy within 1e-9 relative on any state (``tests/test_fast_kernels.py``). The models are
treated as immutable after construction::

    prepare(model) -> Prepared                       # constant arrays of a model (cached per model)
    planar_rhs(model, x, tau, *, coef=None) -> ẋ     # = PlanarModel.rhs          (book eq. 1.8)
    rk4_planar(model, x, tau, dt, *, substeps=1, coef=None) -> x(t + dt)
                                                     # = integrate.rk4_hold(PlanarModel.rhs ...)
    channel_rhs(model, x, tau, *, mu=None) -> ẋ      # = ChannelModel.rhs         (book eqs. 6.23-6.24)
    channel_loads(model, x, *, mu=None) -> [F_x; F_y; τ_e]  # = ChannelModel.loads, flat (eqs. 6.2-6.22)
    rk4_channel(model, x, tau, dt, *, substeps=1, mu=None) -> x(t + dt)
    constraint_terms(model, gait, theta, theta_dot, p_dot, lam, lam_dot, phi0, phi0_dot, *,
                     loads=None, coef=None) -> ConstraintTerms        (book eqs. 1.29-1.38)
    body_shape_torque(terms, ops, lam_dot, u_lam, u_phi0, *, KP=0.0, KD=0.0) -> τ   (book eq. 1.31)
    joint_acceleration_torque(M, bias, ops, phi_ddot) -> τ

The options after ``*`` are keyword-only (as in :func:`mujoco.rollout.rollout`), here and in the
numpy functions they mirror.

Example (one control step of a user's controller and of the analytic plant)::

    from snake_mj.analytic import fast
    terms = fast.constraint_terms(nominal, gait, theta, theta_dot, p_dot, lam, lam_dot, phi0, phi0_dot)
    tau = fast.body_shape_torque(terms, nominal.ops, lam_dot, u_lam, u_phi0, KP=KP, KD=KD)
    x = fast.rk4_planar(plant_model, x, tau, dt, substeps=substeps, coef=coef)

The kernels themselves are private (``snake_mj/analytic/_*_kernels.py``, their packed layouts in
:mod:`snake_mj.analytic._layout`, how they map to the book's equations on the documentation's
page on the compiled kernels). Arrays should be float64 and C-contiguous (other layouts or
dtypes work but compile one more specialization on first use).
"""

from __future__ import annotations

import dataclasses
import weakref
from typing import NamedTuple

import numpy as np

from snake_mj.analytic._channel_kernels import channel_loads_kernel
from snake_mj.analytic._constraint_kernels import constraint_kernel, torque_kernel
from snake_mj.analytic._layout import (
    DAMPING_FORMS,
    KIND_CHAIN,
    KIND_CHANNEL,
    KIND_PLANAR,
    WALL_LAWS,
    vec_layout,
    vec_size,
)
from snake_mj.analytic._rk4_kernel import rk4_hold_chain
from snake_mj.analytic.chain import ChainModel
from snake_mj.analytic.channel import ChannelModel
from snake_mj.analytic.constraint import ConstraintTerms, Serpenoid
from snake_mj.analytic.operators import Operators
from snake_mj.analytic.planar import PlanarModel

__all__ = [
    "ChannelLoads",
    "Prepared",
    "body_shape_torque",
    "channel_loads",
    "channel_rhs",
    "constraint_terms",
    "joint_acceleration_torque",
    "planar_rhs",
    "prepare",
    "rk4_channel",
    "rk4_planar",
    "vec_layout",
]


class Prepared(NamedTuple):
    """Constant arrays of one model for the kernels (see :func:`prepare`).

    Attributes:
        kind: ``"planar"``, ``"channel"`` or ``"chain"`` (another ChainModel: ``loads=`` only).
        prm: float64 parameter vector of the kernels.
        coef: default (tangential, normal) friction of a planar model; (μ_fric, 0) for the
            channel.
        cst: constants of the constraint kernel (:mod:`snake_mj.analytic._constraint_kernels`):
            [m l² V (n², row-major); b (n−1); prm].
        want_psi: Ψ4..ψ7 exist for this model (viscous law, CM contact).
        layout: :func:`vec_layout` of n.
        slices: the layout's slices in the order of :data:`_SLICE_ORDER`.
    """

    kind: str
    prm: np.ndarray
    coef: tuple[float, float]
    cst: np.ndarray
    want_psi: bool
    layout: dict[str, slice]
    slices: tuple[slice, ...]


_SLICE_ORDER = ("bias", "p_ddot", "scal", "g_sigma", "Psi4", "psi5", "psi6", "psi7", "h", "h_dot", "Phi", "dPhi",
                "ddPhi")
_CACHE: weakref.WeakKeyDictionary[ChainModel, Prepared] = weakref.WeakKeyDictionary()
_EMPTY1 = np.empty(0)
_EMPTY2 = np.empty((0, 0))


def prepare(model: ChainModel) -> Prepared:
    """The kernel parameters of ``model``, built once per model object (cached weakly).

    The model is treated as immutable: to change its parameters build a new model.
    """
    p = _CACHE.get(model)
    if p is not None:
        return p
    m, l, J = float(model.m), float(model.l), float(model.J)
    ml2V = m * l**2 * np.asarray(model.ops.V, dtype=np.float64)
    head = np.concatenate((ml2V.ravel(), np.asarray(model.ops.b, dtype=np.float64)))
    layout = vec_layout(model.n)
    slices = tuple(layout[k] for k in _SLICE_ORDER)
    if isinstance(model, PlanarModel):
        s = 0.0 if model.contact_s is None else float(model.contact_s)
        law = 0.0 if model.law == "viscous" else 1.0
        prm = np.array([KIND_PLANAR, m, l, J, float(model.normal_load), float(model.friction.eps_v) ** 2, s, law])
        coef = (float(model.coef[0]), float(model.coef[1]))
        want = model.law == "viscous" and model.contact_s is None
        p = Prepared("planar", prm, coef, np.concatenate((head, prm)), want, layout, slices)
    elif isinstance(model, ChannelModel):
        ch = model.channel
        prm = np.array([
            KIND_CHANNEL, m, l, J, ch.a, ch.b, ch.width, ch.r_rub, ch.k_con, float(model.hertz_c), ch.mu_fric,
            ch.k_fric, ch.eps_slip, ch.mu_tau, WALL_LAWS[ch.wall_law], DAMPING_FORMS[ch.damping],
        ], dtype=np.float64)
        p = Prepared("channel", prm, (float(ch.mu_fric), 0.0), np.concatenate((head, prm)), False, layout, slices)
    else:
        prm = np.array([KIND_CHAIN, m, l, J, 0.0, 1.0, 0.0, 0.0])
        p = Prepared("chain", prm, (0.0, 0.0), np.concatenate((head, prm)), False, layout, slices)
    _CACHE[model] = p
    return p


def planar_rhs(model: PlanarModel, x: np.ndarray, tau: np.ndarray, *,
               coef: tuple[float, float] | None = None) -> np.ndarray:
    """Compiled :meth:`PlanarModel.rhs` (book eq. 1.8): ẋ at x = (θ, p, θ̇, ṗ), torque held."""
    p = _CACHE.get(model) or prepare(model)
    if p.kind != "planar":
        raise TypeError(f"planar_rhs needs a PlanarModel, got {type(model).__name__}")
    ct, cn = p.coef if coef is None else coef
    return rk4_hold_chain(x, tau, p.prm, float(ct), float(cn), 0.0, 0)


def rk4_planar(model: PlanarModel, x: np.ndarray, tau: np.ndarray, dt: float, *, substeps: int = 1,
               coef: tuple[float, float] | None = None) -> np.ndarray:
    """Compiled ``integrate.rk4_hold(lambda y: model.rhs(y, tau, coef), x, dt, substeps)``."""
    if substeps < 1:
        raise ValueError(f"substeps = {substeps!r}: must be >= 1")
    p = _CACHE.get(model) or prepare(model)
    if p.kind != "planar":
        raise TypeError(f"rk4_planar needs a PlanarModel, got {type(model).__name__}")
    ct, cn = p.coef if coef is None else coef
    return rk4_hold_chain(x, tau, p.prm, float(ct), float(cn), float(dt), int(substeps))


def channel_rhs(model: ChannelModel, x: np.ndarray, tau: np.ndarray, *, mu: float | None = None) -> np.ndarray:
    """Compiled :meth:`ChannelModel.rhs` (book eqs. 6.23-6.24), torque held."""
    p = _CACHE.get(model) or prepare(model)
    if p.kind != "channel":
        raise TypeError(f"channel_rhs needs a ChannelModel, got {type(model).__name__}")
    return rk4_hold_chain(x, tau, p.prm, p.coef[0] if mu is None else float(mu), 0.0, 0.0, 0)


def channel_loads(model: ChannelModel, x: np.ndarray, *, mu: float | None = None) -> np.ndarray:
    """Compiled :meth:`ChannelModel.loads` as one flat vector [F_x; F_y; τ_e] (3n)."""
    p = _CACHE.get(model) or prepare(model)
    if p.kind != "channel":
        raise TypeError(f"channel_loads needs a ChannelModel, got {type(model).__name__}")
    out = np.empty(3 * model.n)
    channel_loads_kernel(np.ascontiguousarray(x, dtype=np.float64), p.prm, p.coef[0] if mu is None else float(mu),
                         out)
    return out


class ChannelLoads:
    """:func:`channel_loads` bound to one model: ``loads(x)`` writes [F_x; F_y; τ_e] into one array
    it owns and returns it (a controller's per-step call without the wrapper's lookups)."""

    def __init__(self, model: ChannelModel, *, mu: float | None = None) -> None:
        p = prepare(model)
        if p.kind != "channel":
            raise TypeError(f"ChannelLoads needs a ChannelModel, got {type(model).__name__}")
        self._prm, self._mu = p.prm, p.coef[0] if mu is None else float(mu)
        self._out = np.empty(3 * model.n)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        channel_loads_kernel(x, self._prm, self._mu, self._out)
        return self._out

    def kernel_args(self) -> tuple[np.ndarray, float, np.ndarray]:
        """(prm, μ, out): the arguments of :func:`channel_loads_kernel` after the state, for a
        compiled caller (the loop's compiled blocks); ``out`` is the array ``loads(x)`` returns."""
        return self._prm, self._mu, self._out


def rk4_channel(model: ChannelModel, x: np.ndarray, tau: np.ndarray, dt: float, *, substeps: int = 1,
                mu: float | None = None) -> np.ndarray:
    """Compiled ``integrate.rk4_hold(lambda y: model.rhs(y, tau, mu), x, dt, substeps)``."""
    if substeps < 1:
        raise ValueError(f"substeps = {substeps!r}: must be >= 1")
    p = _CACHE.get(model) or prepare(model)
    if p.kind != "channel":
        raise TypeError(f"rk4_channel needs a ChannelModel, got {type(model).__name__}")
    return rk4_hold_chain(x, tau, p.prm, p.coef[0] if mu is None else float(mu), 0.0, float(dt), int(substeps))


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
    """Compiled :func:`snake_mj.analytic.constraint.constraint_terms` (book eqs. 1.29-1.38).

    Same arguments and result (a :class:`ConstraintTerms`; its vectors are views into one
    buffer, which the instance also keeps, outside the dataclass fields, for
    :func:`body_shape_torque`). Ψ4..ψ7 (eq. 1.37) are filled for a viscous PlanarModel with CM
    contact and ``loads=None``, else None, as in numpy.
    """
    p = _CACHE.get(model) or prepare(model)
    if loads is None:
        if p.kind != "planar":
            raise TypeError("constraint_terms: a model other than PlanarModel needs loads=")
        ct, cn = p.coef if coef is None else coef
        lv = _EMPTY1
        want = p.want_psi
    else:
        ct, cn = p.coef
        Fx, Fy, te = loads
        Fx = np.asarray(Fx, dtype=np.float64)
        te = te if isinstance(te, np.ndarray) and te.shape == Fx.shape else np.broadcast_to(te, Fx.shape)
        lv = np.concatenate((Fx, np.asarray(Fy, dtype=np.float64), te))
        want = False
    M, W, v = constraint_kernel(theta, theta_dot, p_dot, p.cst, float(ct), float(cn),
                                float(gait.alpha), float(gait.delta), float(lam), float(lam_dot),
                                float(phi0), float(phi0_dot), lv, want)
    s_bias, s_pdd, s_scal, s_gs, s_P4, s_p5, s_p6, s_p7, s_h, s_hd, s_Phi, s_dPhi, s_ddPhi = p.slices
    psi1, psi2, psi3, vt, vn, f2, f3 = v[s_scal].tolist()
    if want:
        Psi4, psi5, psi6, psi7 = v[s_P4].reshape(2, 2), v[s_p5], v[s_p6], v[s_p7]
    else:
        Psi4 = psi5 = psi6 = psi7 = None
    fields = {
        "M": M, "W": W, "bias": v[s_bias], "p_ddot": v[s_pdd], "psi1": psi1, "psi2": psi2, "psi3": psi3,
        "Psi4": Psi4, "psi5": psi5, "psi6": psi6, "psi7": psi7, "vt": vt, "vn": vn, "f2": f2, "f3": f3,
        "g_sigma": v[s_gs].reshape(2, 2), "h": v[s_h], "h_dot": v[s_hd], "Phi": v[s_Phi],
        "dPhi": v[s_dPhi], "ddPhi": v[s_ddPhi],
    }
    if _FAST_TERMS:
        # the frozen dataclass's __init__ sets the 21 fields one by one through
        # object.__setattr__, every control step; installing the field dict gives the identical object
        t = _new(ConstraintTerms)
        fields["_fast_vec"] = v  # not a field: lets body_shape_torque pass one array
        _setattr(t, "__dict__", fields)
        return t
    t = ConstraintTerms(**fields)
    _setattr(t, "_fast_vec", v)
    return t


_new = object.__new__
_setattr = object.__setattr__
_TERM_FIELDS = ("M", "W", "bias", "p_ddot", "psi1", "psi2", "psi3", "Psi4", "psi5", "psi6", "psi7", "vt",
                "vn", "f2", "f3", "g_sigma", "h", "h_dot", "Phi", "dPhi", "ddPhi")
# the shortcut is used only while ConstraintTerms is a plain (dict-based) dataclass with exactly
# these fields and no __post_init__; otherwise its constructor is called
_FAST_TERMS = (
    tuple(f.name for f in dataclasses.fields(ConstraintTerms)) == _TERM_FIELDS
    and "__slots__" not in ConstraintTerms.__dict__
    and not hasattr(ConstraintTerms, "__post_init__")
)


def _gain(K: np.ndarray | float) -> tuple[float, np.ndarray]:
    if isinstance(K, np.ndarray) and K.ndim == 2:
        return 0.0, np.ascontiguousarray(K, dtype=np.float64)
    return float(K), _EMPTY2


_B_COPIES: dict[int, tuple[Operators, np.ndarray]] = {}


def _offset_vector(ops: Operators) -> np.ndarray:
    """A writeable copy of ops.b, made once per Operators object (they are lru-cached), so
    that one compiled specialization (writeable arrays) serves every caller."""
    hit = _B_COPIES.get(id(ops))
    if hit is not None and hit[0] is ops:
        return hit[1]
    b = np.array(ops.b, dtype=np.float64)
    _B_COPIES[id(ops)] = (ops, b)
    return b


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
    """Compiled :func:`snake_mj.analytic.constraint.body_shape_torque` (book eq. 1.31)::

        τ = (D M⁻¹ Dᵀ)⁻¹ [ −D M⁻¹ bias + Φ'' λ̇² + Φ' u_λ + b u_φ0 − K_P h − K_D ḣ ]

    K_P, K_D scalars (times I) or (n−1)×(n−1) matrices.
    """
    kp, KPm = _gain(KP)
    kd, KDm = _gain(KD)
    v = terms.__dict__.get("_fast_vec")
    if v is None or terms.bias.base is not v or terms.h.base is not v:
        v = _vec_from_terms(terms)  # terms made elsewhere (numpy, or copied)
    return torque_kernel(terms.M, v, _offset_vector(ops), float(lam_dot), float(u_lam), float(u_phi0), kp, kd,
                         KPm, KDm, False)


def _vec_from_terms(terms: ConstraintTerms) -> np.ndarray:
    """The constraint kernel's vector filled with the fields that torque_kernel reads."""
    n = terms.bias.shape[0]
    L = vec_layout(n)
    v = np.zeros(vec_size(n))
    for name in ("bias", "h", "h_dot", "dPhi", "ddPhi"):
        v[L[name]] = getattr(terms, name)
    return v


def joint_acceleration_torque(M: np.ndarray, bias: np.ndarray, ops: Operators, phi_ddot: np.ndarray) -> np.ndarray:
    """Compiled :func:`snake_mj.analytic.constraint.joint_acceleration_torque`::

        τ = (D M⁻¹ Dᵀ)⁻¹ [φ̈ − D M⁻¹ bias]   from M θ̈ = bias + Dᵀ τ (book eq. 1.8).

    ``ops`` is accepted for signature compatibility (D's structure is built in).
    """
    v = np.concatenate((np.asarray(bias, dtype=np.float64), np.asarray(phi_ddot, dtype=np.float64)))
    return torque_kernel(np.ascontiguousarray(M, dtype=np.float64), v, _EMPTY1, 0.0, 0.0, 0.0, 0.0, 0.0,
                         _EMPTY2, _EMPTY2, True)
