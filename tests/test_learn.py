"""Learned baselines (snake_mj/learn, controllers/policy.py, snake_mj/policy.py): a policy file runs in
the control loop with numpy alone, matches the library's own action, bad input names its flag or
file, a training resumes from its checkpoint, and a short training lifts the reward above a random
policy's. The tests that train need the ``rl`` extra (Stable-Baselines3, PyTorch) and skip without it."""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest

from snake_mj import observation
from snake_mj.cli import main
from snake_mj.errors import ScenarioError
from snake_mj.policy import Policy, load

# found, not imported: importing them took 2.2 s of every test worker's collection
HAVE_RL = all(importlib.util.find_spec(name) is not None for name in ("stable_baselines3", "torch"))
needs_rl = pytest.mark.skipif(not HAVE_RL, reason="the rl extra is not installed (pip install -e '.[rl]')")


def _policy(n: int = 10, seed: int = 0, squash: bool = False) -> Policy:
    rng = np.random.default_rng(seed)
    size = sum(observation.sizes(n).values())
    W = (rng.normal(size=(16, size)) * 0.1, rng.normal(size=(16, 16)) * 0.3, rng.normal(size=(n - 1, 16)) * 0.3)
    b = tuple(rng.normal(size=w.shape[0]) * 0.1 for w in W)
    return Policy(W, b, "tanh", squash, np.zeros(size), np.ones(size), 10.0, 1e-8, 7.0, 10, observation.KEYS,
                  {"task": "test"})


def test_a_policy_file_round_trips_and_its_forward_pass_is_the_network(tmp_path) -> None:
    pol = _policy()
    path = pol.save(tmp_path / "p.npz")
    back = load(path)
    x = np.random.default_rng(1).normal(size=pol.obs_size)
    assert np.array_equal(back.act(x), pol.act(x)) and back.meta == {"task": "test"}
    h = np.tanh(pol.weights[1] @ np.tanh(pol.weights[0] @ x + pol.biases[0]) + pol.biases[1])
    assert np.allclose(pol.act(x), np.clip(pol.weights[2] @ h + pol.biases[2], -1, 1))
    assert np.all(np.abs(_policy(squash=True).act(x * 100)) < 1.0)  # SAC's tanh squashing


@pytest.mark.parametrize("content", [b"not a zip", b""])
def test_a_missing_or_corrupt_policy_file_is_an_error_naming_the_key(tmp_path, content: bytes) -> None:
    with pytest.raises(ScenarioError, match="controller.path.*no such policy file"):
        load(tmp_path / "none.npz")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(content)
    with pytest.raises(ScenarioError, match="controller.path.*not a readable policy file"):
        load(bad)
    rc = main(["run", "gait", "--engine", "analytic", "--duration", "0.1", "--quiet", "--out", str(tmp_path / "r"),
               "--set", "controller.kind='policy'", "--set", f"controller.path='{bad}'"])
    assert rc == 2


def test_the_policy_controller_runs_in_the_control_loop_on_both_engines(tmp_path) -> None:
    """A policy file as controller ``policy``: it holds each action for its control periods (10),
    its own compute per step is measured, and it runs on both engines from numpy alone."""
    from snake_mj import api
    from snake_mj.scenarios import load as load_sc

    path = _policy().save(tmp_path / "p.npz")
    for engine in ("analytic", "mujoco"):
        sc = load_sc("ch5-baseline", ["controller.kind='policy'", f"controller.path='{path}'", "duration_s=0.2"])
        res = api.simulate(sc, engine)
        assert res.status == "completed", res.reason
        tau = np.asarray(res.timeseries["tau_cmd"])[:-1]  # logged every 10 ms (the last sample has no step)
        assert tau.shape[1] == 9 and np.max(np.abs(tau)) <= 7.0
        assert res.totals["controller_s"] > 0
    with pytest.raises(ScenarioError, match="controller.path"):  # a policy for another link count
        api.simulate(load_sc("ch5-baseline", ["controller.kind='policy'", f"controller.path='{path}'",
                                              "robot.n=6", "duration_s=0.01"]), "analytic")


@pytest.mark.parametrize("argv,flag", [(["nope-v1", "--algo", "ppo", "--engine", "analytic"], "--tasks"),
                                       (["planar-track-v2", "--algo", "ppo", "--engine", "analytic",
                                         "--timesteps", "0"], "--timesteps"),
                                       (["planar-track-v2", "--algo", "sac", "--engine", "analytic",
                                         "--envs", "-1"], "--envs")])
def test_bad_training_input_is_exit_2_naming_the_flag(argv: list[str], flag: str, capsys) -> None:
    assert main(["train", *argv]) == 2
    assert flag in capsys.readouterr().err


def test_the_hyperparameters_are_the_zoos_swimmer_settings_per_task() -> None:
    from snake_mj.experiments.tasks import task_names
    from snake_mj.learn import hyperparameters

    for task in task_names():
        ppo, sac = hyperparameters("ppo", task), hyperparameters("sac", task)
        assert (ppo["gamma"], ppo["n_steps"], ppo["batch_size"], ppo["learning_rate"], ppo["gae_lambda"],
                ppo["n_envs"]) == (0.9999, 1024, 256, 6e-4, 0.98, 4)
        assert sac["gamma"] == 0.9999 and sac["learning_starts"] == 10_000
    with pytest.raises(ScenarioError, match="--algo"):
        hyperparameters("dqn", "planar-track-v2")


