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

Tasks are built from scenarios by :mod:`snake_mj.build` (the only module that reads scenario
keys) and registered by robot kind in :data:`TASKS`.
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
        p, win = ts["p"], window
        return {
            "final_cm": [float(p[-1, 0]), float(p[-1, 1])],
            "distance_m": float(np.linalg.norm(p[-1] - p[0])),
            "path_length_m": float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))),
            "mean_vt_mps": finite_mean(ts["vt"][win]),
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
        - ``rms_centre_offset_m``: RMS of the CM's distance from the centre line (window);
        - ``max_wall_penetration_m``: the deepest any link ellipse reaches past a wall surface over
          the whole run (0 when no link touches; the Hertz layer r_rub is 1 mm);
        - ``all_links_inside``: every link's CM stayed between the walls over the whole run.
        """
        out = super().metrics(ts, window)
        x = ts["p"][window, 0]
        x = x[np.isfinite(x)]
        out["cm_cross_amplitude_m"] = float(0.5 * np.ptp(x)) if x.size else None
        if self.geometry is None:
            return out
        width = self.geometry.channel.width
        out["rms_centre_offset_m"] = float(np.sqrt(np.mean((x - width / 2) ** 2))) if x.size else None
        from snake_mj.series import row_blocks

        Nt, l = self.geometry.ops.Nt, self.geometry.l
        depth, inside, any_ok = 0.0, True, False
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
        if not any_ok:
            out["max_wall_penetration_m"] = out["all_links_inside"] = None
            return out
        out["max_wall_penetration_m"] = float(depth)
        out["all_links_inside"] = inside
        return out


TASKS: dict[str, type[Task]] = {t.robot_kind: t for t in (PlanarSnakeTask, ChannelSnakeTask)}
"""Task classes by robot kind."""

__all__ = ["ChannelSnakeTask", "PlanarSnakeTask", "SnakeTask", "TASKS", "Task", "settle_time"]
