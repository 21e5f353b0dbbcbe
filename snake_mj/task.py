"""Tasks: what a run asks of the robot, between the scenario (data) and the control loop.

A :class:`Task` owns, for one robot kind:

- the initial state;
- the reference and its derivatives at any time (:class:`snake_mj.protocol.Reference`: θ_ref, θ̇_ref,
  θ̈_ref, v_ref, v̇_ref; constant in the book's snake scenarios);
- what changes in the plant before each control step (:meth:`Task.before_step`: the true ground
  friction schedule c(t) of book §2.5.1 / Table 4.1; later disturbances), returning what it did
  as logged signals;
- the errors it defines (:meth:`Task.errors`: θ̃_n, v_t, v_n, ṽ_t) with their declarations;
- the metrics it computes from a finished run (:meth:`Task.metrics`).

Tasks are built from scenarios by their robot kind's spec (:mod:`snake_mj.robots.spec`), through
:func:`snake_mj.build.make_task`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

from snake_mj.protocol import Reference, Signal
from snake_mj.schedules import FrictionSchedule
from snake_mj.state import BookState


# statistics over the finite samples; None when there are none (metrics report null, never 0)
def finite_rms(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x**2))) if x.size else None


def finite_mean(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(np.mean(x)) if x.size else None


def finite_maxabs(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(np.max(np.abs(x))) if x.size else None


def settle_time(t: np.ndarray, e: np.ndarray, bound: float) -> float | None:
    """The time from which |e| stays below ``bound`` to the end (NaN counts as above); None when
    the last sample is above it."""
    above = np.flatnonzero(~(np.abs(e) < bound))
    if not above.size:
        return 0.0
    return None if above[-1] == len(e) - 1 else float(t[above[-1] + 1])


def growth_ratio(t: np.ndarray, y: np.ndarray) -> float | None:
    """max |y| over the second half of the run / max |y| over the first half (finite samples), the
    measure of "remains bounded": at most 1 for a signal that stays within its early peak, above 1
    for one that keeps growing; None without finite samples in either half or with a zero first peak."""
    if t.size < 2:
        return None
    late = t >= t[0] + (t[-1] - t[0]) / 2
    first, second = finite_maxabs(y[~late]), finite_maxabs(y[late])
    return None if first is None or second is None or first == 0 else second / first


def first_time_below(t: np.ndarray, e: np.ndarray, bound: float) -> float | None:
    """The first time |e| < ``bound`` (s); None when it never is."""
    hit = np.flatnonzero(np.abs(e) < bound)
    return float(t[hit[0]]) if hit.size else None


def reversals_per_pass(x: np.ndarray, centre: float, hysteresis: float) -> float | None:
    """Direction reversals of a coordinate x(t) per pass across ``centre``, both counted with a
    ``hysteresis`` (a reversal: x retreats by more than it from its running extreme; a pass: x goes
    from more than it below the centre to more than it above, or back). 1 when every pass from one
    side to the other is one monotone sweep (a smooth wall-to-wall transition), more when x turns
    back on the way (bouncing off a wall, chattering); None when x never passes the centre."""
    x = x[np.isfinite(x)]
    if x.size < 2:
        return None
    reversals = passes = 0
    heading, extreme, side = 0, float(x[0]), 0
    for v in x.tolist():
        if heading == 0:
            if abs(v - extreme) > hysteresis:
                heading, extreme = (1 if v > extreme else -1), v
        elif heading * (v - extreme) > 0:
            extreme = v
        elif heading * (extreme - v) > hysteresis:
            reversals, heading, extreme = reversals + 1, -heading, v
        now = 1 if v > centre + hysteresis else (-1 if v < centre - hysteresis else side)
        if side and now != side:
            passes += 1
        side = now
    return reversals / passes if passes else None


HEADING_BAND = 0.02
"""The band of the heading's settling time, a fraction of the initial error |θ̃_n(0)| (the usual 2 %)."""
WALL_PASS_HYSTERESIS_M = 0.001
"""The hysteresis of :func:`reversals_per_pass` in the channel: the Hertz layer r_rub (1 mm)."""


class Task(ABC):
    """One robot kind's task (see the module docstring)."""

    robot_kind: ClassVar[str]
    signals: ClassVar[tuple[Signal, ...]] = ()
    main_metrics: ClassVar[tuple[str, ...] | None] = None
    """The metrics ``snake-mj run`` prints (None: the snake's, ``snake_mj.metrics.MAIN_KEYS``)."""

    @abstractmethod
    def initial_state(self) -> BookState:
        """The state the plant is reset to at t = 0."""

    @abstractmethod
    def reference(self, t: float) -> Reference:
        """The reference at time t (s)."""

    def before_step(self, plant: Any, t: float) -> dict[str, float]:
        """Change the plant before the step at t (friction, disturbances); return logged values."""
        return {}

    @abstractmethod
    def errors(self, state: BookState, ref: Reference) -> dict[str, float]:
        """The task's error signals at a state (declared in :attr:`signals`)."""

    @abstractmethod
    def metrics(self, ts: dict[str, np.ndarray], window: np.ndarray) -> dict[str, Any]:
        """Task metrics of a run's time series; ``window`` masks the settling window."""


