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

ADVISORY = ("is probably too low", "is probably too high")
"""check_env's advice on the unbounded angles, position and heading error (no bound to give): the
only warnings allowed. The action space is normalized, so its advice on that has gone."""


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
    assert np.all(env.action_space.high == 1.0) and np.all(env.action_space.low == -1.0)
    assert env.action_space.shape == spec.shape and env.action_space.dtype == np.float32
    assert np.all(env.observation_space["theta_dot"].high == 1e3)
    assert np.isinf(env.observation_space["theta"].high).all()
    # the warnings left name only the unbounded keys
    lows = [str(w.message) for w in caught if "too low" in str(w.message)]
    assert len(lows) <= 3


def test_an_action_of_one_is_the_torque_bound() -> None:
    """The normalized action × the bound is the torque the dm_env environment applies (7 N m)."""
    env = SnakeGymEnv("planar-track-v2", "analytic", duration_s=0.02)
    env.reset(seed=0)
    env.step(np.full(9, 0.5, dtype=np.float32))
    assert np.allclose(env.dm_env._tau_applied, 3.5)
    env.step(np.full(9, 3.0, dtype=np.float32))  # clipped to 1: the bound
    assert np.allclose(env.dm_env._tau_applied, 7.0)


def test_rgb_array_renders_the_current_state_off_screen() -> None:
    """render_mode="rgb_array": an RGB frame of the state through EGL, a new one after a step."""
    from snake_mj.outputs.render import check_backend

    try:
        check_backend()
    except Exception as e:  # no EGL on this machine: the rendering tests name the packages
        pytest.skip(str(e))
    env = gym.make("snake_mj/planar-track-v2", engine="analytic", duration_s=0.5, render_mode="rgb_array")
    env.reset(seed=0)
    a = env.render()
    for _ in range(20):
        env.step(np.ones(9, dtype=np.float32))
    b = env.render()
    env.close()
    assert a.shape == (360, 480, 3) and a.dtype == np.uint8 and b.shape == a.shape
    assert np.any(a != b) and a.std() > 0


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
        ts = dm.step(np.full(9, 0.05 * 7.0))  # the Gymnasium action 0.05 is 5 % of the 7 N m bound
        rewards.append(ts.reward)
    assert rewards == a[1] and len(rewards) == 10 and all(-0.03 * 7 * 3 <= r <= 1.0 for r in rewards)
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
    assert -30 * 0.02 * 7 * 3 <= ret <= 30.0  # 30 steps, each at most 1, at least minus the largest torque's price
