"""A thin Gymnasium adapter over :mod:`snake_mj.envs` (the only import of ``gymnasium``, an optional
extra: ``pip install -e '.[gym]'``).

:class:`SnakeGymEnv` is a :class:`gymnasium.Env` on one benchmark task, with the dm_env
environment's observations, actions, steps and rewards unchanged:

- ``observation_space``: a :class:`gymnasium.spaces.Dict` of float64 ``Box`` es, one per named
  array of the dm_env observation spec, bounded where the simulation bounds them (θ̇ within
  ±:data:`snake_mj.plant.base.MAX_RATE` and ṗ within ±:data:`~snake_mj.plant.base.MAX_SPEED`, past
  which a run diverges and the episode terminates; v_t − v_ref within √2 MAX_SPEED + v_ref):
  the angles, the position and the heading error have no limit (Gymnasium's checker warns about
  those three: there is no bound to give);
- ``action_space``: ``Box(-1, 1)`` in float32, the joint torques as a fraction of the actuator
  bound (7 N m on flat ground, :data:`snake_mj.envs.CHANNEL_TORQUE_BOUND` in the channel; the
  dm_env environment takes N m): Stable-Baselines3's and Gymnasium's recommended form;
- ``render_mode="rgb_array"``: :meth:`render` draws the current state through the project's EGL
  renderer (:class:`snake_mj.outputs.render.SceneRenderer`, as ``snake-mj render`` draws runs),
  so that Gymnasium's ``RecordVideo`` works;
- ``reset(seed=s)`` gives the episode of ``snake_mj.envs.load(task, engine, seed=s)`` (the friction
  draws, noise and initial offsets of scenario seed ``s``): same seed, same episode. ``reset()``
  without a seed draws the next episode's seed from ``self.np_random`` (seeded by the last seeded
  reset, else by entropy);
- ``step`` returns ``terminated=True`` on a divergence of the simulation (dm_env discount 0) and
  ``truncated=True`` at the task's duration (dm_env discount 1); ``info`` holds the simulated time
  ``t_s`` and the reward's terms ``reward_terms`` (:attr:`snake_mj.envs.SnakeEnv.reward_terms`).

Importing this module registers ``snake_mj/<task>`` for every task of :data:`snake_mj.envs.TASKS`
(``gymnasium.make("snake_mj/planar-track-v2", engine="analytic")``).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from snake_mj import envs


class SnakeGymEnv(gym.Env):
    """One benchmark task as a ``gymnasium.Env`` (see the module docstring).

    Args:
        task_name: a task of :data:`snake_mj.envs.TASKS`.
        engine: ``"mujoco"`` or ``"analytic"``.
        control_periods: control periods per step, the action held (default 10: 10 ms).
        duration_s: episode length in simulated seconds (default: the task's).
        render_mode: None, or ``"rgb_array"`` (EGL, off-screen).
        render_size: (width, height) of a rendered frame in pixels.

    Raises:
        ScenarioError: an unknown task or bad ``control_periods``.
        ValueError: a render mode other than ``"rgb_array"``.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, task_name: str = "planar-track-v2", engine: str = "mujoco", control_periods: int = 10,
                 duration_s: float | None = None, render_mode: str | None = None,
                 render_size: tuple[int, int] = (480, 360)) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode={render_mode!r}: the modes are {self.metadata['render_modes']}")
        self.render_size = render_size
        self._renderer: Any = None
        self.task_name, self.engine = task_name, engine
        self._kwargs = {"control_periods": control_periods, "duration_s": duration_s}
        self._seed: int | None = None
        self._env = envs.load(task_name, engine, seed=None, **self._kwargs)
        obs_spec, act = self._env.observation_spec(), self._env.action_spec()
        from snake_mj.plant.base import MAX_RATE, MAX_SPEED

        v_ref = float(self._env.scenario["reference"]["speed_mps"])
        bound = {"theta_dot": MAX_RATE, "p_dot": MAX_SPEED, "vt_error": 2**0.5 * MAX_SPEED + v_ref}
        self.observation_space = spaces.Dict({k: spaces.Box(-bound.get(k, np.inf), bound.get(k, np.inf), s.shape,
                                                            np.float64) for k, s in obs_spec.items()})
        self._bound = np.broadcast_to(act.maximum, act.shape).astype(np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, act.shape, np.float32)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": 1.0 / (self._env.dt * control_periods)}

    @property
    def dm_env(self) -> envs.SnakeEnv:
        """The dm_env environment of the current episode."""
        return self._env

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode: scenario seed ``seed``, or one drawn from ``np_random`` (see the module docstring)."""
        super().reset(seed=seed)
        episode_seed = int(seed) if seed is not None else int(self.np_random.integers(2**31 - 1))
        if episode_seed != self._seed:
            self._env = envs.load(self.task_name, self.engine, seed=episode_seed, **self._kwargs)
            self._seed = episode_seed
        ts = self._env.reset()
        return ts.observation, {"t_s": 0.0, "seed": episode_seed}

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Hold ``action`` (in [−1, 1], a fraction of the torque bound; clipped) for one step; see the
        module docstring."""
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        ts = self._env.step(a * self._bound)
        last = ts.last()
        terminated = bool(last and ts.discount == 0.0)
        truncated = bool(last and not terminated)
        return ts.observation, float(ts.reward or 0.0), terminated, truncated, {
            "t_s": self._env.time_s, "reward_terms": dict(self._env.reward_terms)}


    def render(self) -> np.ndarray | None:
        """The current state as an RGB frame (``render_mode="rgb_array"``), else None."""
        if self.render_mode != "rgb_array":
            return None
        from snake_mj.outputs.render import SceneRenderer

        if self._renderer is None:
            self._renderer = SceneRenderer(self._env.scenario, self.render_size)
        return self._renderer.frame([self._env.state()], f"t = {self._env.time_s:.2f} s")

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _register() -> None:
    for task in envs.TASKS:
        env_id = f"snake_mj/{task}"
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="snake_mj.envs.gym:SnakeGymEnv", kwargs={"task_name": task})


_register()

__all__ = ["SnakeGymEnv"]
