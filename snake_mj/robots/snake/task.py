"""The snake's tasks (book §1.6, ch. 6): heading and speed tracking on flat ground under a friction
schedule, and in the channel; their errors (θ̃_n, v_t, v_n, ṽ_t) and metrics.

The contract they implement is :class:`snake_mj.task.Task`; the statistics are
:mod:`snake_mj.stats`'s. The snake's robot specs (:mod:`snake_mj.robots.snake.planar`,
:mod:`snake_mj.robots.snake.channel`) build them from a scenario.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from snake_mj.protocol import Reference, Signal
from snake_mj.schedules import FrictionSchedule
from snake_mj.state import BookState
from snake_mj.stats import (
    drift,
    finite_maxabs,
    finite_mean,
    finite_rms,
    first_time_below,
    growth_ratio,
    last_fraction,
    reversals_per_pass,
    settle_time,
)
from snake_mj.task import Task

HEADING_BAND = 0.02
"""The band of the heading's settling time, a fraction of the initial error |θ̃_n(0)| (the usual 2 %)."""
WALL_PASS_HYSTERESIS_M = 0.001
"""The hysteresis of :func:`reversals_per_pass` in the channel: the Hertz layer r_rub (1 mm)."""


def _progress_speed(t: np.ndarray, p: np.ndarray, window: np.ndarray, heading: float) -> float | None:
    """The mean speed of progress along θ_ref over the settling window (m/s): the CM's displacement
    along (cos θ_ref, sin θ_ref) from the window's first sample to the last, over its duration."""
    idx = np.flatnonzero(window)
    if idx.size < 2 or not (np.all(np.isfinite(p[idx[0]])) and np.all(np.isfinite(p[-1]))):
        return None
    d = (p[-1, 0] - p[idx[0], 0]) * math.cos(heading) + (p[-1, 1] - p[idx[0], 1]) * math.sin(heading)
    return float(d / (t[-1] - t[idx[0]]))


def _ratio(x: float | None, ref: float) -> float | None:
    return None if x is None or ref == 0 else x / ref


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

    def block_inputs(self, plant: Any, k0: int, count: int, dt: float) -> tuple[int, np.ndarray | None]:
        """Every period, when the task does nothing before a step (the reference is constant)."""
        return (count if type(self).before_step is Task.before_step else 0), None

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
        - ``head_angle_error_growth``: :func:`growth_ratio` of θ̃_n over the whole run;
        - ``mean_vt_over_vref``: mean v_t over v_ref (settling window), the fraction of the
          reference speed the loop settles at (below 1 by −λ̇/K at the moving equilibrium);
        - ``progress_m``: the CM's displacement along the reference direction θ_ref (the heading on
          flat ground, the channel's axis in the channel), (p(T) − p(0))·(cos θ_ref, sin θ_ref): what
          a task asks the snake to make, where ``distance_m`` counts any displacement;
          ``progress_speed_mps`` the same over the settling window, per second;
        - ``vt_error_drift_mps``: the change of ṽ_t across the last third of the run by its
          least-squares line (:func:`snake_mj.stats.drift`; near 0 once ṽ_t has settled, however
          it oscillates), ``max_abs_vt_error_last_third_mps`` its largest magnitude there (bounded).
        """
        p, win, t = ts["p"], window, ts["t"]
        e = ts["head_angle_error"]
        band = HEADING_BAND * abs(float(e[0])) if np.isfinite(e[0]) else 0.0
        heading = self._ref.heading
        last = last_fraction(t, 1.0 / 3.0)
        return {
            "final_cm": [float(p[-1, 0]), float(p[-1, 1])],
            "distance_m": float(np.linalg.norm(p[-1] - p[0])),
            "progress_m": float((p[-1, 0] - p[0, 0]) * math.cos(heading) + (p[-1, 1] - p[0, 1]) * math.sin(heading)),
            "progress_speed_mps": _progress_speed(t, p, win, heading),
            "vt_error_drift_mps": drift(t[last], ts["vt_error"][last]),
            "max_abs_vt_error_last_third_mps": finite_maxabs(ts["vt_error"][last]),
            "path_length_m": float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))),
            "mean_vt_mps": finite_mean(ts["vt"][win]),
            "mean_vt_mps_all": finite_mean(ts["vt"]),
            "mean_vt_over_vref": _ratio(finite_mean(ts["vt"][win]), self._ref.speed),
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


@functools.cache
def _block_friction():
    """:func:`snake_mj.robots.snake._friction_kernel.block_friction`, imported with numba on a
    block's first call (a task is also made where no block runs; an import statement per block
    costs 1 µs)."""
    from snake_mj.robots.snake._friction_kernel import block_friction

    return block_friction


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
        self._last: tuple[Any, Any, dict[str, float]] = (None, None, {})

    def before_step(self, plant: Any, t: float) -> dict[str, float]:
        c = self.friction(t)
        # the friction changes at most once a second (Table 4.1's draws), never on the constant
        # schedule: the same plant at the same coefficients keeps them and gets the same logged row
        # (set again at t = 0, where a run or an episode starts after the plant's reset)
        if c == self._last[0] and plant is self._last[1] and t != 0.0:
            return self._last[2]
        ct, cn = c
        plant.set_ground_friction(ct, cn)
        row = ({"mu_t": self.kappa * ct, "mu_n": self.kappa * cn, "ct": ct, "cn": cn} if plant.coulomb
               else {"ct": ct, "cn": cn})
        self._last = (c, plant, row)
        return row

    def block_inputs(self, plant: Any, k0: int, count: int, dt: float) -> tuple[int, np.ndarray | None]:
        """Every period from k0 (on the plant the task last set; t = 0 always runs in Python), with
        the friction of each: none when the schedule is constant, else c(t) at each t = k dt,
        evaluated in time order as :meth:`before_step` evaluates it."""
        if plant is not self._last[1] or k0 <= 0:
            return 0, None
        if self.friction.kind == "constant":
            return count, None
        return count, _block_friction()(self.friction, k0, count, dt)


class ChannelSnakeTask(SnakeTask):
    """The snake in the channel (book ch. 6): heading along the channel and speed tracking.

    Args:
        geometry: the true channel model (link ellipses and walls), for the channel metrics.
    """

    robot_kind = "channel"

    def __init__(self, initial: BookState, heading_ref: float, speed_ref: float, geometry: Any = None) -> None:
        super().__init__(initial, heading_ref, speed_ref)
        self.geometry = geometry

    def inside(self, state: BookState) -> bool:
        """Every link's CM between the walls (x across the channel in (0, width)), as
        ``all_links_inside`` judges a run; True without a geometry (no walls to leave)."""
        if self.geometry is None:
            return True
        X = -self.geometry.l * (self.geometry.ops.Nt @ np.cos(state.theta)) + state.p[0]
        return bool(np.all((X > 0) & (X < self.geometry.channel.width)))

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


__all__ = ["HEADING_BAND", "WALL_PASS_HYSTERESIS_M", "ChannelSnakeTask", "PlanarSnakeTask", "SnakeTask"]
