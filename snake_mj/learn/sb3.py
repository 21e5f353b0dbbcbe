"""Training with Stable-Baselines3 (the only import of ``stable_baselines3`` and ``torch``): the
vectorized, normalized environment, the model, checkpoints, the evaluation callback and the
export of the trained network to a policy file (:mod:`snake_mj.policy`). See :mod:`snake_mj.learn`.

Why Stable-Baselines3 on PyTorch's CPU build (measured on this 2-core machine, 2026-12-23,
docs/learning.md): PPO at about 2000 steps/s with an inline vector env, the environment setting
the pace (SBX, its JAX port, 1.13× faster but 1.5 GB larger, nightly-pinned and without Dict
observations; skrl's JAX PPO never finished its first 1024-step update, compiling an unrolled
loop), every feature checked (VecNormalize saved with checkpoints, resume with the step count,
SAC's replay buffer saved), and the RL Zoo's settings are its own. ``torch.set_num_threads(1)``:
with torch's default of 2 threads on a busy 2-core machine PPO ran 19× slower.
"""

from __future__ import annotations

import csv
import json
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from snake_mj import observation
from snake_mj.errors import ScenarioError
from snake_mj.learn.settings import EVAL_SEEDS, RL_INSTALL, TRAIN_SEED_BASE, TrainSettings, hyperparameters


def _libs():
    try:
        import gymnasium
        import stable_baselines3
        import torch
    except ImportError as e:
        raise ScenarioError("snake-mj train", f"the learning library is not installed ({e}); install the extra: "
                            f"{RL_INSTALL}") from None
    torch.set_num_threads(1)
    return gymnasium, stable_baselines3, torch


def _make_env(task: str, engine: str, episode_s: float, rank: int, seed: int):
    """A factory of one training environment: the Gymnasium adapter, its observation flattened in
    :data:`snake_mj.observation.KEYS` order, episodes drawing their scenario seeds from
    :data:`TRAIN_SEED_BASE` on (a generator seeded by the training seed and the env's rank)."""
    def make():
        import gymnasium as gym

        from snake_mj.envs.gym import SnakeGymEnv

        class TrainingSeeds(gym.Wrapper):
            def __init__(self, env):
                super().__init__(env)
                self._rng = np.random.default_rng([seed, rank])

            def reset(self, *, seed=None, options=None):
                s = int(self._rng.integers(TRAIN_SEED_BASE, 2**31 - 1)) if seed is None else seed
                return self.env.reset(seed=s, options=options)

        env = SnakeGymEnv(task, engine, duration_s=episode_s)
        assert tuple(env.observation_space.spaces) == observation.KEYS  # FlattenObservation's order
        return TrainingSeeds(gym.wrappers.FlattenObservation(env))
    return make


def _vec_env(s: TrainSettings, hp: dict[str, Any], n_envs: int):
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [_make_env(s.task, s.engine, float(hp["episode_s"]), r, s.seed) for r in range(n_envs)]
    fns = [(lambda f=f: Monitor(f())) for f in fns]
    return SubprocVecEnv(fns) if s.vec == "process" and n_envs > 1 else DummyVecEnv(fns)


def _model_kwargs(algo: str, hp: dict[str, Any]) -> dict[str, Any]:
    skip = {"n_envs", "n_timesteps", "normalize", "policy", "net_arch", "episode_s"}
    kw = {k: v for k, v in hp.items() if k not in skip}
    if "net_arch" in hp:
        kw["policy_kwargs"] = {"net_arch": list(hp["net_arch"])}
    return kw


