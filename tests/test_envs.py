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
    task = "planar-uncertain-v2"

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
    task = "channel-v3"


def _episode(seed: int) -> list[float]:
    env = envs.load("planar-uncertain-v2", "analytic", seed=seed, duration_s=0.1)
    ts = env.reset()
    out = [float(ts.observation["theta"][0])]
    while not ts.last():
        ts = env.step(np.full(env.action_spec().shape, 0.05))
        out.append(ts.reward)
    return out


def test_same_seed_same_episode_and_rewards_in_range() -> None:
    a, b, c = _episode(1), _episode(1), _episode(2)
    assert a == b and a != c
    worst = 0.03 * 7.0 * 3.0  # planar-uncertain-v2's price × the largest torque norm
    assert all(-worst <= r <= 1.0 for r in a[1:]) and len(a) == 11  # 0.1 s / 10 ms


def test_time_out_is_a_truncation_and_divergence_a_termination(monkeypatch) -> None:
    env = envs.load("planar-track-v2", "analytic", seed=0, duration_s=0.02)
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
    env = envs.load("channel-v3", "analytic")
    assert float(env.action_spec().maximum) == envs.CHANNEL_TORQUE_BOUND  # the channel robot has no limit
    assert float(envs.load("planar-track-v2", "analytic").action_spec().maximum) == 7.0
    assert set(env.observation_spec()) == {"theta", "theta_dot", "p", "p_dot", "head_angle_error", "vt_error"}
    with pytest.raises(ScenarioError, match="task_name"):
        envs.load("nope-v1")
    assert set(envs.TASKS) == {"planar-track-v2", "planar-uncertain-v2", "channel-v3"}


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
    # 50 steps of 10 ms, each reward at most 1 and at least minus the price of the largest torque (0.02 per N m
    # × 7 N m × √9 joints): a random policy hardly moves and pays for its torque
    assert -50 * 0.02 * 7 * 3 <= ret <= 50.0


def _mean_reward(policy, duration_s: float = 12.0) -> tuple[float, dict]:
    """Mean reward over the second half of an episode of planar-track-v2 (analytic, seed 0, one
    control period a step) under ``policy(env, observation) -> torque``, and the last terms."""
    env = envs.load("planar-track-v2", "analytic", seed=0, control_periods=1, duration_s=duration_s)
    ts, rewards = env.reset(), []
    while not ts.last():
        ts = env.step(policy(env, ts.observation))
        rewards.append(ts.reward)
    half = rewards[len(rewards) // 2:]
    return sum(half) / len(half), env.reward_terms


def test_standing_still_earns_less_per_step_than_the_books_c1() -> None:
    """Measured, not assumed: zero torque (the snake stays where it is, heading as drawn) against
    the book's C1 driving the environment step by step (its own law on the measurements, as the
    control loop runs it). Standing still earns about 0 (no progress along θ_ref: P = 0 whatever
    the heading), C1 its progress times its heading term."""
    from conftest import loop_measurement

    from snake_mj import build

    still, still_terms = _mean_reward(lambda env, obs: np.zeros(env.action_spec().shape))
    env0 = envs.load("planar-track-v2", "analytic", seed=0)
    c1 = build.make_controller(env0.scenario)
    c1.reset()

    def book_c1(env, obs):
        ref = env._task.reference(env.time_s)
        meas = loop_measurement(env.time_s, obs["theta"], obs["theta_dot"], obs["p"], obs["p_dot"], env._tau_applied,
                                ref)
        return np.asarray(c1.step(meas).tau)

    moving, moving_terms = _mean_reward(book_c1)
    assert still < 1e-3 and still_terms["progress"] < 0.05
    assert moving > 0.05 > still, (moving, still)
    assert set(moving_terms) >= {"progress", "heading", "effort", "speed_along_mps", "torque_norm_nm"}


def test_a_retired_task_keeps_its_own_reward() -> None:
    """planar-track-v1 still loads, with its version-1 reward: 0.2 + 0.4 exp(−|θ̃_n| / 0.05 rad) a
    step for standing still (0.6 with the heading held: what it paid, the reason it was retired)."""
    env = envs.load("planar-track-v1", "analytic", seed=0, duration_s=0.02)
    env.reset()
    ts = env.step(np.zeros(9))
    t = env.reward_terms
    assert t["effort"] == 1.0 and t["progress"] < 0.01
    assert ts.reward == pytest.approx(0.4 * t["tracking"] + 0.4 * t["progress"] + 0.2)
    assert t["tracking"] == pytest.approx(np.exp(-abs(ts.observation["head_angle_error"][0]) / 0.05))


def test_the_docs_reward_table_states_each_tasks_numbers() -> None:
    """docs/environments.md's reward table gives, per released task, its v_ref, head_scale and price
    as the task file and its scenario have them (a drift test)."""
    from pathlib import Path

    from snake_mj.experiments.tasks import load_task
    from snake_mj.scenarios import load

    text = (Path(__file__).resolve().parent.parent / "docs" / "environments.md").read_text()
    rows = {ln.split("|")[1].strip().strip("`"): [c.strip() for c in ln.split("|")[2:6]]
            for ln in text[text.index("## The reward per task"):].splitlines() if ln.startswith("| `")}
    assert set(rows) == set(envs.TASKS)
    for name, (v_ref, _, head, price) in rows.items():
        task = load_task(name)
        sc = load(task.base, list(task.overrides))
        assert float(v_ref) == sc["reference"]["speed_mps"], name
        assert float(head) == task.scales["head_scale_rad"] and float(price) == task.scales["torque_price_per_nm"], name
