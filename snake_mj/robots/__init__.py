"""Robots other than the snake: the book's side examples, each a robot of its own.

Each robot is a model module (parameters with a unit table, the analytic model, its analytic
plant and its task; no MuJoCo import, so that controllers may use the nominal model) and a MuJoCo
module (the MJCF built in code, the MuJoCo plant, the pose writer for videos). They are
registered, like the snake kinds, in :data:`snake_mj.build.ROBOTS`.

- :mod:`snake_mj.robots.double_pendulum` / :mod:`snake_mj.robots.double_pendulum_mujoco`:
  the double pendulum of book §1.4.2 (virtual holonomic constraint, Fig. 1.3).
- :mod:`snake_mj.robots.wmr` / :mod:`snake_mj.robots.wmr_mujoco`: the differential-drive
  wheeled mobile robot of book §5.2 (flatness in error coordinates, Figs. 5.2-5.7).
"""
