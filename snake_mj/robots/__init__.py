"""The robot kinds, each declaring itself in a :class:`snake_mj.robots.spec.RobotSpec`.

:mod:`snake_mj.robots.spec` holds the spec type and the registry :mod:`snake_mj.build` looks
robot kinds up in. :mod:`snake_mj.robots.snake` is the book's snake (``"planar"`` and
``"channel"``: its tasks, plants, MJCF builder, wall fit and scenario checks; its analytic model is
the book's library :mod:`snake_mj.analytic`). The side examples are a package each, with one module per role:
``model`` (parameters with a unit table, the analytic model, the references: all a controller may
import), ``plant`` (the analytic plant), ``task`` (initial state, errors, metrics), ``mujoco``
(the MJCF built in code, the MuJoCo plant, the pose writer for videos) and ``spec`` (scenario keys
→ parameters, and the robot's spec). Only ``mujoco`` imports MuJoCo, and no robot imports
:mod:`controllers` (a spec's context builder returns a :class:`snake_mj.protocol.ControlContext`;
:mod:`snake_mj.build` puts robot and controller together). This package imports none of them, so
that importing a robot's model loads no spec, plant or MuJoCo.

- :mod:`snake_mj.robots.double_pendulum`: the double pendulum of book §1.4.2 (virtual
  holonomic constraint, Fig. 1.3).
- :mod:`snake_mj.robots.wmr`: the differential-drive wheeled mobile robot of book §5.2
  (flatness in error coordinates, Figs. 5.2-5.7).
"""
