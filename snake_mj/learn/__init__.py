"""``snake-mj train``: PPO and SAC policies on the benchmark tasks (the optional ``rl`` extra,
``pip install -e '.[rl]'``: Stable-Baselines3 on PyTorch's CPU build).

- **Hyperparameters** (:func:`hyperparameters`): one file per algorithm keyed by task, as the RL
  Baselines3 Zoo keys its files by environment id (``snake_mj/learn/hyper/ppo.toml``,
  ``sac.toml``); ``[default]`` is the Zoo's Swimmer-v3 setting, and the files say what changed and
  why.
- **The environment**: the Gymnasium adapter (:mod:`snake_mj.envs.gym`: actions in [−1, 1], the
  reward the task's score per step) with its observation flattened in :data:`snake_mj.observation.KEYS`
  order, episodes of ``episode_s`` (the board's 60 s), observations and rewards normalized
  (Stable-Baselines3's ``VecNormalize``, saved with the policy); training episodes draw their
  scenario seeds from :data:`TRAIN_SEED_BASE` on, disjoint from the board's seeds (0…), the tuning
  seeds (1000…) and the evaluation seeds (:data:`EVAL_SEEDS`).
- **Evaluation** in the control loop (:mod:`snake_mj.learn.evaluate`): the policy exported to a
  policy file (:mod:`snake_mj.policy`) and run as the ``policy`` controller on the evaluation
  seeds for the board's 60 s, scored by the task's rule: the learning curve's points.
- **Resumable**: a checkpoint (model, normalization, SAC's replay buffer, the curve so far) every
  ``checkpoint_every`` steps; the same command after a kill goes on from it, losing at most the
  steps since.
- **Outputs** in OUT: ``policy.npz`` (the exported policy, with its budget, seed and commit),
  ``curve.csv`` and ``learning_curve.png`` (evaluation score against steps, the book's best law on
  the same seeds as a line), ``train.json`` (settings, hyperparameters, budget, wall time, the
  curve, the final evaluation, provenance).

The shipped policies (:func:`policy_path`) are rows "PPO" and "SAC" of the board.
"""

from __future__ import annotations

from typing import Any

from snake_mj.learn.settings import (
    ALGOS,
    EVAL_SEEDS,
    HYPER_KEYS,
    RL_INSTALL,
    TRAIN_SEED_BASE,
    TrainSettings,
    hyper_dir,
    hyperparameters,
)
from snake_mj.scenarios.gains import policy_path


def train(s: TrainSettings) -> dict[str, Any]:
    """Train (or resume) one policy; write its outputs; return ``train.json``'s content.

    Raises:
        ScenarioError: a bad setting, the ``rl`` extra missing, or a corrupt checkpoint (naming it).
    """
    s.check()
    from snake_mj.learn.sb3 import run

    return run(s)


__all__ = ["ALGOS", "EVAL_SEEDS", "HYPER_KEYS", "RL_INSTALL", "TRAIN_SEED_BASE", "TrainSettings", "hyper_dir",
           "hyperparameters", "policy_path", "train"]
