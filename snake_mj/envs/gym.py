"""A thin Gymnasium adapter over :mod:`snake_mj.envs` (the only import of ``gymnasium``, an optional
extra: ``pip install -e '.[gym]'``).

:class:`SnakeGymEnv` is a :class:`gymnasium.Env` on one benchmark task, with the dm_env
environment's observations, actions, steps and rewards unchanged:

- ``observation_space``: a :class:`gymnasium.spaces.Dict` of float64 ``Box`` es, one per named
  array of the dm_env observation spec (unbounded: angles and positions have no limit);
- ``action_space``: a float64 ``Box`` of the joint torques within the bounded action spec (N m;
  :class:`gymnasium.wrappers.RescaleAction` maps it to [-1, 1] for libraries that want that);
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
        render_mode: None (no rendering: ``snake-mj render`` draws run folders).

    Raises:
        ScenarioError: an unknown task or bad ``control_periods``.
        ValueError: a render mode.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, task_name: str = "planar-track-v2", engine: str = "mujoco", control_periods: int = 10,
                 duration_s: float | None = None, render_mode: str | None = None) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode={render_mode!r}: this environment does not render")
        self.task_name, self.engine = task_name, engine
        self._kwargs = {"control_periods": control_periods, "duration_s": duration_s}
        self._seed: int | None = None
        self._env = envs.load(task_name, engine, seed=None, **self._kwargs)
        obs_spec, act = self._env.observation_spec(), self._env.action_spec()
        self.observation_space = spaces.Dict({k: spaces.Box(-np.inf, np.inf, s.shape, np.float64)
                                              for k, s in obs_spec.items()})
        self.action_space = spaces.Box(np.broadcast_to(act.minimum, act.shape).astype(np.float64),
                                       np.broadcast_to(act.maximum, act.shape).astype(np.float64), act.shape,
                                       np.float64)
        self.render_mode = None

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
        """Hold ``action`` (N m, clipped to the bound) for one step; see the module docstring."""
        ts = self._env.step(np.asarray(action, dtype=np.float64))
        last = ts.last()
        terminated = bool(last and ts.discount == 0.0)
        truncated = bool(last and not terminated)
        return ts.observation, float(ts.reward or 0.0), terminated, truncated, {
            "t_s": self._env.time_s, "reward_terms": dict(self._env.reward_terms)}


def _register() -> None:
    for task in envs.TASKS:
        env_id = f"snake_mj/{task}"
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="snake_mj.envs.gym:SnakeGymEnv", kwargs={"task_name": task})


_register()

__all__ = ["SnakeGymEnv"]