def export(model: Any, vecnorm: Any, algo: str, bound: float, control_periods: int, meta: dict[str, Any],
           path: Path) -> Path:
    """The trained network (the deterministic action: PPO's Gaussian mean clipped to [−1, 1], SAC's
    tanh-squashed mean) and the observation normalization as a policy file."""
    import torch

    from snake_mj.policy import Policy

    pol = model.policy
    if algo == "ppo":
        body, head = pol.mlp_extractor.policy_net, pol.action_net
    else:
        body, head = pol.actor.latent_pi, pol.actor.mu
    layers = [m for m in body if isinstance(m, torch.nn.Linear)] + [head]
    acts = {type(m).__name__ for m in body if not isinstance(m, torch.nn.Linear)}
    if acts not in ({"Tanh"}, {"ReLU"}, set()):
        raise ValueError(f"cannot export activations {acts}")
    activation = "relu" if acts == {"ReLU"} else "tanh"
    W = tuple(m.weight.detach().cpu().numpy().astype(float) for m in layers)
    b = tuple(m.bias.detach().cpu().numpy().astype(float) for m in layers)
    size = W[0].shape[1]
    if vecnorm is not None and vecnorm.norm_obs:
        mean, var = np.asarray(vecnorm.obs_rms.mean, float), np.asarray(vecnorm.obs_rms.var, float)
        clip, eps = float(vecnorm.clip_obs), float(vecnorm.epsilon)
    else:  # no normalization: the identity (mean 0, var 1 − ε, no clip)
        eps = 1e-8
        mean, var, clip = np.zeros(size), np.full(size, 1.0 - eps), np.inf
    policy = Policy(W, b, activation, algo == "sac", mean, var, clip, eps, float(bound), int(control_periods),
                    observation.KEYS, meta)
    return policy.save(path)


