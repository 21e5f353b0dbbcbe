"""The choice of model kernels: ``"numba"`` (compiled, :mod:`snake_mj.analytic.fast`, the default)
or ``"numpy"`` (the reference implementation in :mod:`snake_mj.analytic`).

Scenario key ``kernels``; the analytic plants integrate with the chosen RK4 and the model-based
controllers evaluate their nominal-model terms (constraint terms of book eqs. 1.29-1.38, the
body-shape torque of eq. 1.31) with it. Both agree within 1e-9 relative on any state
(``tests/test_fast_kernels.py``); whole runs agree as far as the dynamics allow.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

KERNELS = ("numba", "numpy")


@dataclass(frozen=True)
class Kernels:
    """One implementation of the nominal-model functions (same signatures as the numpy ones)."""

    name: str
    constraint_terms: Callable
    body_shape_torque: Callable
    joint_acceleration_torque: Callable


@lru_cache(maxsize=2)
def kernels(name: str = "numba") -> Kernels:
    """The kernel set ``name`` (raises ValueError naming the key for another name)."""
    if name == "numpy":
        from snake_mj.analytic import constraint as c

        return Kernels("numpy", c.constraint_terms, c.body_shape_torque, c.joint_acceleration_torque)
    if name == "numba":
        from snake_mj.analytic import fast as f

        return Kernels("numba", f.constraint_terms, f.body_shape_torque, f.joint_acceleration_torque)
    raise ValueError(f"kernels = {name!r}: must be one of {KERNELS}")


__all__ = ["KERNELS", "Kernels", "kernels"]
