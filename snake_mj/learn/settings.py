"""What a training is: its settings, the hyperparameter files, the seeds it may use (see
:mod:`snake_mj.learn`)."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from snake_mj.errors import ScenarioError

ALGOS = ("ppo", "sac")
TRAIN_SEED_BASE = 100_000
"""Training episodes' scenario seeds are drawn from TRAIN_SEED_BASE … 2³¹ − 1."""
EVAL_SEEDS = (500, 501)
"""The learning curve's evaluation seeds (the board evaluates on 0…S−1)."""
RL_INSTALL = "pip install -e '.[rl]'"
HYPER_KEYS = {
    "ppo": {"n_envs", "n_timesteps", "normalize", "policy", "batch_size", "n_steps", "gamma", "learning_rate",
            "gae_lambda", "n_epochs", "ent_coef", "clip_range", "max_grad_norm", "vf_coef", "net_arch", "episode_s"},
    "sac": {"n_envs", "n_timesteps", "normalize", "policy", "gamma", "learning_rate", "learning_starts", "buffer_size",
            "batch_size", "tau", "train_freq", "gradient_steps", "ent_coef", "net_arch", "episode_s"},
}
"""The keys a hyperparameter table may set, per algorithm."""


def hyper_dir() -> Path:
    return Path(__file__).resolve().parent / "hyper"


def hyperparameters(algo: str, task: str) -> dict[str, Any]:
    """The task's hyperparameters: the file's ``[default]`` updated with the task's table.

    Raises:
        ScenarioError: an unknown algorithm, a task without a table, or an unknown key (naming it).
    """
    if algo not in ALGOS:
        raise ScenarioError("--algo", f"{algo!r}: one of {list(ALGOS)}")
    path = hyper_dir() / f"{algo}.toml"
    d = tomllib.loads(path.read_text())
    if task not in d:
        raise ScenarioError("TASK", f"{task!r}: no hyperparameters in {path} (tables: {sorted(set(d) - {'default'})})")
    out = {**d["default"], **d[task]}
    for k in out:
        if k not in HYPER_KEYS[algo]:
            raise ScenarioError(f"{path}: {k}", f"unknown key for {algo} (keys: {sorted(HYPER_KEYS[algo])})")
    return out


@dataclass(frozen=True)
class TrainSettings:
    """What ``snake-mj train`` was asked (see the module docstring)."""

    task: str
    algo: str
    engine: str
    timesteps: int | None = None
    seed: int = 0
    envs: int | None = None
    out: Path | None = None
    vec: str = "inline"
    """``"inline"`` (Stable-Baselines3's DummyVecEnv: one process) or ``"process"`` (SubprocVecEnv)."""
    checkpoint_every: int = 50_000
    eval_every: int = 100_000
    quiet: bool = False

    def check(self) -> None:
        """Raise :class:`ScenarioError` naming the flag of a bad setting (before anything runs)."""
        from snake_mj.experiments.tasks import load_task
        from snake_mj.scenarios import ENGINES

        load_task(self.task)
        if self.algo not in ALGOS:
            raise ScenarioError("--algo", f"{self.algo!r}: one of {list(ALGOS)}")
        if self.engine not in ENGINES:
            raise ScenarioError("--engine", f"{self.engine!r}: one of {list(ENGINES)}")
        for flag, v in (("--timesteps", self.timesteps), ("--envs", self.envs),
                        ("--checkpoint-every", self.checkpoint_every), ("--eval-every", self.eval_every)):
            if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
                raise ScenarioError(flag, f"{v!r}: a positive whole number")
        if self.seed < 0:
            raise ScenarioError("--seed", f"{self.seed}: must be >= 0")
        if self.vec not in ("inline", "process"):
            raise ScenarioError("--vec", f"{self.vec!r}: 'inline' or 'process'")
        hp = hyperparameters(self.algo, self.task)
        if not (isinstance(hp.get("episode_s"), (int, float)) and math.isfinite(hp["episode_s"])
                and hp["episode_s"] > 0):
            raise ScenarioError("episode_s", f"{hp.get('episode_s')!r}: a positive number of seconds")


__all__ = ["ALGOS", "EVAL_SEEDS", "HYPER_KEYS", "RL_INSTALL", "TRAIN_SEED_BASE", "TrainSettings", "hyper_dir",
           "hyperparameters"]
