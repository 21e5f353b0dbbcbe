"""The kernel backend of a run, chosen once: ``"numba"`` (compiled, the default) or ``"numpy"``.

The scenario key ``kernels`` names it. Every part with two implementations of the same arithmetic
(the analytic plants' RK4, the MuJoCo snake's state read and contact sums, the model-based
controllers' nominal terms and fused steps) picks one when it is built, with :func:`choose`, and
binds it: no step compares the name or tests which path is bound. The numpy paths are the
references the compiled ones are tested against (``tests/test_fast_kernels.py``: within 1e-9
relative on any state).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

KERNELS = ("numba", "numpy")
"""The backends, by the scenario's ``kernels`` value."""
DEFAULT_KERNELS = "numba"
"""The backend of a part built without naming one (the scenarios' default too)."""

T = TypeVar("T")


def check(name: str) -> str:
    """``name`` if it is a backend; ValueError naming the key ``kernels`` otherwise."""
    if name not in KERNELS:
        raise ValueError(f"kernels = {name!r}: must be one of {KERNELS}")
    return name


def choose(name: str, compiled: Callable[[], T], reference: Callable[[], T]) -> T:
    """What ``compiled()`` builds for ``"numba"``, what ``reference()`` builds for ``"numpy"``: the
    one place a part's backend is decided (each argument is called only when chosen, so the
    compiled kernels are not loaded on the numpy path)."""
    return compiled() if check(name) == "numba" else reference()


__all__ = ["DEFAULT_KERNELS", "KERNELS", "check", "choose"]