@needs_rl
def test_a_training_exports_the_librarys_action_and_resumes_from_its_checkpoint(tmp_path, monkeypatch) -> None:
    """Train 1024 steps of PPO, then the same command with 2048: it goes on from the checkpoint (the
    step count continues, the curve keeps its first point); the exported policy's numpy action is
    the library's ``predict(deterministic=True)`` within 1e-6 (float32 against float64). The
    learning curve's evaluations (the book's laws and the policy on the evaluation seeds) run 5 s
    here instead of 60 s: what is checked is that they happen and are kept, not their length."""
    import functools
    import tempfile

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from snake_mj.learn import TrainSettings, evaluate, train
    from snake_mj.learn.sb3 import _make_env

    for name in ("book_reference", "policy_runs"):
        monkeypatch.setattr(evaluate, name, functools.partial(getattr(evaluate, name), duration_s=5.0))

    out = tmp_path / "t"
    system_tmp = tmp_path / "system-tmp"  # a training makes no folder (SB3-<time>) outside its run folder;
    # PyTorch keeps one cache there per user (torchinductor_<user>), as numba keeps its own
    system_tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(system_tmp))
    kw = dict(envs=1, out=out, checkpoint_every=512, eval_every=1024, quiet=True)
    first = train(TrainSettings("planar-track-v2", "ppo", "analytic", timesteps=1024, **kw))
    assert [p.name for p in system_tmp.iterdir() if not p.name.startswith("torchinductor_")] == []
    assert first["steps"] == 1024 and (out / "checkpoint" / "model.zip").is_file()
    second = train(TrainSettings("planar-track-v2", "ppo", "analytic", timesteps=2048, **kw))
    assert second["steps"] == 2048 and [p["steps"] for p in second["curve"]][:1] == [1024]
    assert (out / "curve.csv").is_file() and (out / "learning_curve.png").is_file()
    meta = json.loads((out / "train.json").read_text())
    assert meta["budget"]["steps"] == 2048 and meta["book_reference"]["best"]
    env = DummyVecEnv([_make_env("planar-track-v2", "analytic", 60.0, 0, 0)])
    vn = VecNormalize.load(str(out / "checkpoint" / "vecnormalize.pkl"), env)
    vn.training = False
    model = PPO.load(str(out / "checkpoint" / "model.zip"), env=vn, device="cpu")
    pol = load(out / "policy.npz")
    rng = np.random.default_rng(0)
    for _ in range(20):
        x = vn.obs_rms.mean + rng.normal(size=pol.obs_size) * np.sqrt(vn.obs_rms.var)
        a, _ = model.predict(vn.normalize_obs(x[None].astype(np.float32))[0], deterministic=True)
        assert np.max(np.abs(a - pol.act(x))) < 1e-6
    corrupt = tmp_path / "c"
    (corrupt / "checkpoint").mkdir(parents=True)
    (corrupt / "checkpoint" / "model.zip").write_bytes(b"garbage")
    with pytest.raises(ScenarioError, match="checkpoint"):
        train(TrainSettings("planar-track-v2", "ppo", "analytic", timesteps=512, envs=1, out=corrupt, quiet=True))


@needs_rl
def test_a_short_training_lifts_the_reward_above_a_random_policys(tmp_path) -> None:
    """PPO for a few thousand steps on short episodes of planar-track-v2 (analytic) earns more per
    step than a random policy on the same episode (both deterministic with their seeds; measured
    −0.12 against −0.24: what 6144 steps teach first is to spend less torque, not yet to move)."""
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    import snake_mj.envs.gym  # noqa: F401  (registers the environments)

    def make():
        return gym.wrappers.FlattenObservation(gym.make("snake_mj/planar-track-v2", engine="analytic", duration_s=4.0))

    venv = VecNormalize(DummyVecEnv([make]), norm_reward=True, gamma=0.99)
    model = PPO("MlpPolicy", venv, n_steps=512, batch_size=128, learning_rate=1e-3, gamma=0.99, seed=0, device="cpu")
    model.set_logger(configure(str(tmp_path), []))  # no SB3-<time> folder in the system's temporary folder
    model.learn(6144)
    venv.training = False

    def episode_reward(policy) -> float:
        env = make()
        obs, _ = env.reset(seed=7)
        total, done, k = 0.0, False, 0
        while not done:
            a = policy(obs, k)
            obs, r, term, trunc, _ = env.step(a)
            total, done, k = total + r, term or trunc, k + 1
        return total / k

    rng = np.random.default_rng(0)
    rand = episode_reward(lambda o, k: rng.uniform(-1, 1, 9).astype(np.float32))
    learned = episode_reward(lambda o, k: model.predict(venv.normalize_obs(o[None])[0], deterministic=True)[0])
    assert learned > rand + 0.01, (learned, rand)
