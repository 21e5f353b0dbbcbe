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

Tasks are built from scenarios by their robot kind's spec (:mod:`snake_mj.robots.spec`), when
:func:`snake_mj.build.assemble` assembles a run; the snake's are :mod:`snake_mj.robots.snake.task`,
the side examples' in their robot packages. The statistics they share are :mod:`snake_mj.stats`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

from snake_mj.protocol import Reference, Signal
from snake_mj.state import BookState


class Task(ABC):
    """One robot kind's task (see the module docstring)."""

    robot_kind: ClassVar[str]
    signals: ClassVar[tuple[Signal, ...]] = ()
    main_metrics: ClassVar[tuple[str, ...] | None] = None
    """The metrics ``snake-mj run`` prints (None: the snake's, ``snake_mj.outputs.metrics.MAIN_KEYS``)."""

    @abstractmethod
    def initial_state(self) -> BookState:
        """The state the plant is reset to at t = 0."""

    @abstractmethod
    def reference(self, t: float) -> Reference:
        """The reference at time t (s)."""

    def before_step(self, plant: Any, t: float) -> dict[str, float]:
        """Change the plant before the step at t (friction, disturbances); return logged values."""
        return {}

    def block_inputs(self, plant: Any, k0: int, count: int, dt: float) -> tuple[int, np.ndarray | None]:
        """How many of the control periods k0, …, k0 + count − 1 (t = k dt) the loop may run in a
        compiled block (:mod:`snake_mj.blocks`) without calling :meth:`before_step` and
        :meth:`reference`, and the ground friction (c_t, c_n) of each of them (N s/m; None: the
        task changes nothing in them). A block requires :meth:`reference` to return the object
        it returned last, there and at the logged period after them (whose law a block may run:
        :meth:`snake_mj.blocks.Block.run`'s ``log_next``), and :meth:`before_step` to do nothing
        but set that friction; the loop calls :meth:`before_step` at the block's last period
        afterwards, so the task and the plant hold what they would hold after the Python loop.
        The default is (0, None): every period asks the task."""
        return 0, None

    @abstractmethod
    def errors(self, state: BookState, ref: Reference) -> dict[str, float]:
        """The task's error signals at a state (declared in :attr:`signals`)."""

    def inside(self, state: BookState) -> bool:
        """Whether a state is within the task's bounds (the channel's walls; True where there are none):
        a learning environment's step outside earns nothing (:mod:`snake_mj.envs`)."""
        return True

    @abstractmethod
    def metrics(self, ts: dict[str, np.ndarray], window: np.ndarray) -> dict[str, Any]:
        """Task metrics of a run's time series; ``window`` masks the settling window."""


__all__ = ["Task"]
