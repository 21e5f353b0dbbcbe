"""Wall-contact softness of the MuJoCo channel, fitted to the Hertz law of spec 20.

MuJoCo's soft contact, with impedance d(x) from ``solimp`` and a direct (negative) ``solref``
stiffness, holds a static load with the force (measured in ``tests/test_mujoco_models.py``)::

    f(x) = K d(x)² x / ((1 − d(x)) Â),      K = k / d_max²

where x = margin − distance is the penetration into the contact margin and Â is MuJoCo's
diagonal approximation of the inverse inertia in contact space, ``body_invweight0[body, 0]`` for
a link against the (static) wall. Spec 20's law is ``P(δ(x))`` with the logistic gate δ and
x = r_rub − g when the margin equals r_rub. We fit (k, d0, d_max, width, midpoint, power) so that
f/Â-scaled matches P(δ(x)) on 0.2-3 mm, then give every link-wall pair the stiffness
``k Â_i`` (and damping ``b Â_i``): the same force law on every link, whatever its place in the
chain. Damping: the analytic Hertz contact has none; MuJoCo gets a light one (about 5 % of
critical at 1 mm) so that impacts do not ring.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from snake_mj.analytic import ChannelModel
from snake_mj.mjcf_builder import ChannelMJCF
from snake_mj.params import ChannelParams

FIT_RANGE_M = (2e-4, 3e-3)
"""Penetration range (m) over which the fit is guaranteed (and tested) to stay within 10 %."""
FIT_SPAN_M = (1e-4, 6e-3)
"""Penetration range (m) the fit uses, wider than the guaranteed range to keep the ends sane."""


def mujoco_impedance(x: np.ndarray, solimp: tuple[float, ...]) -> np.ndarray:
    """MuJoCo's impedance d(x) for solimp (d0, d_max, width, midpoint, power)."""
    d0, dmax, width, mid, power = solimp
    u = np.clip(np.asarray(x, dtype=float) / width, 0.0, 1.0)
    y = np.where(
        u <= mid,
        u**power / mid ** (power - 1),
        1.0 - (1.0 - u) ** power / (1.0 - mid) ** (power - 1),
    )
    return np.clip(d0 + y * (dmax - d0), 1e-4, 0.9999)


def mujoco_static_force(x: np.ndarray, k: float, solimp: tuple[float, ...], inv_weight: float = 1.0) -> np.ndarray:
    """Static normal force (N) of a MuJoCo contact with direct stiffness ``solref = (−k, ·)``."""
    d = mujoco_impedance(x, solimp)
    K = k / solimp[1] ** 2
    return K * d * d * np.asarray(x) / ((1.0 - d) * inv_weight)


def target_force(x: np.ndarray, channel: ChannelParams) -> np.ndarray:
    """Spec 20's wall force at penetration x into the r_rub layer: P(δ(r_rub − x))."""
    model = ChannelModel(channel=channel)
    return model.normal_force(channel.r_rub - np.asarray(x, dtype=float))


@lru_cache(maxsize=8)
def fit_wall_softness(channel: ChannelParams = ChannelParams()) -> tuple[float, tuple[float, ...], float]:
    """Fit (k, solimp) and return them with the worst relative error on ``FIT_RANGE_M``."""
    from scipy.optimize import least_squares

    xs = np.geomspace(FIT_SPAN_M[0], FIT_SPAN_M[1], 80)
    inside = (xs >= FIT_RANGE_M[0]) & (xs <= FIT_RANGE_M[1])
    tgt = target_force(xs, channel)

    def unpack(p):
        logk, d0, dmax, logw, mid, power = p
        return float(np.exp(logk)), (float(d0), float(dmax), float(np.exp(logw)), float(mid), float(power))

    def resid(p):
        k, si = unpack(p)
        return np.log(mujoco_static_force(xs, k, si) / tgt)

    p0 = [np.log(2000.0), 0.05, 0.95, np.log(4e-3), 0.5, 1.5]
    lb = [np.log(1.0), 1e-4, 0.01, np.log(5e-4), 1e-3, 1.0]
    ub = [np.log(1e7), 0.5, 0.9999, np.log(5e-2), 0.95, 12.0]
    best = None
    for d0 in (0.01, 0.05, 0.2):
        for power in (1.0, 2.0, 3.0):
            p0[1], p0[5] = d0, power
            sol = least_squares(resid, p0, bounds=(lb, ub), loss="soft_l1", f_scale=0.01)
            err = float(np.max(np.abs(np.expm1(resid(sol.x)[inside]))))
            if best is None or err < best[0]:
                best = (err, sol.x)
    k, si = unpack(best[1])
    return k, si, best[0]


@lru_cache(maxsize=8)
def fitted_channel_mjcf(channel: ChannelParams = ChannelParams(), **kw: object) -> ChannelMJCF:
    """Channel MJCF options with the fitted wall softness (unit inverse weight: scaled per pair)."""
    k, si, _ = fit_wall_softness(channel)
    # light damping: 5 % of critical for a unit mass on the 1 mm tangent stiffness
    x1 = 1e-3
    k1 = float((target_force(x1 * 1.01, channel) - target_force(x1 * 0.99, channel)) / (0.02 * x1))
    d1 = float(mujoco_impedance(x1, si))
    c = 2 * 0.05 * np.sqrt(k1)
    b = c * (1 - d1) / d1 * si[1]  # B·d/((1−d)Â) = c with B = b/d_max, Â = 1
    return ChannelMJCF(wall_solref=(-k, -b), wall_solimp=si, margin=channel.r_rub, **kw)  # type: ignore[arg-type]
