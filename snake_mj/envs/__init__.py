"""A ``dm_env`` environment on the benchmark tasks, for learning agents.

``snake_mj.envs.load(task_name, engine="mujoco", seed=None, **kwargs)`` returns a
:class:`dm_env.Environment` on one of :data:`TASKS` (the benchmark tasks of
:mod:`snake_mj.experiments.leaderboard`, with their friction schedules and perturbations):

- **observation**: a dict of float64 arrays (:mod:`snake_mj.observation`, the same a learned
  policy sees in the control loop): ``theta`` (n, rad), ``theta_dot`` (n, rad/s), ``p`` (2, m),
  ``p_dot`` (2, m/s) as measured (with the task's measurement noise), ``head_angle_error`` (1,
  rad: θ_n − θ_ref), ``vt_error`` (1, m/s: v_t − v_ref), both from the measurement;
- **action**: the n − 1 joint torques (N m), bounded by the robot's actuator limit (7 N m on flat
  ground; the channel robot has none, so the stated bound :data:`CHANNEL_TORQUE_BOUND` applies);
- **one step** = ``control_periods`` control periods (default 10, i.e. 10 ms) with the action held;
- **reward** per step: the task's score on the step (:func:`snake_mj.experiments.score.step_reward`),
  its terms in :attr:`SnakeEnv.reward_terms` (the Gymnasium wrapper's ``info["reward_terms"]``).
  On the version-2 tasks (planar-track-v2, planar-uncertain-v2, channel-v3)::

      reward = P · H − c · mean ‖τ‖                0 on a step that ends with a link outside the channel
      P = max(0, 1 − |s − 1|),  s = Δp·e_ref / (Δt · v_ref)   the CM's progress along θ_ref over the step
      H = exp(−|θ̃_n| / head_scale)                           the heading error at the step's end
      mean ‖τ‖ over the step's control periods; c, head_scale: the task's [score] table

  so an episode's mean reward is the score's formula on per-step values (its P is the mean of the
  steps' P: a law whose progress swings within the gait earns a little less than its settled
  mean), without the run's clip at 0 (a step that costs more effort than it earns progress is
  negative: the signal that a flailing start needs), a snake that stands still earns 0 whatever
  its heading, and effort has the task's price
  (see docs/benchmark.md, "The reward per task", for each task's numbers). The retired tasks keep
  their version-1 form (0.4 heading + 0.4 speed + 0.2 effort, on v_t);
- **episode end**: the task's duration (a truncation, discount 1) or a divergence of the
  simulation (a termination, discount 0).

The same seed gives the same episode (friction draws, noise, initial offsets). The environment
owns its plant and task, built by :mod:`snake_mj.build` from the task's scenario; it has no
controller (the agent is the controller).
"""

from __future__ import annotations

import math
from typing import Any

import dm_env
import numpy as np
from dm_env import specs

from snake_mj import observation
from snake_mj.errors import ScenarioError, SimulationDiverged
from snake_mj.protocol import Measurement

CHANNEL_TORQUE_BOUND = 50.0
"""Action bound (N m) for robots without an actuator limit (the channel robot; C8 uses about 15 N m)."""


def _task_names() -> list[str]:
    from snake_mj.experiments.tasks import task_names

    return task_names()


TASKS: tuple[str, ...] = tuple(_task_names())
"""The task names an environment can be loaded on."""


