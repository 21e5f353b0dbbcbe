"""The double pendulum on MuJoCo: the MJCF built in code, the plant and the pose writer.

The MJCF matches the analytic convention of :mod:`snake_mj.robots.double_pendulum.model`: the links
hang from a pivot at the world origin in the x-z plane; hinge ``shoulder`` (axis +y) turns link 1
from the upward vertical, so that its tip is at (l sin q0, l cos q0); hinge ``elbow`` is the
*relative* angle, θ2 = q0 + q1. Each link body carries its point mass as an ``inertial`` at its
tip with a negligible rotational inertia (1e-9 kg m², against m l² = 1 kg m²: 1e-9 relative);
the capsules are visual only (no mass, no contacts). One motor drives the shoulder (B = [1, 0]ᵀ),
the elbow is free; no joint damping, no armature. RK4 at 1 ms, as the analytic plant, so that
the engine cross-check compares models, not integrators.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from snake_mj.mjcf import compile_model, root_element
from snake_mj.plant.mujoco import MujocoPlant
from snake_mj.robots.double_pendulum.model import DoublePendulumModel, PendulumParams
from snake_mj.state import BookState

POINT_INERTIA = 1e-9
"""Rotational inertia of each tip mass (kg m²): MuJoCo needs a positive one; 1e-9 of m l²."""


def build_double_pendulum(params: PendulumParams | None = None, timestep: float = 1e-3):
    """The double pendulum as a ``dm_control.mjcf.RootElement`` (module docstring)."""
    params = params or PendulumParams()
    l, m = params.length, params.mass
    root = root_element("double_pendulum", timestep, params.gravity, "Newton", 100, 1e-10, "RK4")
    root.statistic.extent = 4 * l
    root.asset.add("material", name="rod", rgba=[0.85, 0.55, 0.2, 1.0])
    root.asset.add("material", name="bob", rgba=[0.85, 0.25, 0.2, 1.0])
    wb = root.worldbody
    wb.add("light", name="sun", pos=[0, -3 * l, 4 * l], dir=[0, 0.6, -1], directional=True)
    wb.add("camera", name="track", pos=[0, -6.5 * l, 0.0], xyaxes=[1, 0, 0, 0, 0, 1])
    wb.add("geom", name="pivot", type="box", size=[0.08 * l, 0.04 * l, 0.04 * l], rgba=[0.3, 0.3, 0.35, 1],
           contype=0, conaffinity=0)
    wb.add("geom", name="backdrop", type="box", pos=[0, 0.3 * l, 0], size=[6 * l, 0.01, 6 * l],
           rgba=[0.16, 0.24, 0.32, 1], contype=0, conaffinity=0)
    visual = dict(contype=0, conaffinity=0, mass=0, density=0)
    parent = wb
    for i, joint in ((1, "shoulder"), (2, "elbow")):
        body = parent.add("body", name=f"link_{i}", pos=[0, 0, 0] if i == 1 else [0, 0, l])
        body.add("joint", name=joint, type="hinge", axis=[0, 1, 0], limited=False, damping=0.0, armature=0.0)
        body.add("inertial", pos=[0, 0, l], mass=m, diaginertia=[POINT_INERTIA] * 3)
        body.add("geom", name=f"rod_{i}", type="capsule", fromto=[0, 0, 0, 0, 0, l], size=[0.02 * l],
                 material="rod", **visual)
        body.add("geom", name=f"bob_{i}", type="sphere", pos=[0, 0, l], size=[0.07 * l], material="bob", **visual)
        parent = body
    kw = dict(ctrllimited=False)
    if math.isfinite(params.torque_limit):
        kw = dict(ctrllimited=True, ctrlrange=[-params.torque_limit, params.torque_limit])
    root.actuator.add("motor", name="shoulder_motor", joint="shoulder", gear=[1], **kw)
    return root


class PendulumPose:
    """Book state ↔ MuJoCo state of the pendulum (θ1 = q0, θ2 = q0 + q1)."""

    def __init__(self, model, params: PendulumParams, prefix: str = "") -> None:
        jid = lambda name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, prefix + name)  # noqa: E731
        self.q = np.array([model.jnt_qposadr[jid("shoulder")], model.jnt_qposadr[jid("elbow")]])
        self.v = np.array([model.jnt_dofadr[jid("shoulder")], model.jnt_dofadr[jid("elbow")]])
        self.model = DoublePendulumModel(params)

    def write(self, qpos: np.ndarray, s: BookState, qvel: np.ndarray | None = None) -> None:
        qpos[self.q] = [s.theta[0], s.theta[1] - s.theta[0]]
        if qvel is not None:
            qvel[self.v] = [s.theta_dot[0], s.theta_dot[1] - s.theta_dot[0]]

    def read(self, qpos: np.ndarray, qvel: np.ndarray) -> BookState:
        a, b = qpos[self.q]
        ad, bd = qvel[self.v]
        return self.model.state(np.array([a, a + b]), np.array([ad, ad + bd]))


class MujocoDoublePendulumPlant(MujocoPlant):
    """The double pendulum stepped by MuJoCo (module docstring).

    Args:
        params: the true pendulum.
        control_dt: control period (s), a whole multiple of ``timestep``.
        timestep: MuJoCo's step (s).
    """

    kind = "double-pendulum"
    n_inputs = 1
    power_map = np.array([[1.0, 0.0]])

    def __init__(self, params: PendulumParams, control_dt: float = 1e-3, timestep: float = 1e-3) -> None:
        model = compile_model(build_double_pendulum(params, timestep))
        act = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "shoulder_motor")]
        super().__init__(model, control_dt, params.torque_limit, np.array(act))
        self.n = 2
        self.pose = PendulumPose(model, params)

    def reset(self, state: BookState) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.pose.write(self.data.qpos, state, self.data.qvel)
        mujoco.mj_forward(self.model, self.data)
        self.time = 0.0
        self._warn0 = self._warning_count()

    def observe(self) -> BookState:
        return self.pose.read(self.data.qpos, self.data.qvel)


__all__ = ["MujocoDoublePendulumPlant", "PendulumPose", "build_double_pendulum"]
