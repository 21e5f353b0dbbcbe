"""The run's logged samples: the recorder :func:`snake_mj.runner.run_loop` adds a row to at every
logged period, in arrays preallocated for the run, spilled to disk when the run is longer than the
RAM budget (:mod:`snake_mj.series`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from snake_mj import series


class Recorder:
    """Logged samples in arrays preallocated for the whole run while they fit the RAM budget
    (:func:`snake_mj.series.ram_budget`); a longer run holds one block of rows in RAM and spills
    each full block to disk (:class:`snake_mj.series.SpillFiles`), and :meth:`arrays` returns a
    :class:`snake_mj.series.SpilledSeries`. The size is decided at the first row (its widths
    times ``capacity``): a series that fits neither in RAM nor on the spill disk raises
    :class:`snake_mj.series.SeriesTooLarge` before anything is stored.

    A signal first seen late is NaN before; a signal missing from a row is NaN there.

    Args:
        capacity: the planned number of samples.
        ram_bytes: the RAM budget (None: :func:`snake_mj.series.ram_budget`).
        context: quoted in the refusal (the run's logging period and duration).
    """

    def __init__(self, capacity: int, ram_bytes: int | None = None, context: str = "") -> None:
        self._cap = max(int(capacity), 1)
        self._cols: dict[str, np.ndarray] = {}
        self._shapes: dict[str, tuple[int, ...]] = {}
        self._count = 0
        self._ram = series.ram_budget() if ram_bytes is None else int(ram_bytes)
        self._context = context
        self._rows = self._cap  # rows of the block in RAM (the whole run unless it spills)
        self._base = 0  # index of the block's first row
        self._spill: series.SpillFiles | None = None
        self._done: series.SpilledSeries | None = None

    @property
    def spilled(self) -> bool:
        """Whether the series go to disk (longer than the RAM budget)."""
        return self._spill is not None

    def _plan(self, row: dict[str, Any]) -> None:
        row_bytes = sum(8 * int(np.size(v)) for v in row.values())
        if row_bytes * self._cap > self._ram:
            self._spill = series.SpillFiles(self._cap, row_bytes, self._context)
            self._rows = max(1, min(self._cap, self._ram // max(row_bytes, 1)))

    def _next_block(self) -> None:
        if self._spill is None:  # more samples than planned: grow (never happens in run_loop)
            self._cols = {k: np.concatenate([a, np.full_like(a, np.nan)]) for k, a in self._cols.items()}
            self._cap *= 2
            self._rows = self._cap
            return
        if self._count >= self._cap:
            raise ValueError(f"more than the {self._cap} samples planned for a spilled series")
        for k, a in self._cols.items():
            self._spill.write(k, self._base, a)
            a.fill(np.nan)
        self._base = self._count

    def add(self, row: dict[str, Any]) -> None:
        if self._count == 0 and not self._cols:
            self._plan(row)
        i = self._count - self._base
        if i >= self._rows:
            self._next_block()
            i = self._count - self._base
        cols, shapes = self._cols, self._shapes
        for k, v in row.items():
            col = cols.get(k)
            if col is None:
                col = cols[k] = np.full((self._rows,) + np.shape(v), np.nan)
                shapes[k] = col.shape[1:]
                if self._spill is not None:
                    self._spill.add(k, shapes[k], self._base)
            else:
                # numpy arrays and scalars; np.shape is slower, and getattr fails slowly on a float
                shape = () if type(v) is float else getattr(v, "shape", ())
                want = shapes[k]
                if want != shape and want != np.shape(v):
                    raise ValueError(f"signal {k!r} changed shape from {want} to {np.shape(v)}")
            col[i] = v
        self._count += 1

    def arrays(self) -> Mapping[str, np.ndarray]:
        """The recorded series: arrays in RAM, or a :class:`snake_mj.series.SpilledSeries`."""
        if self._spill is None:
            return {k: a[: self._count] for k, a in self._cols.items()}
        if self._done is None:  # the last block to disk; the RAM block goes
            for k, a in self._cols.items():
                self._spill.write(k, self._base, a[: self._count - self._base])
            self._cols = {}
            self._done = self._spill.series(self._count)
        return self._done


__all__ = ["Recorder"]
