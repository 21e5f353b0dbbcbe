"""Exception types of snake_mj.

Every error names the offending field, key or quantity and its value, so that the
command line can print a one-line reason (exit 2 for bad input, exit 3 for a
diverged simulation).
"""

from __future__ import annotations

import math


class ParameterError(ValueError):
    """An invalid physical or model parameter.

    Attributes:
        field: dotted name of the offending field (for example ``"robot.n"``).
        value: the rejected value.
        reason: why.
    """

    def __init__(self, field: str, value: object, reason: str) -> None:
        self.field = field
        self.value = value
        self.reason = reason
        self._args = (field, value, reason)
        super().__init__(f"{field} = {value!r}: {reason}")

    def __reduce__(self):  # picklable (a process pool re-raises it in the parent)
        return type(self), self._args


class ScenarioError(ValueError):
    """A scenario file or override that cannot be used (unknown key, bad type, ...)."""

    def __init__(self, key: str, message: str) -> None:
        self.key = key
        self._args: tuple = (key, message)
        super().__init__(f"{key}: {message}")

    def __reduce__(self):  # picklable (a process pool re-raises it in the parent)
        return type(self), self._args


class ControlPeriodError(ValueError):
    """The control period is not a whole multiple of the physics step."""

    def __init__(self, control_dt: float, physics_dt: float) -> None:
        self.control_dt = control_dt
        self.physics_dt = physics_dt
        self._args = (control_dt, physics_dt)
        ratio = control_dt / physics_dt if physics_dt > 0 else math.nan
        super().__init__(
            f"control_dt_s = {control_dt!r} is not a whole multiple of physics_dt_s = "
            f"{physics_dt!r} (ratio {ratio:.6g})"
        )

    def __reduce__(self):  # picklable (a process pool re-raises it in the parent)
        return type(self), self._args


class SimulationDiverged(RuntimeError):
    """The simulation produced NaN/Inf or an exploding state.

    Attributes:
        time: simulated time in seconds at which divergence was detected.
        quantity: name of the quantity that diverged.
        value: its value.
    """

    def __init__(self, time: float, quantity: str, value: object) -> None:
        self.time = time
        self.quantity = quantity
        self.value = value
        self._args = (time, quantity, value)
        super().__init__(f"simulation diverged at t = {time:.4f} s: {quantity} = {value}")

    def __reduce__(self):  # picklable (a process pool re-raises it in the parent)
        return type(self), self._args


class RenderUnavailable(RuntimeError):
    """Off-screen rendering through EGL is not available on this machine."""
