"""The double pendulum of book §1.4.2 (a virtual holonomic constraint, Fig. 1.3), one module per
role:

- :mod:`snake_mj.robots.double_pendulum.model`: what a controller may know: parameters with
  their unit table, the dynamics of book eq. 1.22 (with the sign convention derived there) and
  the constraint θ1 = A sin 2θ2 (eq. 1.23); :mod:`controllers.double_pendulum` imports only
  this module.
- :mod:`snake_mj.robots.double_pendulum.plant`: the analytic plant (RK4, torque held).
- :mod:`snake_mj.robots.double_pendulum.task`: the VHC task, its errors and metrics.
- :mod:`snake_mj.robots.double_pendulum.mujoco`: the MJCF built in code, the MuJoCo plant, the
  pose writer.
- :mod:`snake_mj.robots.double_pendulum.spec`: the scenario keys → parameters, and the robot
  kind's spec.

This package imports none of them, so that importing the model loads no plant and no MuJoCo.
"""
