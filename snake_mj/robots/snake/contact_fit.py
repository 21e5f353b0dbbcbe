"""Wall-contact softness of the MuJoCo channel, fitted to the Hertz wall law of book eqs. 6.8-6.10.

MuJoCo's soft contact, with impedance d(x) from ``solimp`` and a direct (negative) ``solref``
stiffness, holds a static load with the force (measured in ``tests/test_mujoco_models.py``)::

    f(x) = K d(x)² x / ((1 − d(x)) Â),      K = k / d_max²

where x = margin − distance is the penetration into the contact margin and Â is MuJoCo's
diagonal approximation of the inverse inertia in contact space, ``body_invweight0[body, 0]`` for
a link against the (static) wall. The book's law is ``P(δ(x)) = c δ^{3/2}`` (Hertz, c = 4/3 E*√R)
with the logistic gate δ and x = r_rub − g when the margin equals r_rub. Every link-wall pair gets
the stiffness ``k Â_i`` (and damping ``b Â_i``): the same force law on every link, whatever its
place in the chain. Damping: the analytic Hertz contact has none; MuJoCo gets a very light one
(1 % of critical at 1 mm).

**What is fitted, and why only three numbers.** Since d ≪ 1, f ≈ k (d/d_max)² x: the force sees
d_max only through the ratio d0/d_max (and through 1/(1 − d) ≈ 1 + 5e-4), and the solimp
midpoint trades against that ratio as long as the midpoint lies below the fitted span (the curve
there is ``1 − (1 − u)^p/(1 − mid)^(p−1)``). A fit of all five solimp numbers is therefore a flat
valley: measured, two CPUs whose numpy differs in the last bits landed 10 % apart in d0 and d_max
with force curves equal to 1e-5. So d_max, the midpoint and the power are fixed
(:data:`WALL_D_MAX`, :data:`WALL_MIDPOINT`, :data:`WALL_POWER`; d_max equals the scheduled
impedance, the power is the largest a fit with it free ran into) and only (k, d0/d_max, width) are
fitted: the problem then has a unique minimum (inputs perturbed at 1e-12 move the fit by ≤ 2e-9
relative; ``tests/test_contact_fit.py``). Because P scales with c, the fit is made per unit c and
depends only on (r_rub, k_con); the result for Table 6.1 is kept as constants
(:data:`TABLE_6_1_FIT`), and a test refits and checks them.

The impedance is kept tiny (d ≤ 1e-3): MuJoCo's constraint force is (A + R)⁻¹ (a_ref − a_0) with
R = (1 − d)/d Â, so for d ≪ 1 it is a penalty spring of the penetration, like Hertz; with a
moderate d it would also react to the applied joint torques through a_0 (measured: at d ≈ 0.01
the book's C8 controller saw wall forces off by up to 3× and diverged).

One solimp curve cannot follow x^{3/2} over two decades (beyond its width d is constant and the
force linear): the static fit is within 2.2 % on 0.2-3 mm but soft beyond 5 mm, where the C8
controller drives links. The MuJoCo plant therefore, by default, schedules each pair's stiffness
every control step from its current penetration (:func:`secant_solref`): with a constant tiny
impedance, MuJoCo's force then equals P(δ(g)) at every control instant, and between instants
follows the secant (≈ 2 % at 1 mm for 0.05 mm of motion in one period). The scheduled plant needs
no fit at all (it overwrites stiffness and impedance at reset); the static fit seeds the shipped
XML, so that the file alone is a faithful approximation on 0.2-3 mm, and the unscheduled option
``hertz_schedule = False``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from snake_mj.analytic import ChannelModel
from snake_mj.params import ChannelParams

FIT_RANGE_M = (2e-4, 3e-3)
"""Penetration range (m) over which the fit is guaranteed (and tested) to stay within 10 %."""
FIT_SPAN_M = (1e-4, 1.2e-2)
"""Penetration range (m) the fit uses, wider than the guaranteed range to keep the ends sane."""
OUTSIDE_WEIGHT = 0.2
"""Weight of the residuals outside ``FIT_RANGE_M``."""
WALL_D_MAX = 5e-4
"""Fixed solimp d_max (not identifiable, see the module docstring); equals :data:`SCHEDULE_IMPEDANCE`."""
WALL_MIDPOINT = 0.01
"""Fixed solimp midpoint (trades against d0/d_max below the fitted span)."""
WALL_POWER = 12.0
"""Fixed solimp power (the upper bound the free five-parameter fit ran into)."""
WALL_DAMPING_RATIO = 0.01
"""Damping of the wall normal rows as a fraction of critical at 1 mm (the Hertz law has none)."""
RATIO_BOUNDS = (0.24, 0.9)
"""Bounds of d0/d_max (MuJoCo clips d at 1e-4: d0 ≥ 1.2e-4)."""


@dataclass(frozen=True)
class WallFit:
    """The fitted wall softness for one (r_rub, k_con), per unit Hertz coefficient c.

    Attributes:
        k_per_c: direct stiffness k per unit c (N/m^{3/2}) and per unit inverse weight.
        d0_ratio: d0 / d_max of the solimp curve.
        width_m: solimp width (m).
        max_rel_error: worst |f/P − 1| on :data:`FIT_RANGE_M` (static).
    """

    k_per_c: float
    d0_ratio: float
    width_m: float
    max_rel_error: float

    @property
    def solimp(self) -> tuple[float, float, float, float, float]:
        """MuJoCo solimp (d0, d_max, width, midpoint, power)."""
        return (self.d0_ratio * WALL_D_MAX, WALL_D_MAX, self.width_m, WALL_MIDPOINT, WALL_POWER)

    def stiffness(self, channel: ChannelParams) -> float:
        """Direct stiffness k (per unit inverse weight) for the channel's Hertz coefficient."""
        return self.k_per_c * channel.hertz_coefficient


