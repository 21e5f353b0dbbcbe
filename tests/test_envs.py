"""The dm_env environment on the benchmark tasks (dm_env's own interface checks, and ours)."""

from __future__ import annotations

import dm_env
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

from snake_mj import envs
from snake_mj.errors import ScenarioError, SimulationDiverged


class _Base(test_utils.EnvironmentTestMixin):
    engine = "analytic"
    task = "planar-uncertain-v1"

    def make_object_under_test(self):
        return envs.load(self.task, self.engine, seed=3, duration_s=0.05)  # 5 steps: the episode ends

    def make_action_sequence(self):
        spec = self.environment.action_spec()
        rng = np.random.default_rng(0)
        for _ in range(12):
            yield rng.uniform(spec.minimum, spec.maximum, spec.shape) * 0.1


class AnalyticEnvTest(_Base, absltest.TestCase):
    pass


class MujocoEnvTest(_Base, absltest.TestCase):
    engine = "mujoco"


class ChannelEnvTest(_Base, absltest.TestCase):
    task = "channel-v2"


def _episode(seed: int) -> list[float]:
    env = envs.load("planar-uncertain-v1", "analytic", seed=seed, duration_s=0.1)
    ts = env.reset()
    out = [float(ts.observation["theta"][0])]
    while not ts.last():
        ts = env.step(np.full(env.action_spec().shape, 0.05))
        out.append(ts.reward)
    return out


def test_same_seed_same_episode_and_rewards_in_range() -> None:
    a, b, c = _episode(1), _episode(1), _episode(2)
    assert a == b and a != c
    assert all(0.0 <= r <= 1.0 for r in a[1:]) and len(a) == 11  # 0.1 s / 10 ms


def test_time_out_is_a_truncation_and_divergence_a_termination(monkeypatch) -> None:
    env = envs.load("planar-track-v1", "analytic", seed=0, duration_s=0.02)
    env.reset()
    env.step(np.zeros(9))
    ts = env.step(np.zeros(9))
    assert ts.last() and ts.discount == 1.0
    env.reset()

    def boom(tau):
        raise SimulationDiverged(0.0, "test", 1.0)

    monkeypatch.setattr(env._plant, "step", boom)
    ts = env.step(np.zeros(9))
    assert ts.step_type == dm_env.StepType.LAST and ts.discount == 0.0


def test_specs_and_bad_task() -> None:
    env = envs.load("channel-v2", "analytic")
    assert float(env.action_spec().maximum) == envs.CHANNEL_TORQUE_BOUND  # the channel robot has no limit
    assert float(envs.load("planar-track-v1", "analytic").action_spec().maximum) == 7.0
    assert set(env.observation_spec()) == {"theta", "theta_dot", "p", "p_dot", "head_angle_error", "vt_error"}
    with pytest.raises(ScenarioError, match="task_name"):
        envs.load("nope-v1")
    assert set(envs.TASKS) == {"planar-track-v1", "planar-uncertain-v1", "channel-v2"}


def test_docs_random_policy_runs(monkeypatch, capsys) -> None:
    """The docs' random-policy loop (docs/environments.md), as printed (its episode shortened to 0.5 s)."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parent.parent / "docs" / "environments.md").read_text()
    section = text[text.index("## A dm_env environment for learning agents"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    real = envs.load
    monkeypatch.setattr(envs, "load", lambda *a, **k: real(*a, **{**k, "duration_s": 0.5}))
    exec(compile(code, "docs/environments.md", "exec"), {})
    ret = float(capsys.readouterr().out.split()[-1])
    assert 0.0 < ret <= 50.0  # 50 steps of 10 ms, each reward in [0, 1]
