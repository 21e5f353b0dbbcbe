"""The plants' contracts: what the control loop drives, and what every robot's plants share.

- :mod:`snake_mj.plant.base`: the interface every plant implements (:class:`Plant`,
  :class:`Health`) and the ground-friction mixin (:class:`GroundFrictionPlant`);
- :mod:`snake_mj.plant.mujoco`: the robot-independent MuJoCo base
  (:class:`~snake_mj.plant.mujoco.MujocoPlant`: the compiled model, a whole number of physics
  steps per control period, the divergence check, warnings and contact normals).

The robots' own plants live with the robots: the snake's in :mod:`snake_mj.robots.snake.plant`,
the side examples' in their packages. A robot kind's spec (:attr:`snake_mj.robots.spec.RobotSpec.plants`)
builds the plant of a scenario. Importing this package loads neither MuJoCo nor the analytic models.
"""

from snake_mj.plant.base import GroundFrictionPlant, Health, Plant

__all__ = ["GroundFrictionPlant", "Health", "Plant"]
