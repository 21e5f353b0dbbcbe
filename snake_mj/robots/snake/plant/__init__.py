"""The snake's plants: the book's analytic models integrated by RK4
(:mod:`~snake_mj.robots.snake.plant.analytic`, planar and channel) and the MuJoCo snake
(:mod:`~snake_mj.robots.snake.plant.mujoco`, its chain in book coordinates;
:mod:`~snake_mj.robots.snake.plant.mujoco_planar` on flat ground and
:mod:`~snake_mj.robots.snake.plant.mujoco_channel` between walls), with their compiled helpers.

The contracts they implement are :mod:`snake_mj.plant`'s. This package imports none of its
modules (only the ``mujoco*`` modules import MuJoCo).
"""
