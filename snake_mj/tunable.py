"""What a controller declares about its tunable gains, below the controllers that declare them.

A controller class lists the ``Params`` keys a tuner may change (``tunable``: ``{key: Tunable(...)}``,
:func:`gains` for several positive gains) and the bounds its stability conditions put on single
keys (``stability_bounds``: ``{key: Bound(...)}``, :func:`sampled_data_bound` for the held-input
bound K·Te < 2). The search space a tuner draws from is made of these declarations by
:func:`snake_mj.experiments.search_space.resolve`; nothing here imports the tuning code.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tunable:
    """How a key may be tuned (declared in a controller's ``tunable``).

    Attributes:
        lo: lower bound; None: the scenario's value / 10 (it must be a positive number).
        hi: upper bound; None: the scenario's value × 10.
        log: sample on a log scale (gains); False: linear.
    """

    lo: float | None = None
    hi: float | None = None
    log: bool = True


@dataclass(frozen=True)
class Bound:
    """A bound from a stability condition (``Controller.stability_bounds``): ``lo < value < hi``.

    Attributes:
        lo: lower limit or None.
        hi: upper limit or None.
        why: the condition and where the book states it (e.g. "eq. 3.9: M̄_h < 2/λmax(M_h⁻¹)").
    """

    lo: float | None = None
    hi: float | None = None
    why: str = ""


def gains(*keys: str) -> dict[str, Tunable]:
    """``{key: Tunable()}``: positive gains with the default bounds (value ×/÷ 10, log scale)."""
    return {k: Tunable() for k in keys}


def sampled_data_bound(control_dt: float, *keys: str, rate: float = 1.0, what: str = "") -> dict[str, Bound]:
    """The sampled-data bound ``k · Te · rate < 2`` on each of ``keys`` (a damping or first-order
    gain whose loop the held torque closes once per period Te; ``rate`` = λmax of the loop's inverse
    inertia, 1 for a computed-torque loop whose inertia the law inverts)."""
    hi = 2.0 / (control_dt * rate)
    return {k: Bound(hi=hi, why=f"sampled-data bound {k}·Te{'·λmax' if rate != 1.0 else ''} < 2{what}")
            for k in keys}


__all__ = ["Bound", "Tunable", "gains", "sampled_data_bound"]
