"""The Gymnasium adapter (snake_mj.envs.gym): Gymnasium's own checker, seeding, episode ends, the docs' example."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="gymnasium is not importable: install the extra, pip install -e '.[gym]'")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from snake_mj import envs  # noqa: E402
from snake_mj.envs.gym import SnakeGymEnv  # noqa: E402
from snake_mj.errors import SimulationDiverged  # noqa: E402

ADVISORY = ("symmetric and normalized space", "is probably too low", "is probably too high")
"""check_env's advice on torques in N m and unbounded angles/positions: the only warnings allowed."""


@pytest.mark.parametrize("task,engine", [("planar-uncertain-v2", "analytic"), ("planar-track-v2", "mujoco"),
                                         ("channel-v3", "analytic")])
def test_passes_gymnasiums_env_checker(task: str, engine: str) -> None:
    env = gym.make(f"snake_mj/{task}", engine=engine, duration_s=0.05).unwrapped  # a spec: determinism checked
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    other = [str(w.message) for w in caught if not any(a in str(w.message) for a in ADVISORY)]
    assert other == []
    spec = envs.load(task, engine).action_spec()
    assert isinstance(env.observation_space, gym.spaces.Dict)
    assert set(env.observation_space) == set(envs.load(task, engine).observation_spec())
    assert np.all(env.action_space.high == spec.maximum) and env.action_space.shape == spec.shape


def _episode(env: SnakeGymEnv, seed: int | None) -> tuple[list[np.ndarray], list[float]]:
    obs, info = env.reset(seed=seed)
    thetas, rewards, done = [obs["theta"]], [], False
    while not done:
        obs, r, terminated, truncated, info = env.step(np.full(env.action_space.shape, 0.05))
        thetas.append(obs["theta"])
        rewards.append(r)
        done = terminated or truncated
    return thetas, rewards


def test_same_seed_same_episode_the_dm_env_episode_of_that_seed() -> None:
    env = SnakeGymEnv("planar-uncertain-v2", "analytic", duration_s=0.1)
    a, b, c = _episode(env, 1), _episode(env, 1), _episode(env, 2)
    assert all(np.array_equal(x, y) for x, y in zip(a[0], b[0], strict=True)) and a[1] == b[1]
    assert not np.array_equal(a[0][0], c[0][0])  # another seed, other initial offsets
    dm = envs.load("planar-uncertain-v2", "analytic", seed=1, duration_s=0.1)  # reset(seed=1) is dm_env seed 1
    ts = dm.reset()
    assert np.array_equal(ts.observation["theta"], a[0][0])
    rewards = []
    while not ts.last():
        ts = dm.step(np.full(9, 0.05))
        rewards.append(ts.reward)
    assert rewards == a[1] and len(rewards) == 10 and all(0.0 <= r <= 1.0 for r in rewards)
    env.reset(seed=7)  # unseeded resets after a seeded one: a reproducible sequence of episodes
    after_7 = [_episode(env, None)[0][0] for _ in range(2)]
    env.reset(seed=7)
    again = [_episode(env, None)[0][0] for _ in range(2)]
    assert all(np.array_equal(x, y) for x, y in zip(after_7, again, strict=True)) and not np.array_equal(*after_7)


def test_truncated_on_time_out_terminated_on_divergence(monkeypatch) -> None:
    env = SnakeGymEnv("planar-track-v2", "analytic", duration_s=0.02)
    env.reset(seed=0)
    assert env.step(np.zeros(9))[2:4] == (False, False)
    obs, r, terminated, truncated, info = env.step(np.zeros(9))
    assert (terminated, truncated) == (False, True) and info["t_s"] == pytest.approx(0.02)
    env.reset(seed=0)

    def boom(tau):
        raise SimulationDiverged(0.0, "test", 1.0)

    monkeypatch.setattr(env.dm_env._plant, "step", boom)
    obs, r, terminated, truncated, info = env.step(np.zeros(9))
    assert (terminated, truncated) == (True, False) and obs in env.observation_space
    with pytest.raises(ValueError, match="render_mode"):
        SnakeGymEnv(render_mode="human")


def test_docs_gymnasium_example_runs(monkeypatch, capsys) -> None:
    """The docs' Gymnasium example (docs/environments.md), as printed (its episode shortened to 0.3 s)."""
    text = (Path(__file__).resolve().parent.parent / "docs" / "environments.md").read_text()
    section = text[text.index("## Gymnasium"):]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    code = next(b for b in blocks if "gymnasium" in b)
    real = envs.load
    monkeypatch.setattr(envs, "load", lambda *a, **k: real(*a, **{**k, "duration_s": 0.3}))
    exec(compile(code, "docs/environments.md", "exec"), {})
    ret = float(capsys.readouterr().out.split()[-1])
    assert 0.0 <= ret <= 30.0  # 30 steps of 10 ms, each reward in [0, 1] (a random policy: about 0)
