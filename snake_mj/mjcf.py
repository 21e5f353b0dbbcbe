"""The MJCF helpers every robot's model uses, built with ``dm_control.mjcf``: the root element with
the project's options and look, the model's text and its compilation.

The robots' own builders are :mod:`snake_mj.robots.snake.mjcf` (the planar snake and the channel),
:mod:`snake_mj.robots.wmr.mujoco` and :mod:`snake_mj.robots.double_pendulum.mujoco`.
"""

from __future__ import annotations


def root_element(model: str, timestep: float, gravity: float, solver: str, iterations: int,
                 tolerance: float, integrator: str, impratio: float = 1.0):
    """An MJCF root with the project's options (elliptic cone, radians, the given solver and
    integrator) and look (headlight, grid floor texture, the link, head and wall materials, a fixed
    extent and an off-screen buffer up to 1920 × 1080) that every robot's model starts from."""
    from dm_control import mjcf

    root = mjcf.RootElement(model=model)
    root.compiler.angle = "radian"
    root.option.timestep = timestep
    root.option.gravity = [0.0, 0.0, -gravity if gravity else 0.0]
    root.option.cone = "elliptic"
    root.option.solver = solver
    root.option.iterations = iterations
    root.option.tolerance = tolerance
    root.option.integrator = integrator
    root.option.impratio = impratio
    root.visual.headlight.ambient = [0.4, 0.4, 0.4]
    root.visual.headlight.diffuse = [0.6, 0.6, 0.6]
    # the walls and floors are long: a fixed extent keeps the near clip plane close to the cameras
    root.statistic.extent = 2.0
    root.statistic.center = [0.0, 0.0, 0.0]
    root.visual.get_children("global").offwidth = 1920
    root.visual.get_children("global").offheight = 1080
    root.asset.add("texture", name="grid", type="2d", builtin="checker", rgb1=[0.2, 0.3, 0.4],
                   rgb2=[0.1, 0.2, 0.3], width=512, height=512, mark="edge", markrgb=[0.5, 0.6, 0.7])
    # no reflections and no shadows: they cost 4× the rendering time in software EGL (Mesa llvmpipe)
    root.asset.add("material", name="grid", texture="grid", texrepeat=[4, 4], texuniform=True,
                   reflectance=0.0)
    root.asset.add("material", name="link", rgba=[0.85, 0.55, 0.2, 1.0])
    root.asset.add("material", name="head", rgba=[0.85, 0.25, 0.2, 1.0])
    root.asset.add("material", name="wall", rgba=[0.55, 0.6, 0.65, 0.5])
    return root


def to_xml(root) -> str:
    """The MJCF text of a model (stable float formatting, for the files in ``models/``)."""
    return root.to_xml_string(precision=10)


def compile_model(root):
    """Compile an mjcf root to a ``mujoco.MjModel``."""
    import mujoco

    return mujoco.MjModel.from_xml_string(to_xml(root))


__all__ = ["compile_model", "root_element", "to_xml"]
