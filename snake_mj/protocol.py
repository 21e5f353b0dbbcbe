"""The protocol between the control loop, the task and the controller: the values they pass.

Per control period k (t = k Te), :func:`snake_mj.runner.run_loop` asks the task for its
:class:`Reference` at t (``Task.reference``), reads the plant's state and hands the controller a
:class:`Measurement`: t, the measured θ, θ̇, p, ṗ (with noise when the scenario perturbs them),
the torque the actuators applied during the last period after the saturation, and the task's
reference. The controller returns a :class:`ControlOutput`: the command τ for the coming period
(one value per plant input, finite) and the values of the signals it declared. The loop saturates
τ, holds it for Te and records the state, the task's errors and the controller's signals.

What a controller is told once, at construction, is the :class:`ControlContext`: the nominal
robot, the gait, the control period and the kernels (never the plant's truth).

A controller whose step is a compiled law may also describe it as a :class:`CompiledLaw`, so that
the loop can run the control periods between two logged samples in one compiled call
(:mod:`snake_mj.blocks`); the periods it runs there are the same operations on the same values.

A :class:`Signal` declares one logged series (name, unit, label, how it is plotted and
summarized); tasks, controllers and the loop each declare theirs, and the metrics, figures and
the rerun writer iterate over these declarations. A signal a controller returns that it did not
declare ends the run as failed.

This module imports nothing of the controllers, the plants or MuJoCo: tasks, plants and robot
models use it without importing :mod:`controllers`, which imports it to define
:class:`controllers.Controller`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from snake_mj.backend import DEFAULT_KERNELS
from snake_mj.params import ChannelParams, GaitParams, RobotParams


@dataclass(frozen=True)
class Reference:
    """The task's reference at one instant (book §1.6: θ_ref, v_ref; constant in the book's snake
    scenarios, time-varying for tasks that change heading).

    Attributes:
        heading: θ_ref (rad); heading_dot: θ̇_ref (rad/s); heading_ddot: θ̈_ref (rad/s²).
        speed: v_ref (m/s); speed_dot: v̇_ref (m/s²).
    """

    heading: float
    heading_dot: float = 0.0
    heading_ddot: float = 0.0
    speed: float = 0.0
    speed_dot: float = 0.0


class Measurement(NamedTuple):
    """What a controller may see at time t (s), book order (immutable; a NamedTuple because it is
    built every control step, and a frozen dataclass's constructor costs several times more).

    Attributes:
        t: time (s).
        theta, theta_dot: link angles (rad) and rates (rad/s).
        p, p_dot: CM position (m) and velocity (m/s).
        tau_applied: the torque applied during the last period after the actuator's saturation
            (N m, zeros at t = 0): what a real controller knows it sent (time-delay control).
        reference: the task's reference at t.
    """

    t: float
    theta: np.ndarray
    theta_dot: np.ndarray
    p: np.ndarray
    p_dot: np.ndarray
    tau_applied: np.ndarray | None = None
    reference: Reference | None = None


@dataclass
class ControlOutput:
    """Torque command τ (N m, book order) and the declared signals' values this period."""

    tau: np.ndarray
    signals: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class CompiledLaw:
    """A controller's step as the compiled blocks of the loop run it (:mod:`snake_mj.blocks`): the
    family names the compiled law (a registry key there), ``args`` are the block kernel's law
    arguments (constants, and the law's state as float64 arrays, read and written by a block).
    ``load`` copies the controller's state into those arrays before a block, ``store`` copies it
    back before the next period the loop runs in Python (and when the run ends), so that it
    continues from it (:meth:`snake_mj.blocks.Block.release`; blocks in a row pass the state on in
    the arrays).

    A law whose family also has a logged form in the blocks (the law with the signals its step
    logs, written into a buffer: ``"tdc"``) gives ``logged``: then a block can run the law of the
    logged period after its own (:meth:`snake_mj.blocks.Block.run`'s ``log_next``), and the loop
    logs that period's output without calling the controller's step.

    Attributes:
        family: the compiled law's registry key (``"c1"``: C1, C2, C3; ``"gait"``; ``"tdc"``: C4, C5).
        args: the block kernel's law arguments, in its order.
        load: controller → the state arrays.
        store: the state arrays → controller.
        logged: (the length of the logged form's buffer, the buffer → the :class:`ControlOutput`
            the controller's step returns for that period, its arrays views of the buffer), or
            None: the logged periods run the controller's step in Python.
    """

    family: str
    args: tuple
    load: Any
    store: Any
    logged: tuple[int, Any] | None = None


@dataclass(frozen=True)
class Signal:
    """A logged signal: name (the time-series key), unit, label, and how it is summarized.

    Attributes:
        name: key in ``timeseries.npz`` and in the rerun plots.
        unit: SI unit ("rad", "m/s", "N m", "-", ...).
        label: axis label (book symbol).
        plot: draw it as a time plot (vectors are drawn as their norm).
        figure: figure file stem ("" = the name).
        summary: metrics to report: "final", "max" (e.g. switching and adaptive gains), "min"
            (e.g. TDE margins), "min_abs", "rms", "first", "mean", "max_initial", "growth"
            (:func:`snake_mj.outputs.metrics.signal_summaries`); a vector signal is summarized by its norm.
        logy: logarithmic y axis.
    """

    name: str
    unit: str
    label: str
    plot: bool = False
    figure: str = ""
    summary: tuple[str, ...] = ()
    logy: bool = False

    def as_dict(self) -> dict[str, Any]:
        return {"unit": self.unit, "label": self.label, "plot": self.plot, "figure": self.figure or self.name,
                "summary": list(self.summary), "logy": self.logy}


@dataclass(frozen=True)
class ControlContext:
    """What a controller is told about the task at construction (never the plant's truth).

    Attributes:
        robot: link count, mass, length, inertia, offset option (the nominal robot).
        gait: serpenoid amplitude and phase lag.
        control_dt: control period Te (s).
        channel: nominal channel parameters (channel controllers only).
        kernels: implementation of the nominal-model terms, ``"numba"`` or ``"numpy"``
            (:func:`snake_mj.analytic.kernels.kernels`; default
            :data:`snake_mj.backend.DEFAULT_KERNELS`).
        model: the nominal parameters of a robot that is not a snake (robot and gait are then
            None): :class:`snake_mj.robots.double_pendulum.model.PendulumParams`,
            :class:`snake_mj.robots.wmr.model.WMRParams`.
    """

    robot: RobotParams | None
    gait: GaitParams | None
    control_dt: float
    channel: ChannelParams | None = None
    kernels: str = DEFAULT_KERNELS
    model: Any = None


__all__ = ["CompiledLaw", "ControlContext", "ControlOutput", "Measurement", "Reference", "Signal"]