class SnakeTask(Task):
    """Heading and speed tracking by a snake (book §1.6): θ_n → θ_ref, v_t → v_ref.

    Args:
        initial: initial state.
        heading_ref: θ_ref (rad), constant.
        speed_ref: v_ref (m/s), constant.
    """

    signals = (
        Signal("head_angle_error", "rad", "θ̃_n = θ_n − θ_ref [rad]", plot=True),
        Signal("vt", "m/s", "v_t [m/s]"),
        Signal("vn", "m/s", "v_n [m/s]"),
        Signal("vt_error", "m/s", "ṽ_t = v_t − v_ref [m/s]", plot=True),
    )

    def __init__(self, initial: BookState, heading_ref: float, speed_ref: float) -> None:
        self._initial = initial
        self._ref = Reference(heading=float(heading_ref), speed=float(speed_ref))

    def initial_state(self) -> BookState:
        return self._initial

    def reference(self, t: float) -> Reference:
        return self._ref

    def errors(self, state: BookState, ref: Reference) -> dict[str, float]:
        # Python floats: the same IEEE arithmetic as on numpy scalars, without their per-operation cost
        thn = float(state.theta[-1])
        c, s = math.cos(thn), math.sin(thn)
        px, py = state.p_dot.tolist()
        vt, vn = c * px + s * py, -s * px + c * py  # (v_t, v_n): along / across the head link (book eq. 1.36)
        return {"head_angle_error": thn - ref.heading, "vt": vt, "vn": vn, "vt_error": vt - ref.speed}

    def metrics(self, ts: dict[str, np.ndarray], window: np.ndarray) -> dict[str, Any]:
        """The snake's tracking metrics (settling window; ``_all``: the whole run), and:

        - ``head_angle_settle_time_s``: the time from which |θ̃_n| stays within
          :data:`HEADING_BAND` of its initial value (the 2 % settling time; None when the run
          starts on the heading or never settles), ``head_angle_reach_time_s``: the first time it
          is within that band;
        - ``head_angle_error_growth``: :func:`growth_ratio` of θ̃_n over the whole run.
        """
        p, win, t = ts["p"], window, ts["t"]
        e = ts["head_angle_error"]
        band = HEADING_BAND * abs(float(e[0])) if np.isfinite(e[0]) else 0.0
        return {
            "final_cm": [float(p[-1, 0]), float(p[-1, 1])],
            "distance_m": float(np.linalg.norm(p[-1] - p[0])),
            "path_length_m": float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))),
            "mean_vt_mps": finite_mean(ts["vt"][win]),
            "mean_vt_mps_all": finite_mean(ts["vt"]),
            "head_angle_settle_time_s": settle_time(t, e, band) if band > 0 else None,
            "head_angle_reach_time_s": first_time_below(t, e, band) if band > 0 else None,
            "head_angle_error_growth": growth_ratio(t, e),
            "rms_head_angle_error_rad": finite_rms(ts["head_angle_error"][win]),
            "max_abs_head_angle_error_rad": finite_maxabs(ts["head_angle_error"][win]),
            "rms_head_angle_error_rad_all": finite_rms(ts["head_angle_error"]),
            "max_abs_head_angle_error_rad_all": finite_maxabs(ts["head_angle_error"]),
            "rms_vt_error_mps": finite_rms(ts["vt_error"][win]),
            "mean_vt_error_mps": finite_mean(ts["vt_error"][win]),
            "rms_vt_error_mps_all": finite_rms(ts["vt_error"]),
            "mean_vt_error_mps_all": finite_mean(ts["vt_error"]),
        }


class PlanarSnakeTask(SnakeTask):
    """The snake on flat ground under a true friction schedule c(t) (book §2.5.1, Table 4.1).

    Args:
        friction: the true schedule c(t) = (c_t, c_n) (N s/m); Coulomb plants apply μ = κ c.
        kappa: κ (s/m), logged as μ = κ c on Coulomb plants.
    """

    robot_kind = "planar"
    signals = SnakeTask.signals + (
        Signal("ct", "N s/m", "c_t [N s/m]"),
        Signal("cn", "N s/m", "c_n [N s/m]"),
        Signal("mu_t", "-", "μ_t [-]"),
        Signal("mu_n", "-", "μ_n [-]"),
    )

    def __init__(self, initial: BookState, heading_ref: float, speed_ref: float, friction: FrictionSchedule,
                 kappa: float) -> None:
        super().__init__(initial, heading_ref, speed_ref)
        self.friction = friction
        self.kappa = float(kappa)

    def before_step(self, plant: Any, t: float) -> dict[str, float]:
        ct, cn = self.friction(t)
        plant.set_ground_friction(ct, cn)
        if plant.coulomb:
            return {"mu_t": self.kappa * ct, "mu_n": self.kappa * cn, "ct": ct, "cn": cn}
        return {"ct": ct, "cn": cn}


