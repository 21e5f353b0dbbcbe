"""A learned policy as a small file and a numpy forward pass: what runs a trained network in the
control loop without a learning library.

The file (``.npz``, written by :mod:`snake_mj.learn` after training) holds the network's layers
(``W0, b0, …`` of a multilayer perceptron, hidden activation ``tanh`` or ``relu``), how its output
becomes an action (``squash``: tanh, SAC's squashed Gaussian; otherwise clipped to [−1, 1], PPO's
Gaussian mean as Stable-Baselines3's ``predict`` clips it), the observation normalization it was
trained with (the running mean and variance, ``clip_obs`` and ``epsilon`` of Stable-Baselines3's
``VecNormalize``), the action's scale in N m (``action_bound``), the control periods each action
is held (``control_periods``), the observation's keys in order (:data:`snake_mj.observation.KEYS`)
and a JSON ``meta`` (task, engine, algorithm, budget, seed, commit, wall time).

The forward pass (:meth:`Policy.act`) is the network's deterministic action in float64: it
matches the library's ``predict(deterministic=True)`` (float32) within about 1e-6
(``tests/test_learn.py``).
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from snake_mj.errors import ScenarioError

FORMAT = 1
"""Version of the policy file."""
ACTIVATIONS = ("tanh", "relu")


@dataclass(frozen=True)
class Policy:
    """An exported policy (see the module docstring)."""

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    activation: str
    squash: bool
    obs_mean: np.ndarray
    obs_var: np.ndarray
    clip_obs: float
    epsilon: float
    action_bound: float
    control_periods: int
    obs_keys: tuple[str, ...]
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def obs_size(self) -> int:
        return int(self.weights[0].shape[1])

    @property
    def action_size(self) -> int:
        return int(self.weights[-1].shape[0])

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The action in [−1, 1] for one flat observation (unnormalized, as measured)."""
        x = np.clip((obs - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon), -self.clip_obs, self.clip_obs)
        act = np.tanh if self.activation == "tanh" else (lambda z: np.maximum(z, 0.0))
        for W, b in zip(self.weights[:-1], self.biases[:-1], strict=True):
            x = act(W @ x + b)
        a = self.weights[-1] @ x + self.biases[-1]
        return np.tanh(a) if self.squash else np.clip(a, -1.0, 1.0)

    def torque(self, obs: np.ndarray) -> np.ndarray:
        """The joint torques (N m) for one flat observation."""
        return self.action_bound * self.act(obs)

    def save(self, path: Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {f"W{i}": w for i, w in enumerate(self.weights)} | {f"b{i}": b for i, b in enumerate(self.biases)}
        header = {"format": FORMAT, "activation": self.activation, "squash": self.squash, "clip_obs": self.clip_obs,
                  "epsilon": self.epsilon, "action_bound": self.action_bound, "control_periods": self.control_periods,
                  "obs_keys": list(self.obs_keys), "layers": len(self.weights), "meta": self.meta}
        np.savez(path, obs_mean=self.obs_mean, obs_var=self.obs_var, header=np.array(json.dumps(header)), **arrays)
        return path


def load(path: str | Path, flag: str = "controller.path") -> Policy:
    """Read a policy file.

    Raises:
        ScenarioError: no such file, not a policy file, or a corrupt one (naming ``flag`` and the file).
    """
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(flag, f"{path}: no such policy file")
    try:
        with np.load(path, allow_pickle=False) as z:
            h = json.loads(str(z["header"]))
            if h.get("format") != FORMAT:
                raise ValueError(f"format {h.get('format')!r}, expected {FORMAT}")
            k = int(h["layers"])
            weights = tuple(np.asarray(z[f"W{i}"], dtype=float) for i in range(k))
            biases = tuple(np.asarray(z[f"b{i}"], dtype=float) for i in range(k))
            mean, var = np.asarray(z["obs_mean"], dtype=float), np.asarray(z["obs_var"], dtype=float)
        if h["activation"] not in ACTIVATIONS:
            raise ValueError(f"activation {h['activation']!r}")
        for i in range(1, k):
            if weights[i].shape[1] != weights[i - 1].shape[0] or biases[i].shape != (weights[i].shape[0],):
                raise ValueError(f"layer {i} does not fit layer {i - 1}")
        if mean.shape != (weights[0].shape[1],) or var.shape != mean.shape:
            raise ValueError("the normalization does not fit the network's input")
        return Policy(weights, biases, h["activation"], bool(h["squash"]), mean, var, float(h["clip_obs"]),
                      float(h["epsilon"]), float(h["action_bound"]), int(h["control_periods"]),
                      tuple(h["obs_keys"]), dict(h.get("meta") or {}))
    except (OSError, ValueError, EOFError, KeyError, TypeError, zipfile.BadZipFile, json.JSONDecodeError) as e:
        raise ScenarioError(flag, f"{path}: not a readable policy file ({type(e).__name__}: {e})") from None


__all__ = ["ACTIVATIONS", "FORMAT", "Policy", "load"]