TABLE_6_1_FIT = WallFit(k_per_c=5.9503064e-02, d0_ratio=2.9822769e-01, width_m=1.4716615e-02,
                        max_rel_error=0.0218)
"""The fit for r_rub = 1 mm, k_con = 1000 1/m (Table 6.1), rounded to 8 digits; refitted and
checked by ``tests/test_contact_fit.py`` (any machine: within 1e-6)."""
TABLE_6_1_GATE = (1e-3, 1000.0)
"""(r_rub, k_con) of :data:`TABLE_6_1_FIT`."""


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
    """The book's wall force at penetration x into the r_rub layer: P(δ(r_rub − x)) (eqs. 6.8-6.10)."""
    model = ChannelModel(channel=channel)
    return model.normal_force(channel.r_rub - np.asarray(x, dtype=float))


def _unit_target(x: np.ndarray, r_rub: float, k_con: float) -> np.ndarray:
    """P(δ(x)) / c: the gated Hertz law per unit Hertz coefficient (the fit's target)."""
    ch = ChannelParams(r_rub=r_rub, k_con=k_con)
    return target_force(x, ch) / ch.hertz_coefficient


def fit_wall_softness(r_rub: float = TABLE_6_1_GATE[0], k_con: float = TABLE_6_1_GATE[1],
                      relative_perturbation: np.ndarray | None = None) -> WallFit:
    """Fit (k/c, d0/d_max, width) so that MuJoCo's static force follows P(δ(x)) (log residuals).

    Args:
        r_rub, k_con: the gate of the book's wall law (m, 1/m).
        relative_perturbation: optional relative noise on the target samples (80 values), to
            show that the fit is well posed (the tests perturb at 1e-12).
    """
    from scipy.optimize import least_squares

    xs = np.geomspace(FIT_SPAN_M[0], FIT_SPAN_M[1], 80)
    inside = (xs >= FIT_RANGE_M[0]) & (xs <= FIT_RANGE_M[1])
    tgt = _unit_target(xs, r_rub, k_con)
    if relative_perturbation is not None:
        tgt = tgt * (1.0 + relative_perturbation)
    weight = np.where(inside, 1.0, OUTSIDE_WEIGHT)

    def unpack(p: np.ndarray) -> tuple[float, tuple[float, ...]]:
        logk, ratio, logw = p
        return float(np.exp(logk)), (ratio * WALL_D_MAX, WALL_D_MAX, float(np.exp(logw)), WALL_MIDPOINT, WALL_POWER)

    def resid(p: np.ndarray) -> np.ndarray:
        k, si = unpack(p)
        return weight * np.log(mujoco_static_force(xs, k, si) / tgt)

    lb = [np.log(1e-8), RATIO_BOUNDS[0], np.log(5e-4)]
    ub = [np.log(1e4), RATIO_BOUNDS[1], np.log(1e-1)]
    tol = dict(xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=2000)
    sol = least_squares(resid, [np.log(1e-2), 0.4, np.log(1.5e-2)], bounds=(lb, ub), loss="soft_l1",
                        f_scale=0.01, **tol)
    k, si = unpack(sol.x)
    err = float(np.max(np.abs(np.expm1(resid(sol.x)[inside]))))
    return WallFit(k_per_c=k, d0_ratio=float(sol.x[1]), width_m=si[2], max_rel_error=err)