def _atomic_dir(final: Path, write) -> None:
    """Write a checkpoint into a temporary folder, then put it in place (a kill mid-write keeps the last)."""
    tmp = final.with_name(final.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    write(tmp)
    old = final.with_name(final.name + ".old")
    shutil.rmtree(old, ignore_errors=True)
    if final.exists():
        final.rename(old)
    tmp.rename(final)
    shutil.rmtree(old, ignore_errors=True)


def run(s: TrainSettings) -> dict[str, Any]:
    """:func:`snake_mj.learn.train` with the library (see the module docstring)."""
    _, sb3, _ = _libs()
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecNormalize

    from snake_mj import envs as dm_envs
    from snake_mj.learn import evaluate
    from snake_mj.outputs.provenance import provenance, record
    from snake_mj.parallel.progress import is_terminal

    hp = hyperparameters(s.algo, s.task)
    total = int(s.timesteps or hp["n_timesteps"])
    n_envs = int(s.envs or hp["n_envs"])
    out = Path(s.out) if s.out else Path("runs") / f"train-{s.task}-{s.algo}-{s.engine}-seed{s.seed}"
    out.mkdir(parents=True, exist_ok=True)
    ck = out / "checkpoint"
    probe = dm_envs.load(s.task, s.engine, duration_s=float(hp["episode_s"]))
    bound = float(np.max(probe.action_spec().maximum))
    control_periods = probe.control_periods
    venv = _vec_env(s, hp, n_envs)
    Algo = {"ppo": sb3.PPO, "sac": sb3.SAC}[s.algo]
    state: dict[str, Any] = {"curve": [], "wall_s": 0.0}
    if (ck / "model.zip").is_file():  # resume
        try:
            vn = VecNormalize.load(str(ck / "vecnormalize.pkl"), venv) if hp["normalize"] else venv
            model = Algo.load(str(ck / "model.zip"), env=vn, device="cpu")
            if s.algo == "sac" and (ck / "replay.pkl").is_file():
                model.load_replay_buffer(str(ck / "replay.pkl"))
            state = json.loads((ck / "state.json").read_text())
        except Exception as e:  # a truncated or foreign file
            raise ScenarioError(str(ck), f"not a readable checkpoint ({type(e).__name__}: {e}); remove it to start "
                                "again") from None
    else:
        vn = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=float(hp["gamma"])) if hp["normalize"] else venv
        model = Algo(hp["policy"], vn, seed=s.seed, device="cpu", verbose=0, **_model_kwargs(s.algo, hp))
    # SB3's own logger, with no outputs (verbose 0), still makes an empty folder SB3-<time> in the
    # system's temporary folder at every training; one with no outputs at the run's folder writes nothing
    model.set_logger(configure(str(out), []))
    vecnorm = vn if hp["normalize"] else None
    book = out / "book_reference.json"
    if not book.is_file():
        book.write_text(json.dumps(evaluate.book_reference(s.task, s.engine, EVAL_SEEDS), indent=2))
    reference = json.loads(book.read_text())
    meta = {"task": s.task, "engine": s.engine, "algo": s.algo, "seed": s.seed, "hyperparameters": hp,
            "budget_steps": total, "n_envs": n_envs, "trained_on": s.engine}
    t_start = time.perf_counter() - float(state.get("wall_s", 0.0))

    def evaluate_now(steps: int) -> dict[str, Any]:
        path = export(model, vecnorm, s.algo, bound, control_periods, {**meta, "steps": steps}, out / "policy.npz")
        rows = evaluate.policy_runs(path, s.task, s.engine, EVAL_SEEDS)
        point = {"steps": steps, "wall_s": time.perf_counter() - t_start, **evaluate.summary(rows),
                 "scores": [r["score"] for r in rows]}
        return point

    def save_checkpoint() -> None:
        state["wall_s"] = time.perf_counter() - t_start

        def write(d: Path) -> None:
            model.save(str(d / "model.zip"))
            if vecnorm is not None:
                vecnorm.save(str(d / "vecnormalize.pkl"))
            if s.algo == "sac":
                model.save_replay_buffer(str(d / "replay.pkl"))
            (d / "state.json").write_text(json.dumps(state))
        _atomic_dir(ck, write)

    class Hooks(BaseCallback):
        def __init__(self, bar) -> None:
            super().__init__()
            self.bar = bar
            self.next_ck = (model.num_timesteps // s.checkpoint_every + 1) * s.checkpoint_every
            self.next_ev = (model.num_timesteps // s.eval_every + 1) * s.eval_every

        def _on_step(self) -> bool:
            n = self.num_timesteps
            if n >= self.next_ev:
                state["curve"].append(evaluate_now(n))
                self.next_ev += s.eval_every
            if n >= self.next_ck:
                save_checkpoint()
                self.next_ck += s.checkpoint_every
            if self.bar is not None and n - self.bar.n >= 1000:
                self.bar.update(n - self.bar.n)
            return True

    bar = None
    if not s.quiet and is_terminal(sys.stderr):
        from tqdm import tqdm

        bar = tqdm(total=total, initial=model.num_timesteps, desc=f"train {s.algo}", unit="step", file=sys.stderr,
                   dynamic_ncols=True)
    remaining = total - model.num_timesteps
    try:
        if remaining > 0:
            model.learn(remaining, callback=Hooks(bar), reset_num_timesteps=False)
    finally:
        if bar is not None:
            bar.close()
    final = evaluate_now(int(model.num_timesteps))
    if not state["curve"] or state["curve"][-1]["steps"] != final["steps"]:
        state["curve"].append(final)
    save_checkpoint()
    wall = time.perf_counter() - t_start
    path = export(model, vecnorm, s.algo, bound, control_periods,
                  {**meta, "steps": int(model.num_timesteps), "wall_s": wall, "commit": provenance().get("git_commit")},
                  out / "policy.npz")
    _write_curve(out, state["curve"])
    from snake_mj.outputs.figures import learning_curve_figure

    learning_curve_figure(state["curve"], reference, f"{s.algo.upper()} on {s.task} ({s.engine})",
                          out / "learning_curve.png")
    result = {"version": 1, "task": s.task, "algo": s.algo, "engine": s.engine, "seed": s.seed,
              "hyperparameters": hp, "budget": {"steps": total, "n_envs": n_envs, "episode_s": hp["episode_s"],
                                                "eval_seeds": list(EVAL_SEEDS), "eval_every": s.eval_every,
                                                "checkpoint_every": s.checkpoint_every},
              "steps": int(model.num_timesteps), "wall_time_s": wall, "steps_per_s": model.num_timesteps / wall,
              "curve": state["curve"], "final": final, "book_reference": reference, "policy": str(path),
              "threads": 1, "provenance": record()}
    (out / "train.json").write_text(json.dumps(result, indent=2, default=str))
    venv.close()
    return result


def _write_curve(out: Path, curve: list[dict[str, Any]]) -> None:
    with (out / "curve.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["steps", "wall_s", "mean_score", "success_rate", "progress_speed_mps", "mean_torque_norm_nm"])
        for p in curve:
            w.writerow([p["steps"], f"{p['wall_s']:.1f}", p["mean_score"], p["success_rate"], p["progress_speed_mps"],
                        p["mean_torque_norm_nm"]])


__all__ = ["export", "run"]