class SnakeEnv(dm_env.Environment):
    """One benchmark task as a ``dm_env.Environment`` (see the module docstring)."""

    def __init__(self, task_name: str, engine: str = "mujoco", seed: int | None = None, control_periods: int = 10,
                 duration_s: float | None = None) -> None:
        from snake_mj import build
        from snake_mj.experiments.tasks import load_task
        from snake_mj.scenarios import load

        if control_periods < 1:
            raise ScenarioError("control_periods", f"{control_periods}: at least one control period per step")
        self.bench = load_task(task_name)
        overrides = list(self.bench.overrides) + ([f"seed={int(seed)}"] if seed is not None else [])
        if duration_s is not None:
            overrides.append(f"duration_s={float(duration_s)!r}")
        self.scenario = load(self.bench.base, overrides)
        self.engine = engine
        self._plant = build.make_plant(self.scenario, engine)
        self._task = build.make_task(self.scenario)
        self._perturb = build.make_perturbation(self.scenario)
        self.control_periods = control_periods
        self.dt = self.scenario["control_dt_s"]
        self.steps_per_episode = int(round(self.scenario["duration_s"] / (self.dt * control_periods)))
        n = self._plant.n
        lim = self._plant.torque_limit
        self.bound = lim if math.isfinite(lim) else CHANNEL_TORQUE_BOUND
        self._obs_spec = {
            "theta": specs.Array((n,), np.float64, "theta"), "theta_dot": specs.Array((n,), np.float64, "theta_dot"),
            "p": specs.Array((2,), np.float64, "p"), "p_dot": specs.Array((2,), np.float64, "p_dot"),
            "head_angle_error": specs.Array((1,), np.float64, "head_angle_error"),
            "vt_error": specs.Array((1,), np.float64, "vt_error")}
        self._act_spec = specs.BoundedArray((n - 1,), np.float64, -self.bound, self.bound, "tau")
        self._needs_reset = True
        self.reward_terms: dict[str, float] = {}
        """The last step's reward terms (P, H, the effort cost, ``speed_along_mps``, ``torque_norm_nm``)."""

    # ----------------------------------------------------------------- dm_env API
    def reset(self) -> dm_env.TimeStep:
        self._plant.reset(self._task.initial_state())
        if self._perturb is not None:
            self._perturb.reset()
        self._k, self._t = 0, 0.0
        self._tau_applied = np.zeros(self._plant.n - 1)
        self._p = np.array(self._plant.observe().p)
        self.reward_terms = {}
        self._needs_reset = False
        return dm_env.restart(self._observe())

    def step(self, action: np.ndarray) -> dm_env.TimeStep:
        if self._needs_reset:
            return self.reset()
        tau = np.clip(np.asarray(action, dtype=np.float64), -self.bound, self.bound)
        torque = 0.0
        try:
            for _ in range(self.control_periods):
                self._task.before_step(self._plant, self._t)
                sent = tau if self._perturb is None else self._perturb.actuate(tau)
                self._tau_applied = self._plant.step(sent)
                torque += float(np.linalg.norm(self._tau_applied)) / self.control_periods
                self._t += self.dt
        except SimulationDiverged:
            self._needs_reset = True
            self.reward_terms = {}
            obs = {k: np.zeros(s.shape) for k, s in self._obs_spec.items()}
            return dm_env.termination(0.0, obs)
        self._k += 1
        obs = self._observe()
        reward = self._reward(torque)
        if self._k >= self.steps_per_episode:
            self._needs_reset = True
            return dm_env.truncation(reward, obs)
        return dm_env.transition(reward, obs)

    @property
    def time_s(self) -> float:
        """Simulated time of the current episode (s)."""
        return self._t

    def observation_spec(self) -> dict[str, specs.Array]:
        return dict(self._obs_spec)

    def action_spec(self) -> specs.BoundedArray:
        return self._act_spec

    # ----------------------------------------------------------------- internals
    def _observe(self) -> dict[str, np.ndarray]:
        s = self._plant.observe()
        ref = self._task.reference(self._t)
        meas = Measurement(self._t, s.theta, s.theta_dot, s.p, s.p_dot, self._tau_applied, ref)
        if self._perturb is not None:
            meas = self._perturb.observe(meas)
        return observation.observe(meas)  # the errors too from the measurement: what a controller knows

    def state(self) -> Any:
        """The plant's true state now (a :class:`snake_mj.state.BookState`; for rendering, not for agents)."""
        return self._plant.observe()

    def _reward(self, torque: float) -> float:
        """The step's reward (module docstring); its terms kept in :attr:`reward_terms`."""
        from snake_mj.experiments.score import step_reward

        state = self._plant.observe()  # the reward judges the true state, as the board's score does
        ref = self._task.reference(self._t)
        err = self._task.errors(state, ref)
        e = np.array([math.cos(ref.heading), math.sin(ref.heading)])
        along = float((np.asarray(state.p) - self._p) @ e) / (self.dt * self.control_periods)
        self._p = np.array(state.p)
        if self.bench.scales.get("version", 1) == 1:  # the retired form: on v_t
            along = err["vt"]
        reward, terms = step_reward(self.bench.scales, ref.speed, err["head_angle_error"], along, torque)
        if not self._task.inside(state):
            reward, terms = 0.0, {**terms, "inside": 0.0}
        self.reward_terms = {**terms, "speed_along_mps": along, "torque_norm_nm": torque}
        return float(reward)


def load(task_name: str, engine: str = "mujoco", seed: int | None = None, **kwargs: Any) -> SnakeEnv:
    """The environment of one benchmark task (``kwargs``: ``control_periods``, ``duration_s``); a
    retired task (:data:`snake_mj.experiments.tasks.RETIRED`) loads too, with its own reward."""
    from snake_mj.experiments.tasks import task_names

    if task_name not in TASKS and task_name not in task_names(include_retired=True):
        raise ScenarioError("task_name", f"{task_name!r}: not a task (tasks: {list(TASKS)})")
    return SnakeEnv(task_name, engine, seed, **kwargs)


__all__ = ["CHANNEL_TORQUE_BOUND", "SnakeEnv", "TASKS", "load"]