@lru_cache(maxsize=16)
def _wall_fit_for(r_rub: float, k_con: float) -> WallFit:
    if (r_rub, k_con) == TABLE_6_1_GATE:
        return TABLE_6_1_FIT
    return fit_wall_softness(r_rub, k_con)


def wall_fit(channel: ChannelParams) -> WallFit:
    """The static fit for a channel: the Table 6.1 constants, or a (cached) fit for another gate."""
    return _wall_fit_for(float(channel.r_rub), float(channel.k_con))


def wall_damping(model: ChannelModel, damping_ratio: float = WALL_DAMPING_RATIO) -> float:
    """Damping coefficient c (N s/m) of the wall contact: ``damping_ratio`` of critical for a unit
    mass on the Hertz stiffness at 1 mm (1.5 P/x). Very light on purpose: the Hertz law has none,
    and a velocity-proportional damping would dominate small forces."""
    x1 = 1e-3
    k1 = 1.5 * float(model.normal_force(model.channel.r_rub - x1)) / x1
    return 2.0 * damping_ratio * float(np.sqrt(k1))


def wall_softness(channel: ChannelParams, scheduled: bool = True) -> tuple[tuple[float, float], tuple[float, ...]]:
    """(solref, solimp) per unit inverse weight for the channel's wall pairs.

    ``scheduled``: the plant rewrites stiffness and impedance at every control step (and at
    reset), so these values only seed the model and the fit for the channel's gate is not needed;
    the Table 6.1 shape is used with the channel's own Hertz coefficient. Otherwise the static
    fit for the channel's gate (constants for Table 6.1).
    """
    fit = TABLE_6_1_FIT if scheduled else wall_fit(channel)
    si = fit.solimp
    k = fit.stiffness(channel)
    d1 = float(mujoco_impedance(1e-3, si))
    c = wall_damping(ChannelModel(channel=channel))
    b = c * (1 - d1) / d1 * si[1]  # B·d/((1−d)Â) = c with B = b/d_max, Â = 1
    return (-k, -b), si


SCHEDULE_IMPEDANCE = 5e-4
"""Constant impedance d of the wall pairs when their stiffness is scheduled per control step."""
SCHEDULE_FLOOR_M = 2e-4
"""Penetration below which the scheduled stiffness uses the secant at this penetration (m)."""


def secant_solref(
    model: ChannelModel,
    gap: np.ndarray,
    inv_weight: np.ndarray,
    damping_ratio: float = WALL_DAMPING_RATIO,
    d: float = SCHEDULE_IMPEDANCE,
) -> np.ndarray:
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