class ChannelSnakeTask(SnakeTask):
    """The snake in the channel (book ch. 6): heading along the channel and speed tracking.

    Args:
        geometry: the true channel model (link ellipses and walls), for the channel metrics.
    """

    robot_kind = "channel"

    def __init__(self, initial: BookState, heading_ref: float, speed_ref: float, geometry: Any = None) -> None:
        super().__init__(initial, heading_ref, speed_ref)
        self.geometry = geometry

    def metrics(self, ts: dict[str, np.ndarray], window: np.ndarray) -> dict[str, Any]:
        """Adds, with x across the channel (walls at x = 0 and x = width):

        - ``cm_cross_amplitude_m``: half the peak-to-peak CM excursion across the channel in the
          settling window, the limit-cycle amplitude of book §6.2.5 (13 mm, Fig. 6.5);
        - ``rms_centre_offset_m``: RMS of the CM's distance from the centre line (window; ``_all``:
          the whole run);
        - ``max_wall_penetration_m``: the deepest any link ellipse reaches past a wall surface over
          the whole run (0 when no link touches; the Hertz layer r_rub is 1 mm);
        - ``all_links_inside``: every link's CM stayed between the walls over the whole run;
        - ``cm_cross_rms_amplitude_m``: √2 × the standard deviation of the CM's position across the
          channel (window), the amplitude of a sinusoid of that RMS;
        - ``max_abs_cross_velocity_mps``, ``rms_cross_velocity_mps``: the CM's velocity across the
          channel, peak and RMS (window), ``cross_velocity_growth``: its :func:`growth_ratio`;
        - ``link1_reversals_per_pass``, ``link2_reversals_per_pass``: :func:`reversals_per_pass` of
          the first and second link's CM across the channel's centre line (window; hysteresis
          :data:`WALL_PASS_HYSTERESIS_M`), 1 for a smooth wall-to-wall transition.
        """
        out = super().metrics(ts, window)
        x = ts["p"][window, 0]
        x = x[np.isfinite(x)]
        out["cm_cross_amplitude_m"] = float(0.5 * np.ptp(x)) if x.size else None
        out["cm_cross_rms_amplitude_m"] = float(math.sqrt(2.0) * np.std(x)) if x.size else None
        vx = ts["p_dot"][:, 0]
        out["max_abs_cross_velocity_mps"] = finite_maxabs(vx[window])
        out["rms_cross_velocity_mps"] = finite_rms(vx[window])
        out["cross_velocity_growth"] = growth_ratio(ts["t"], vx)
        if self.geometry is None:
            return out
        width = self.geometry.channel.width
        out["rms_centre_offset_m"] = float(np.sqrt(np.mean((x - width / 2) ** 2))) if x.size else None
        out["rms_centre_offset_m_all"] = finite_rms(ts["p"][:, 0] - width / 2)
        from snake_mj.series import row_blocks

        Nt, l = self.geometry.ops.Nt, self.geometry.l
        depth, inside, any_ok = 0.0, True, False
        near: list[np.ndarray] = []  # the first two links' CM across the channel, settled samples
        for s in row_blocks(len(ts["t"])):  # one block unless the run is long (a spilled series)
            th, p = np.asarray(ts["theta"][s]), np.asarray(ts["p"][s])
            ok = np.all(np.isfinite(th), axis=1) & np.all(np.isfinite(p), axis=1)
            if not ok.any():
                inside = False
                continue
            any_ok = True
            X = -l * (np.cos(th[ok]) @ Nt.T) + p[ok, :1]
            Y = -l * (np.sin(th[ok]) @ Nt.T) + p[ok, 1:2]
            x_min, _, x_max, _ = self.geometry.extreme_points(th[ok], X, Y)
            depth = max(depth, float(np.max(-x_min)), float(np.max(x_max - width)))
            inside = inside and bool(np.all((X > 0) & (X < width)) and ok.all())
            near.append(X[window[s][ok], :2])
        if not any_ok:
            out["max_wall_penetration_m"] = out["all_links_inside"] = None
            return out
        out["max_wall_penetration_m"] = float(depth)
        out["all_links_inside"] = inside
        X12 = np.concatenate(near)
        for i in (1, 2):
            out[f"link{i}_reversals_per_pass"] = reversals_per_pass(X12[:, i - 1], width / 2,
                                                                    WALL_PASS_HYSTERESIS_M)
        return out


__all__ = ["HEADING_BAND", "WALL_PASS_HYSTERESIS_M", "ChannelSnakeTask", "PlanarSnakeTask", "SnakeTask",
           "Task", "first_time_below", "growth_ratio", "reversals_per_pass", "settle_time"]
