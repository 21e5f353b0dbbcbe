"""The search space of a controller's gains, declared with the controller (``snake-mj tune``).

A controller class lists the keys a tuner may change in ``tunable`` (``{key: Tunable(...)}``,
see :class:`controllers.base.Controller`). :func:`resolve` turns that declaration into bounds for
one scenario:

1. a positive gain's default bounds are its value in the scenario (the book's) ×/÷ 10 (``--factor``),
   on a log scale; a :class:`Tunable` may give its own ``lo``/``hi``/scale instead;
2. a bound from the law's stability conditions (``Controller.stability_bounds``: TDC's condition
   (3.9) on M̄_h, the sampled-data bound K_D·Te < 2 of a computed-torque loop, kd_t·Te·λmax < 2 of
   the joint PD) tightens the default bounds: it takes precedence;
3. ``--space KEY=LO:HI[:log|:linear]`` replaces a key's bounds as given (the user's choice, not
   clipped: a trial that then breaks a stability condition is a recorded failure) or adds a
   numeric key of the controller's Params that the controller does not declare.

A bad space (a key the controller does not have, lo ≥ hi, a log scale reaching 0, a key whose
value is not a number) is a :class:`~snake_mj.errors.ScenarioError` naming the key. This module
does not import Optuna (:mod:`snake_mj.experiments.tune` does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from snake_mj.errors import ScenarioError
from snake_mj.tunable import Bound, Tunable

DEFAULT_FACTOR = 10.0
"""A positive gain's default bounds: its scenario (book) value ×/÷ this."""


@dataclass(frozen=True)
class Dimension:
    """One resolved key of a search space.

    Attributes:
        key: the ``[controller]`` key.
        lo, hi: its bounds.
        log: log scale.
        book: the scenario's value (the book's gain), the centre of the default bounds.
        source: where the bounds come from (default, a stability condition, ``--space``).
    """

    key: str
    lo: float
    hi: float
    log: bool
    book: Any
    source: str

    def as_dict(self) -> dict[str, Any]:
        return {"lo": self.lo, "hi": self.hi, "log": self.log, "book": self.book, "source": self.source}

    def contains(self, v: Any) -> bool:
        return _number(v) and self.lo <= float(v) <= self.hi


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def parse(items: list[str]) -> dict[str, Tunable]:
    """``--space KEY=LO:HI[:log|:linear]`` items (log when the scale is not given and LO > 0)."""
    out: dict[str, Tunable] = {}
    for item in items:
        key, eq, rest = item.partition("=")
        key = key.strip().removeprefix("controller.")
        parts = rest.split(":")
        if not eq or not key or len(parts) not in (2, 3):
            raise ScenarioError(f"--space {item}", "expected KEY=LO:HI or KEY=LO:HI:log / KEY=LO:HI:linear")
        try:
            lo, hi = float(parts[0]), float(parts[1])
        except ValueError:
            raise ScenarioError(f"--space {key}", f"{rest!r}: LO and HI must be numbers") from None
        scale = parts[2] if len(parts) == 3 else ("log" if lo > 0 else "linear")
        if scale not in ("log", "linear"):
            raise ScenarioError(f"--space {key}", f"scale {scale!r}: expected 'log' or 'linear'")
        out[key] = Tunable(lo, hi, scale == "log")
    return out


def _check(key: str, where: str, lo: float, hi: float, log: bool) -> None:
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ScenarioError(f"{where} {key}", f"bounds [{lo}, {hi}] must be finite")
    if lo >= hi:
        raise ScenarioError(f"{where} {key}", f"lo = {lo:g} >= hi = {hi:g}: an empty range")
    if log and lo <= 0:
        raise ScenarioError(f"{where} {key}", f"a log scale must stay above 0 (lo = {lo:g})")


def resolve(cls: type, ctx: Any, values: dict[str, Any], user: dict[str, Tunable] | None = None,
            factor: float = DEFAULT_FACTOR) -> dict[str, Dimension]:
    """The search space of controller class ``cls`` for one scenario (see the module docstring).

    Args:
        cls: the controller class (its ``tunable``, ``stability_bounds`` and ``Params``).
        ctx: the :class:`controllers.base.ControlContext` the scenario builds.
        values: the scenario's ``[controller]`` values (the book's gains), without ``kind``.
        user: ``--space`` entries (:func:`parse`).
        factor: the default bounds are the value ×/÷ this (> 1).

    Raises:
        ScenarioError: a bad space, naming the key.
    """
    user = user or {}
    if not (factor > 1 and math.isfinite(factor)):
        raise ScenarioError(f"--factor {factor}", "must be a finite number > 1 (bounds: value ×/÷ factor)")
    names = {f.name for f in fields(cls.Params)}
    declared: dict[str, Tunable] = dict(getattr(cls, "tunable", {}) or {})
    for k in list(declared) + list(user):
        if k not in names:
            where = "--space" if k in user else f"{cls.__name__}.tunable"
            raise ScenarioError(f"{where} {k}", f"not a key of controller {getattr(cls, 'kind', cls.__name__)!r} "
                                f"(keys: {sorted(names)})")
    if not declared and not user:
        raise ScenarioError("--controller", f"{getattr(cls, 'kind', cls.__name__)!r} declares no tunable keys; "
                            "name them with --space KEY=LO:HI")
    stab: dict[str, Bound] = cls.stability_bounds(ctx, values) if hasattr(cls, "stability_bounds") else {}
    space: dict[str, Dimension] = {}
    for k in list(declared) + [k for k in user if k not in declared]:
        book = values.get(k)
        if k in user:
            t = user[k]
            assert t.lo is not None and t.hi is not None
            _check(k, "--space", t.lo, t.hi, t.log)
            space[k] = Dimension(k, t.lo, t.hi, t.log, book, "--space")
            continue
        t = declared[k]
        if (t.lo is None or t.hi is None) and not (_number(book) and book > 0):
            raise ScenarioError(f"controller.{k}", f"value {book!r} is not a positive number: its default bounds "
                                f"(value ×/÷ {factor:g}) do not exist; give them with --space KEY=LO:HI")
        lo = t.lo if t.lo is not None else book / factor
        hi = t.hi if t.hi is not None else book * factor
        source = "declared" if t.lo is not None and t.hi is not None else f"value ×/÷ {factor:g}"
        b = stab.get(k)
        if b is not None:
            if b.hi is not None and b.hi < hi:
                hi, source = b.hi, f"{source}; hi from {b.why}"
            if b.lo is not None and b.lo > lo:
                lo, source = b.lo, f"{source}; lo from {b.why}"
        _check(k, f"{cls.__name__}.tunable", lo, hi, t.log)
        space[k] = Dimension(k, float(lo), float(hi), t.log, book, source)
    return space


__all__ = ["DEFAULT_FACTOR", "Dimension", "parse", "resolve"]
