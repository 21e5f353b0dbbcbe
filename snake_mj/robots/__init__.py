"""The robot kinds, each declaring itself in a :class:`snake_mj.robots.spec.RobotSpec`.

:mod:`snake_mj.robots.spec` holds the spec type and the registry :mod:`snake_mj.build` looks
robot kinds up in. :mod:`snake_mj.robots.snake` declares the book's snake (``"planar"`` and
``"channel"``; its models, plants and tasks are :mod:`snake_mj.analytic`, :mod:`snake_mj.plant`
and :mod:`snake_mj.task`). The side examples are a package each, with one module per role:
``model`` (parameters with a unit table, the analytic model, the references: all a controller may
import), ``plant`` (the analytic plant), ``task`` (initial state, errors, metrics), ``mujoco``
(the MJCF built in code, the MuJoCo plant, the pose writer for videos) and ``spec`` (scenario keys
→ parameters, and the robot's spec). Only ``mujoco`` imports MuJoCo; none imports
:mod:`controllers` at import time (a spec's context builder does, when called). This package
imports none of them, so that importing a robot's model loads no spec, plant or MuJoCo.

- :mod:`snake_mj.robots.double_pendulum`: the double pendulum of book §1.4.2 (virtual
  holonomic constraint, Fig. 1.3).
- :mod:`snake_mj.robots.wmr`: the differential-drive wheeled mobile robot of book §5.2
  (flatness in error coordinates, Figs. 5.2-5.7).
"""
