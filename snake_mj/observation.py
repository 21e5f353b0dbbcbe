"""What a learned policy observes: the measurement of one control step as named arrays, and as
the flat vector a policy network takes.

One definition for the environments (:mod:`snake_mj.envs`, where an agent learns) and for the
policy controller (:mod:`controllers.policy`, where the exported network runs in the control
loop), so that a policy sees at evaluation exactly what it saw in training. Everything is computed
from the :class:`~snake_mj.protocol.Measurement` (with the task's measurement noise, as a
controller sees it), never from the plant's true state:

- ``theta`` (n, rad), ``theta_dot`` (n, rad/s), ``p`` (2, m), ``p_dot`` (2, m/s) as measured;
- ``head_angle_error`` (1, rad): θ_n − θ_ref;
- ``vt_error`` (1, m/s): v_t − v_ref with v_t = cos θ_n ṗ_x + sin θ_n ṗ_y (book eq. 1.36).

:data:`KEYS` is the flat vector's order: the keys sorted, as Gymnasium's ``Dict`` space orders them
(so ``FlattenObservation`` gives the same vector as :func:`flat`).
"""

from __future__ import annotations

import math

import numpy as np

from snake_mj.protocol import Measurement

KEYS = ("head_angle_error", "p", "p_dot", "theta", "theta_dot", "vt_error")
"""The observation's keys, in the flat vector's order (sorted)."""


def sizes(n: int) -> dict[str, int]:
    """The length of each key's array for an n-link snake."""
    return {"head_angle_error": 1, "p": 2, "p_dot": 2, "theta": n, "theta_dot": n, "vt_error": 1}


def observe(meas: Measurement) -> dict[str, np.ndarray]:
    """The observation of one measurement (module docstring)."""
    ref = meas.reference
    thn = float(meas.theta[-1])
    vt = math.cos(thn) * float(meas.p_dot[0]) + math.sin(thn) * float(meas.p_dot[1])
    return {"head_angle_error": np.array([thn - ref.heading]), "p": np.array(meas.p, dtype=float),
            "p_dot": np.array(meas.p_dot, dtype=float), "theta": np.array(meas.theta, dtype=float),
            "theta_dot": np.array(meas.theta_dot, dtype=float), "vt_error": np.array([vt - ref.speed])}


def flat(obs: dict[str, np.ndarray]) -> np.ndarray:
    """The observation as one float64 vector, in :data:`KEYS` order."""
    return np.concatenate([np.asarray(obs[k], dtype=float).ravel() for k in KEYS])


__all__ = ["KEYS", "flat", "observe", "sizes"]
