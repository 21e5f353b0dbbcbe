"""MJCF models of the planar snake and of the elliptical-link channel, built with dm_control.mjcf.

Kinematic tree (both models): link n (the head) is the root body; link i hangs from link i+1
toward the tail through a hinge about z at their shared end, so the hinge angle of joint i is the
book's φ_i = θ_i − θ_{i+1} and a motor on it applies the book's τ_i (torque on link i from link
i+1). Every body frame sits at its link CM with x along the link. Names:

| element | name |
|---|---|
| link bodies, tail → head | ``link_1`` … ``link_n`` |
| head planar joints | ``root_x``, ``root_y``, ``root_yaw`` (+ ``root_z`` on the planar model) |
| joint i (between links i, i+1) | ``joint_i`` (hinge), ``lift_i`` (z slide, planar model) |
| motors | ``motor_i`` |
| ground / wall pairs | ``ground_i`` / ``wall_left_i``, ``wall_right_i`` |

Planar model: explicit inertia, one z slide per link (each link carries its own weight),
anisotropic Coulomb ground friction through explicit ``<pair>`` elements with ``condim=3`` and an
elliptic cone, and collision geometry ``contact="point"`` (a capsule of tiny half length at the CM,
aligned with the link, whose plane contact frame keeps its first tangent along the link) or
``contact="capsule"`` (the full capsule: two contacts near the link ends).

Channel model: ellipsoid links, two wall planes at x = 0 and x = d, no gravity and no floor (the
book's channel has no ground friction, so nothing must touch a floor), joint damping μ_τ when the
damping has the joint form (the link form is a torque the plant applies), and wall pairs whose
softness follows the Hertz law of book eqs. 6.8-6.10 (see :mod:`snake_mj.robots.snake.contact_fit`), frictionless
when the plant applies the wall law itself (``wall_friction = "applied"``, the default).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from snake_mj.errors import ParameterError
from snake_mj.mjcf import root_element, to_xml
from snake_mj.params import GRAVITY, ChannelParams, RobotParams, channel_robot

CONTACT_OPTIONS = ("point", "capsule")
VERTICAL_OPTIONS = ("per_link", "root")
WALL_FRICTION_OPTIONS = ("applied", "native")
"""How the MuJoCo channel realizes wall friction (:class:`ChannelMJCF`)."""
POINT_HALF_LENGTH = 1e-4
"""Half length (m) of the collision capsule of ``contact="point"``."""


@dataclass(frozen=True)
class PlanarMJCF:
    """Options of the planar MJCF model (defaults: the contact model chosen in issue 3).

    Attributes:
        contact: ``"point"`` or ``"capsule"``.
        radius: capsule radius (m).
        timestep: physics step (s).
        solref, solimp: ground contact softness. The impedance starts at 0 so that a contact's
            force grows smoothly from zero with penetration (MuJoCo's default solimp starts at
            0.9, which makes the chain chatter, lose contacts and levitate when sliding).
        solver, iterations, tolerance: MuJoCo constraint solver settings.
        mu: initial pair friction (μ_t, μ_n); the plant sets it every control step.
        vertical: ``"per_link"`` (a z slide on every link, so each carries its own weight: the
            default) or ``"root"`` (one z slide for the whole chain; kept to re-measure why not).
    """

    contact: str = "point"
    radius: float = 0.02
    timestep: float = 1e-3
    solref: tuple[float, float] = (0.002, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.0, 0.95, 0.0005, 0.5, 2.0)
    solver: str = "CG"
    iterations: int = 100
    tolerance: float = 1e-10
    mu: tuple[float, float] = (0.1, 0.6)
    integrator: str = "Euler"
    vertical: str = "per_link"

    def __post_init__(self) -> None:
        if self.vertical not in VERTICAL_OPTIONS:
            raise ParameterError("mujoco.vertical", self.vertical, f"must be one of {VERTICAL_OPTIONS}")
        if self.contact not in CONTACT_OPTIONS:
            raise ParameterError("robot.contact", self.contact, f"must be one of {CONTACT_OPTIONS}")
        for name in ("radius", "timestep", "tolerance"):
            v = getattr(self, name)
            if not (v > 0) or not math.isfinite(v):
                raise ParameterError(f"mujoco.{name}", v, "must be a positive finite number")
        if any(not (m >= 0) for m in self.mu):
            raise ParameterError("mujoco.mu", self.mu, "friction coefficients must be >= 0")


def _validate_robot(robot: RobotParams) -> None:
    if not isinstance(robot, RobotParams):
        raise ParameterError("robot", robot, "must be a RobotParams")


def _chain(root, robot: RobotParams, geom_fn, lift: str | None, damping: float, z0: float):
    """Add the head root body and the chain of links; return the list of link bodies (tail→head)."""
    n, l = robot.n, robot.half_length
    head = root.worldbody.add("body", name=f"link_{n}", pos=[0.0, 0.0, z0])
    head.add("joint", name="root_x", type="slide", axis=[1, 0, 0], limited=False)
    head.add("joint", name="root_y", type="slide", axis=[0, 1, 0], limited=False)
    if lift is not None:
        head.add("joint", name="root_z", type="slide", axis=[0, 0, 1], limited=False)
    head.add("joint", name="root_yaw", type="hinge", axis=[0, 0, 1], limited=False)
    bodies = [head]
    parent = head
    for i in range(n - 1, 0, -1):
        body = parent.add("body", name=f"link_{i}", pos=[-2.0 * l, 0.0, 0.0])
        if lift == "per_link":
            body.add("joint", name=f"lift_{i}", type="slide", axis=[0, 0, 1], limited=False)
        body.add("joint", name=f"joint_{i}", type="hinge", axis=[0, 0, 1], pos=[l, 0, 0],
                 limited=False, damping=damping)
        bodies.append(body)
        parent = body
    for k, body in enumerate(bodies):
        i = n - k
        body.add("inertial", pos=[0, 0, 0], mass=robot.mass,
                 diaginertia=[robot.inertia, robot.inertia, robot.inertia])
        geom_fn(body, i)
    for i in range(1, n):
        kw = {}
        if math.isfinite(robot.torque_limit):
            kw = dict(ctrllimited=True, ctrlrange=[-robot.torque_limit, robot.torque_limit])
        else:
            kw = dict(ctrllimited=False)
        root.actuator.add("motor", name=f"motor_{i}", joint=f"joint_{i}", gear=[1], **kw)
    return bodies[::-1]


def build_planar(robot: RobotParams | None = None, opts: PlanarMJCF | None = None):
    """The planar snake on flat ground as a ``dm_control.mjcf.RootElement``.

    Args:
        robot: robot parameters (book Table 2.1 by default).
        opts: MJCF options (contact geometry, softness, solver).
    """
    robot = robot or RobotParams()
    opts = opts or PlanarMJCF()
    _validate_robot(robot)
    l, r = robot.half_length, opts.radius
    for name in ("mass", "inertia", "half_length"):
        if not (getattr(robot, name) > 0):
            raise ParameterError(f"robot.{name}", getattr(robot, name), "must be positive")
    if r >= l:
        raise ParameterError("mujoco.radius", r, f"must be smaller than the half link length {l}")
    root = root_element("planar_snake", opts.timestep, GRAVITY, opts.solver, opts.iterations,
                     opts.tolerance, opts.integrator)
    floor = root.worldbody.add("geom", name="floor", type="plane", size=[100, 100, 0.05],
                               material="grid", contype=0, conaffinity=0)
    root.worldbody.add("light", name="sun", pos=[0, 0, 4], dir=[0, 0, -1], directional=True,
                       diffuse=[0.5, 0.5, 0.5], castshadow=False)
    half = POINT_HALF_LENGTH if opts.contact == "point" else l - r
    contact_geoms = []

    def geom(body, i):
        mat = "head" if i == robot.n else "link"
        # visual: the full link (no collision); collision: the contact capsule along the link
        body.add("geom", name=f"visual_{i}", type="capsule", size=[r, l - r], euler=[0, math.pi / 2, 0],
                 contype=0, conaffinity=0, group=1, material=mat, mass=0)
        contact_geoms.append(body.add("geom", name=f"contact_{i}", type="capsule", size=[r, half],
                                      euler=[0, math.pi / 2, 0], contype=0, conaffinity=0, group=3,
                                      rgba=[0.2, 0.8, 0.2, 0.3], mass=0))

    _chain(root, robot, geom, lift=opts.vertical, damping=0.0, z0=r)
    mu_t, mu_n = opts.mu
    for g in sorted(contact_geoms, key=lambda g: int(g.name.split("_")[1])):
        i = int(g.name.split("_")[1])
        root.contact.add("pair", name=f"ground_{i}", geom1=g, geom2=floor, condim=3,
                         friction=[mu_t, mu_n, 0.0, 0.0, 0.0], solref=list(opts.solref),
                         solimp=list(opts.solimp))
    head = root.worldbody.find("body", f"link_{robot.n}")
    # trackcom keeps the offset to the chain's CM that the camera has at qpos0 (CM at −(n−1) l)
    cm0 = -(robot.n - 1) * l
    head.add("camera", name="track", mode="trackcom", pos=[cm0, 0, 2.2], xyaxes=[1, 0, 0, 0, 1, 0], fovy=45)
    head.add("camera", name="oblique", mode="trackcom", pos=[cm0, -1.6, 1.3], xyaxes=[1, 0, 0, 0, 0.63, 0.78],
             fovy=45)
    root.worldbody.add("site", name="heading_ref", type="box", size=[3.0, 0.006, 0.002],
                       pos=[0, 0, 0.002], rgba=[0.1, 0.9, 0.3, 1.0], group=2)
    return root


@dataclass(frozen=True)
class ChannelMJCF:
    """Options of the channel MJCF model.

    Attributes:
        thickness: vertical semi-axis of the ellipsoid links (m); it does not enter the planar
            contact (walls are vertical) and only sets the look.
        timestep: physics step (s).
        wall_solref, wall_solimp: softness of the wall pairs: a direct stiffness and damping per
            unit inverse weight, written into each pair scaled by its link's ``body_invweight0``.
            None (the default): the Hertz fit of :func:`snake_mj.robots.snake.contact_fit.wall_softness` for the
            channel being built (no fit is computed when the stiffness is scheduled).
        wall_solreffriction: direct reference (−k, −b) of the friction rows, b per unit inverse
            weight (scaled per pair like the normal stiffness). Friction rows need their own
            reference: with the normal row's light damping wall friction would be a weak viscous
            damper that never slides; with a stiff one (a positive time constant) the elliptic
            cone's convex relaxation pushes a sliding link off the wall (normal force grows as
            μ b v). b = 10 with ``impratio`` = 1000 slides at μ N from 0.5 mm/s and shifts the
            penetration by under 0.06 mm at 5 cm/s (measured; see the tests).
        impratio: frictional-to-normal impedance ratio (global option); large, so that friction
            saturates at low slip although its reference damping is small.
        hertz_schedule: the plant reschedules each wall pair's stiffness every control step so
            that the force follows the Hertz law exactly at every penetration
            (:func:`snake_mj.robots.snake.contact_fit.secant_solref`); the XML keeps the static fit.
        margin: contact margin (m); contact engages within r_rub of the wall (book eqs. 6.8-6.9).
        wall_friction: ``"applied"`` (default): the wall pairs are frictionless (``condim`` 1) and
            the plant applies the configured wall law (:meth:`ChannelModel.wall_friction`) as an
            external force on each link every physics step, from MuJoCo's normal force and the
            slip of the contact point; ``"native"``: MuJoCo's own friction cone (``condim`` 3,
            the coefficient set from the slip direction every step), which can only resist slip.
    """

    thickness: float = 0.02
    timestep: float = 1e-3
    wall_solref: tuple[float, float] | None = None
    wall_solimp: tuple[float, float, float, float, float] | None = None
    wall_solreffriction: tuple[float, float] = (-1.0, -10.0)
    impratio: float = 1000.0
    hertz_schedule: bool = True
    margin: float | None = None
    solver: str = "Newton"
    iterations: int = 100
    tolerance: float = 1e-10
    integrator: str = "Euler"
    wall_friction: str = "applied"

    def __post_init__(self) -> None:
        for name in ("thickness", "timestep", "tolerance"):
            v = getattr(self, name)
            if not (v > 0) or not math.isfinite(v):
                raise ParameterError(f"mujoco.{name}", v, "must be a positive finite number")
        if self.wall_friction not in WALL_FRICTION_OPTIONS:
            raise ParameterError("mujoco.wall_friction", self.wall_friction,
                                 f"must be one of {WALL_FRICTION_OPTIONS}")


def build_channel(
    robot: RobotParams | None = None, channel: ChannelParams | None = None, opts: ChannelMJCF | None = None
):
    """The snake of ellipsoid links between two walls (book ch. 6) as an ``mjcf.RootElement``."""
    channel = channel or ChannelParams()
    robot = robot or channel_robot()
    opts = opts or ChannelMJCF()
    _validate_robot(robot)
    if abs(robot.half_length - channel.b) > 1e-12:
        raise ParameterError("robot.half_length", robot.half_length,
                             f"must equal the ellipse semi-major axis channel.b = {channel.b}")
    root = root_element("channel_snake", opts.timestep, 0.0, opts.solver, opts.iterations,
                     opts.tolerance, opts.integrator, opts.impratio)
    if opts.wall_solref is None or opts.wall_solimp is None:
        from dataclasses import replace

        from snake_mj.robots.snake.contact_fit import wall_softness

        solref, solimp = wall_softness(channel, scheduled=opts.hertz_schedule)
        opts = replace(opts, wall_solref=opts.wall_solref or solref, wall_solimp=opts.wall_solimp or solimp)
    d = channel.width
    margin = channel.r_rub if opts.margin is None else opts.margin
    # visual floor only: the channel has no ground friction and no gravity
    root.worldbody.add("geom", name="floor", type="plane", size=[5, 100, 0.05], pos=[0, 0, -opts.thickness],
                       material="grid", contype=0, conaffinity=0)
    root.worldbody.add("light", name="sun", pos=[d / 2, 0, 4], dir=[0, 0, -1], directional=True,
                       diffuse=[0.5, 0.5, 0.5], castshadow=False)
    # wall planes: normal +x at x = 0, normal −x at x = d (plane normal is its local z axis)
    # (rotations about y keep the plane's local y along the channel: size = 0.05 m up, 50 m along)
    left = root.worldbody.add("geom", name="wall_left", type="plane", pos=[0, 0, 0], size=[0.05, 50, 0.01],
                              euler=[0, math.pi / 2, 0], material="wall", contype=0, conaffinity=0, group=3)
    right = root.worldbody.add("geom", name="wall_right", type="plane", pos=[d, 0, 0], size=[0.05, 50, 0.01],
                               euler=[0, -math.pi / 2, 0], material="wall", contype=0, conaffinity=0, group=3)
    for name, x in (("wall_left_visual", -0.005), ("wall_right_visual", d + 0.005)):  # what the camera sees
        root.worldbody.add("geom", name=name, type="box", pos=[x, 0, 0.0], size=[0.005, 50, opts.thickness + 0.01],
                           material="wall", contype=0, conaffinity=0, group=1)
    links = []

    def geom(body, i):
        mat = "head" if i == robot.n else "link"
        links.append(body.add("geom", name=f"ellipse_{i}", type="ellipsoid",
                              size=[channel.b, channel.a, opts.thickness], contype=0, conaffinity=0,
                              material=mat, mass=0, margin=margin))

    # the link form of the damping (−μ_τ θ̇ on each link) is an applied body torque (the plant's);
    # MuJoCo's joint damping realizes the joint form
    _chain(root, robot, geom, lift=None, damping=channel.mu_tau if channel.damping == "joint" else 0.0, z0=0.0)
    condim = 1 if opts.wall_friction == "applied" else 3
    for g in sorted(links, key=lambda g: int(g.name.split("_")[1])):
        i = int(g.name.split("_")[1])
        for side, wall in (("left", left), ("right", right)):
            root.contact.add("pair", name=f"wall_{side}_{i}", geom1=g, geom2=wall, condim=condim,
                             friction=[channel.mu_fric, channel.mu_fric, 0.0, 0.0, 0.0],
                             solref=list(opts.wall_solref), solimp=list(opts.wall_solimp), margin=margin,
                             solreffriction=list(opts.wall_solreffriction))
    _scale_wall_pairs(root, opts)
    head = root.worldbody.find("body", f"link_{robot.n}")
    # trackcom keeps the world-frame offset to the CM that the camera has at qpos0 (chain along x,
    # CM at x = −(n−1) l); the snake runs along +y in the channel: look along +y from behind
    cm0 = -(robot.n - 1) * robot.half_length
    head.add("camera", name="track", mode="trackcom", pos=[cm0, -1.25, 2.0], xyaxes=[1, 0, 0, 0, 0.87, 0.5],
             fovy=50)
    head.add("camera", name="top", mode="trackcom", pos=[cm0, 0, 1.6], xyaxes=[1, 0, 0, 0, 1, 0], fovy=45)
    root.worldbody.add("site", name="heading_ref", type="box", size=[0.004, 50, 0.0005],
                       pos=[d / 2, 0, -opts.thickness + 0.0006], rgba=[0.1, 0.9, 0.3, 0.8], group=2)
    return root


def build_drag_probe(opts: PlanarMJCF | None = None, mass: float = 1.0, inertia: float = 1.6e-3,
                     half_length: float = 0.07):
    """One link of the planar model alone (same contact geometry and softness), with stiff
    velocity servos on x, y and yaw: the rig of the friction drag test."""
    opts = opts or PlanarMJCF()
    r = opts.radius
    root = root_element("drag_probe", opts.timestep, GRAVITY, opts.solver, opts.iterations, opts.tolerance,
                     "implicitfast")
    floor = root.worldbody.add("geom", name="floor", type="plane", size=[0, 0, 0.05], contype=0, conaffinity=0)
    body = root.worldbody.add("body", name="link", pos=[0, 0, r])
    for name, typ, axis in (("x", "slide", [1, 0, 0]), ("y", "slide", [0, 1, 0]), ("z", "slide", [0, 0, 1]),
                            ("yaw", "hinge", [0, 0, 1])):
        body.add("joint", name=name, type=typ, axis=axis, limited=False)
    body.add("inertial", pos=[0, 0, 0], mass=mass, diaginertia=[inertia] * 3)
    half = POINT_HALF_LENGTH if opts.contact == "point" else half_length - r
    g = body.add("geom", name="contact", type="capsule", size=[r, half], euler=[0, math.pi / 2, 0],
                 contype=0, conaffinity=0, mass=0)
    root.contact.add("pair", name="ground", geom1=g, geom2=floor, condim=3,
                     friction=[opts.mu[0], opts.mu[1], 0, 0, 0], solref=list(opts.solref), solimp=list(opts.solimp))
    for j, kv in (("x", 1e5), ("y", 1e5), ("yaw", 100.0)):
        root.actuator.add("velocity", name=f"servo_{j}", joint=j, kv=kv)
    return root


def _scale_wall_pairs(root, opts: ChannelMJCF) -> None:
    """Give each link-wall pair the direct stiffness and damping ``k Â_i``, ``b Â_i``.

    MuJoCo's static contact force is ``K d² x / ((1 − d) Â)`` with Â = ``body_invweight0`` of the
    link (see :mod:`snake_mj.robots.snake.contact_fit`), which differs along the chain; scaling the direct
    solref by Â gives every link the same force law. Â needs a compiled model, so this compiles
    once and writes the scaled values into the MJCF (the shipped XML is self-contained).
    """
    import mujoco

    m = mujoco.MjModel.from_xml_string(to_xml(root))
    k, b = -opts.wall_solref[0], -opts.wall_solref[1]
    kf, bf = -opts.wall_solreffriction[0], -opts.wall_solreffriction[1]
    for pair in root.contact.get_children("pair"):
        geom = pair.geom1.name if hasattr(pair.geom1, "name") else pair.geom1
        body = m.geom_bodyid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, geom)]
        inv = float(m.body_invweight0[body, 0])
        pair.solref = [-k * inv, -b * inv]
        pair.solreffriction = [-kf * inv, -bf * inv]


__all__ = ["CONTACT_OPTIONS", "WALL_FRICTION_OPTIONS", "ChannelMJCF", "PlanarMJCF", "VERTICAL_OPTIONS", "build_channel",
           "build_drag_probe", "build_planar"]
