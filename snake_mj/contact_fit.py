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
chain. Damping: the analytic Hertz contact has none; MuJoCo gets a very light one (1 % of
critical at 1 mm).

The impedance is kept tiny (d < 1e-3): MuJoCo's constraint force is (A + R)⁻¹ (a_ref − a_0) with
R = (1 − d)/d Â, so for d ≪ 1 it is a penalty spring of the penetration, like Hertz; with a
moderate d it would also react to the applied joint torques through a_0 (measured: at d ≈ 0.01
the book's C8 controller saw wall forces off by up to 3× and diverged).

One solimp curve cannot follow x^{3/2} over two decades (beyond its width d is constant and the
force linear): the static fit is within 2.5 % on 0.2-3 mm but 16-33 % soft at 5-8 mm, where the
C8 controller drives links. The MuJoCo plant therefore, by default, also schedules each pair's
stiffness every control step from its current penetration (:func:`secant_solref`): with a constant
tiny impedance, MuJoCo's force then equals P(δ(g)) at every control instant, and between
instants follows the secant (≈ 2 % at 1 mm for 0.05 mm of motion in one period). The fitted
curve stays in the shipped XML so the file alone is a faithful approximation on 0.2-3 mm.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from snake_mj.analytic import ChannelModel
from snake_mj.mjcf_builder import ChannelMJCF
from snake_mj.params import ChannelParams

FIT_RANGE_M = (2e-4, 3e-3)
"""Penetration range (m) over which the fit is guaranteed (and tested) to stay within 10 %."""
FIT_SPAN_M = (1e-4, 1.2e-2)
D_MIN, D_MAX = 1.2e-4, 1e-3
WALL_DAMPING_RATIO = 0.01
OUTSIDE_WEIGHT = 0.2
"""Bounds of the fitted impedance (MuJoCo clips d at 1e-4)."""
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
    return np.clip(d0 + y * (dmax - d0), 1e-4, 0.9999)  # mjMINIMP, mjMAXIMP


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

    weight = np.where(inside, 1.0, OUTSIDE_WEIGHT)

    def resid(p):
        k, si = unpack(p)
        return weight * np.log(mujoco_static_force(xs, k, si) / tgt)

    # the impedance is kept tiny (d ≤ D_MAX): MuJoCo's constraint force is
    # (A + R)⁻¹ (a_ref − a_0), so with d ≪ 1 (R = (1 − d)/d Â ≫ A) it is a pure penalty spring
    # of the penetration, like Hertz, instead of reacting to the applied torques through a_0.
    p0 = [np.log(1e6), 1.5e-4, 6e-4, np.log(1.5e-2), 0.006, 12.0]
    lb = [np.log(1e3), D_MIN, 2 * D_MIN, np.log(5e-4), 1e-3, 1.0]
    ub = [np.log(1e10), D_MAX / 2, D_MAX, np.log(1e-1), 0.95, 12.0]
    best = None
    for d0 in (1.5e-4, 3e-4):
        for power in (3.0, 12.0):
            p0[1], p0[5] = d0, power
            sol = least_squares(resid, p0, bounds=(lb, ub), loss="soft_l1", f_scale=0.01)
            err = float(np.max(np.abs(np.expm1(resid(sol.x)[inside]))))
            if err > 0.08:  # keep the guaranteed range well inside 10 %
                err += 1.0
            if best is None or err < best[0]:
                best = (err, sol.x)
    k, si = unpack(best[1])
    return k, si, best[0]


def wall_damping(model: ChannelModel, damping_ratio: float = WALL_DAMPING_RATIO) -> float:
    """Damping coefficient c (N s/m) of the wall contact: ``damping_ratio`` of critical for a unit
    mass on the Hertz stiffness at 1 mm (1.5 P/x). Very light on purpose: the Hertz law has none,
    and a velocity-proportional damping would dominate small forces."""
    x1 = 1e-3
    k1 = 1.5 * float(model.normal_force(model.channel.r_rub - x1)) / x1
    return 2.0 * damping_ratio * float(np.sqrt(k1))


@lru_cache(maxsize=8)
def fitted_channel_mjcf(channel: ChannelParams = ChannelParams(), **kw: object) -> ChannelMJCF:
    """Channel MJCF options with the fitted wall softness (unit inverse weight: scaled per pair)."""
    k, si, _ = fit_wall_softness(channel)
    d1 = float(mujoco_impedance(1e-3, si))
    c = wall_damping(ChannelModel(channel=channel))
    b = c * (1 - d1) / d1 * si[1]  # B·d/((1−d)Â) = c with B = b/d_max, Â = 1
    return ChannelMJCF(wall_solref=(-k, -b), wall_solimp=si, margin=channel.r_rub, **kw)  # type: ignore[arg-type]


SCHEDULE_IMPEDANCE = 5e-4
"""Constant impedance d of the wall pairs when their stiffness is scheduled per control step."""
SCHEDULE_FLOOR_M = 2e-4
"""Penetration below which the scheduled stiffness uses the secant at this penetration (m)."""


def secant_solref(model: ChannelModel, gap: np.ndarray, inv_weight: np.ndarray, damping_ratio: float = WALL_DAMPING_RATIO,
                  d: float = SCHEDULE_IMPEDANCE) -> np.ndarray:
    """Direct ``solref`` rows (−k, −b) giving the force P(δ(g)) at the current gap g (N) for a
    contact with constant impedance d (solimp = (d, d, ·, ·, ·)).

    From f = K d² x / ((1 − d) Â) with K = k/d: k = P (1 − d) Â / x, and a damping force
    B d/((1 − d) Â) v = c v with B = b/d: b = c (1 − d) Â.
    """
    r = model.channel.r_rub
    x = np.maximum(r - np.asarray(gap, dtype=float), SCHEDULE_FLOOR_M)
    P = model.normal_force(r - x)
    k = P * (1.0 - d) * inv_weight / x
    b = wall_damping(model, damping_ratio) * (1.0 - d) * inv_weight
    return np.column_stack([-k, -np.broadcast_to(b, k.shape)])
