"""Robots other than the snake: the book's side examples, each a robot of its own.

Each robot is a package with one module per role: ``model`` (parameters with a unit table, the
analytic model, the references: all a controller may import), ``plant`` (the analytic plant),
``task`` (initial state, errors, metrics) and ``mujoco`` (the MJCF built in code, the MuJoCo
plant, the pose writer for videos). Only ``mujoco`` imports MuJoCo; none imports
:mod:`controllers`. They are registered, like the snake kinds, in :mod:`snake_mj.build`
(``TASK_BUILDERS``, ``PLANT_BUILDERS``, ``MODEL_BUILDERS``).

- :mod:`snake_mj.robots.double_pendulum`: the double pendulum of book §1.4.2 (virtual
  holonomic constraint, Fig. 1.3).
- :mod:`snake_mj.robots.wmr`: the differential-drive wheeled mobile robot of book §5.2
  (flatness in error coordinates, Figs. 5.2-5.7).
"""
