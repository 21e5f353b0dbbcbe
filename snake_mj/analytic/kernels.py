"""The nominal-model functions of one kernel backend (:mod:`snake_mj.backend`): ``"numba"``
(compiled, :mod:`snake_mj.analytic.fast`) or ``"numpy"`` (the reference implementation in
:mod:`snake_mj.analytic`).

The model-based controllers evaluate their nominal-model terms (constraint terms of book eqs.
1.29-1.38, the body-shape torque of eq. 1.31) with the set their context names. Both agree within
1e-9 relative on any state (``tests/test_fast_kernels.py``); whole runs agree as far as the
dynamics allow.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

from snake_mj.backend import DEFAULT_KERNELS, KERNELS, choose


@dataclass(frozen=True)
class Kernels:
    """One implementation of the nominal-model functions (same signatures as the numpy ones)."""

    name: str
    constraint_terms: Callable
    body_shape_torque: Callable
    joint_acceleration_torque: Callable


def _compiled() -> Kernels:
    from snake_mj.analytic import fast as f

    return Kernels("numba", f.constraint_terms, f.body_shape_torque, f.joint_acceleration_torque)


def _reference() -> Kernels:
    from snake_mj.analytic import constraint as c

    return Kernels("numpy", c.constraint_terms, c.body_shape_torque, c.joint_acceleration_torque)


@lru_cache(maxsize=2)
def kernels(name: str = DEFAULT_KERNELS) -> Kernels:
    """The kernel set ``name`` (raises ValueError naming the key for another name)."""
    return choose(name, _compiled, _reference)


__all__ = ["KERNELS", "Kernels", "kernels"]
