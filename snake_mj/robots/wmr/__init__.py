"""The differential-drive wheeled mobile robot of book §5.2 (flatness in error coordinates,
Figs. 5.2-5.7), one module per role:

- :mod:`snake_mj.robots.wmr.model`: what a controller may know: parameters with their unit
  table, kinematics (book eq. 5.3), the wheels' input saturation, the reference trajectories and
  the posture error (eq. 5.6); :mod:`controllers.wmr` imports only this module.
- :mod:`snake_mj.robots.wmr.plant`: the analytic plant (eq. 5.3 stepped exactly).
- :mod:`snake_mj.robots.wmr.task`: the tracking task, its errors and metrics.
- :mod:`snake_mj.robots.wmr.mujoco`: the MJCF built in code, the MuJoCo plant, the pose writer.
- :mod:`snake_mj.robots.wmr.spec`: the scenario keys → parameters, and the robot kind's spec.

This package imports none of them, so that importing the model loads no plant and no MuJoCo.
"""
