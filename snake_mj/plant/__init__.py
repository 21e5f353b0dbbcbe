"""The plants: what the control loop drives, one class per robot and engine.

- :mod:`snake_mj.plant.base`: the interface every plant implements (:class:`Plant`,
  :class:`Health`) and the ground-friction mixin (:class:`GroundFrictionPlant`);
- :mod:`snake_mj.plant.analytic`: the book's analytic models integrated by RK4, planar and channel;
- :mod:`snake_mj.plant.mujoco`: the MuJoCo base (:class:`~snake_mj.plant.mujoco.MujocoPlant`,
  also the side examples') and the MuJoCo snake; :mod:`snake_mj.plant.mujoco_planar` and
  :mod:`snake_mj.plant.mujoco_channel` the snake on flat ground and in the channel.

A robot kind's spec (:attr:`snake_mj.robots.spec.RobotSpec.plants`, through
:func:`snake_mj.build.make_plant`) builds the plant of a scenario. Importing this package
loads neither MuJoCo nor the analytic models; only the ``mujoco*`` modules import MuJoCo.
"""

from snake_mj.plant.base import GroundFrictionPlant, Health, Plant

__all__ = ["GroundFrictionPlant", "Health", "Plant"]
