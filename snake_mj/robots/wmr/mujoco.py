"""The wheeled mobile robot on MuJoCo: the MJCF built in code, the plant and the pose writer.

A differential-drive body on a plane: a chassis box (0.9 kg, 0.16 × 0.11 × 0.04 m) on a free joint,
its CM on the wheel axle as the book assumes; two wheels (cylinders of radius r, 0.05 kg each, 10 mm
wide) on hinges at ±B/2 driven by velocity servos (torque k_v (ω_cmd − ω), clipped to
±``wheel_torque_limit``; wheel speed commands clipped to ±``max_wheel_speed`` when it is finite);
two frictionless caster spheres (front and back, ``condim = 1`` with ``priority = 1``, so that the
floor's friction does not apply to them)
keep it level. Wheel-floor friction μ (``condim = 3``). What the engine adds
to the kinematic model (5.3): the body's inertia and the servo's lag (the robot starts at rest
and must accelerate), the motors' torque limit and wheel slip when traction runs out. The
implicit-in-velocity integrator keeps the stiff servo damping stable at 1 ms (explicit Euler
needs k_v dt / I_wheel < 2, and I_wheel = 2.25e-5 kg m² gives 2.2).

Observation: (x, y) of the chassis origin (the axle centre), its yaw from the free joint's
quaternion, unwrapped to a continuous angle, ẋ, ẏ in the world frame and the yaw rate.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from snake_mj.mjcf import compile_model, root_element
from snake_mj.plant.mujoco import MujocoPlant
from snake_mj.robots.wmr.model import CHASSIS_HALF_M, WMRParams, wheel_speeds
from snake_mj.robots.wmr.plant import WMRPlant
from snake_mj.state import BookState

WHEEL_MASS = 0.05
"""kg, each wheel."""
CASTER_RADIUS = 0.01
"""m; the casters touch the floor at the chassis ends."""


def build_wmr(params: WMRParams | None = None, timestep: float = 1e-3,
              reference_path: np.ndarray | None = None):
    """The WMR on a plane as a ``dm_control.mjcf.RootElement`` (module docstring).

    Args:
        params: the robot.
        timestep: MuJoCo's step (s).
        reference_path: optional (k, 2) points drawn as small green sites (videos only).
    """
    params = params or WMRParams()
    r, B = params.wheel_radius, params.track
    root = root_element("wmr", timestep, 9.81, "Newton", 50, 1e-10, "implicitfast")
    root.statistic.extent = 3.0
    root.asset.add("material", name="body", rgba=[0.25, 0.45, 0.8, 1.0])
    root.asset.add("material", name="wheel", rgba=[0.15, 0.15, 0.15, 1.0])
    wb = root.worldbody
    wb.add("light", name="sun", pos=[0, 0, 4], dir=[0, 0, -1], directional=True)
    wb.add("geom", name="floor", type="plane", size=[5, 5, 0.1], material="grid")
    if reference_path is not None:
        for k, (x, y) in enumerate(np.asarray(reference_path, float)):
            wb.add("site", name=f"ref_{k}", pos=[x, y, 0.002], size=[0.008], rgba=[0.2, 0.85, 0.3, 1])
    body = wb.add("body", name="chassis", pos=[0, 0, r])
    body.add("freejoint", name="root")
    body.add("camera", name="track", mode="track", pos=[0.0, -0.9, 1.2], xyaxes=[1, 0, 0, 0, 0.8, 0.6])
    hx, hy, hz = CHASSIS_HALF_M
    body_mass = params.mass - 2 * WHEEL_MASS
    body.add("geom", name="chassis", type="box", size=[hx, hy, hz], mass=body_mass, material="body",
             contype=0, conaffinity=0)
    body.add("geom", name="nose", type="box", pos=[hx, 0, hz], size=[0.01, 0.01, 0.005], rgba=[1, 0.8, 0.1, 1],
             contype=0, conaffinity=0, mass=0)
    for k, x in enumerate((hx - CASTER_RADIUS, -(hx - CASTER_RADIUS))):
        body.add("geom", name=f"caster_{k}", type="sphere", pos=[x, 0, CASTER_RADIUS - r], size=[CASTER_RADIUS],
                 condim=1, priority=1, friction=[0, 0, 0], mass=0.0, rgba=[0.6, 0.6, 0.6, 1])
    for side, y in (("right", -B / 2), ("left", B / 2)):
        w = body.add("body", name=f"wheel_{side}", pos=[0, y, 0])
        w.add("joint", name=f"wheel_{side}", type="hinge", axis=[0, 1, 0], limited=False, damping=0.0)
        w.add("geom", name=f"wheel_{side}", type="cylinder", size=[r, 0.005], euler=[math.pi / 2, 0, 0],
              mass=WHEEL_MASS, friction=[params.wheel_friction, 0.005, 0.0001], condim=3, material="wheel")
        lim = params.max_wheel_speed
        ctrl = dict(ctrllimited=True, ctrlrange=[-lim, lim]) if math.isfinite(lim) else dict(ctrllimited=False)
        root.actuator.add("velocity", name=f"servo_{side}", joint=f"wheel_{side}", kv=params.wheel_kv, **ctrl,
                          forcelimited=True, forcerange=[-params.wheel_torque_limit, params.wheel_torque_limit])
    return root


def yaw_of(quat: np.ndarray) -> float:
    """Yaw (rad) of a (w, x, y, z) quaternion, in (−π, π]."""
    w, x, y, z = quat
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class WMRPose:
    """Book state ↔ the free joint of the chassis (at rest height r)."""

    def __init__(self, model, params: WMRParams, prefix: str = "") -> None:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, prefix + "root")
        self.q, self.v = int(model.jnt_qposadr[jid]), int(model.jnt_dofadr[jid])
        self.z = params.wheel_radius

    def write(self, qpos: np.ndarray, s: BookState, qvel: np.ndarray | None = None) -> None:
        th = float(s.theta[0])
        qpos[self.q : self.q + 7] = [s.p[0], s.p[1], self.z, math.cos(th / 2), 0.0, 0.0, math.sin(th / 2)]
        if qvel is not None:
            qvel[self.v : self.v + 6] = [s.p_dot[0], s.p_dot[1], 0.0, 0.0, 0.0, s.theta_dot[0]]


class MujocoWMRPlant(WMRPlant, MujocoPlant):
    """The WMR stepped by MuJoCo; the controller's (v, ω) become the two wheels' speed commands.

    Args:
        params: the robot.
        control_dt: control period (s), a whole multiple of ``timestep``.
        timestep: MuJoCo's step (s).
    """

    def __init__(self, params: WMRParams, control_dt: float = 1e-3, timestep: float = 1e-3) -> None:
        model = compile_model(build_wmr(params, timestep))
        act = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo_{s}") for s in ("right", "left")]
        MujocoPlant.__init__(self, model, control_dt, math.inf, np.array(act))
        self.params = params
        self.n = 1
        self.pose = WMRPose(model, params)
        self._yaw = 0.0

    def reset(self, state: BookState) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.pose.write(self.data.qpos, state, self.data.qvel)
        mujoco.mj_forward(self.model, self.data)
        self._yaw = float(state.theta[0])
        self.time = 0.0
        self._warn0 = self._warning_count()

    def _controls(self, u: np.ndarray) -> tuple[float, float]:
        return wheel_speeds(self.params, float(u[0]), float(u[1]))

    def _after_step(self) -> None:
        y = yaw_of(self.data.qpos[self.pose.q + 3 : self.pose.q + 7])  # unwrapped: the nearest to the last yaw
        self._yaw += math.remainder(y - self._yaw, 2 * math.pi)

    def observe(self) -> BookState:
        d, q, v = self.data, self.pose.q, self.pose.v
        return BookState(np.array([self._yaw]), d.qpos[q : q + 2].copy(), d.qvel[v + 5 : v + 6].copy(),
                         d.qvel[v : v + 2].copy())

    def wheel_rates(self) -> np.ndarray:
        """Measured wheel speeds (ω_R, ω_L) (rad/s)."""
        j = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, f"wheel_{s}") for s in ("right", "left")]
        return self.data.qvel[self.model.jnt_dofadr[j]].copy()


__all__ = ["MujocoWMRPlant", "WMRPose", "build_wmr", "yaw_of"]
