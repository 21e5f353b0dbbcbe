"""``snake-mj train``: its parser and handler (the training itself is :mod:`snake_mj.learn`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from snake_mj.learn import ALGOS, TrainSettings, train


def add_parser(sub: Any) -> None:
    """The ``train`` subcommand."""
    p = sub.add_parser("train", help="train a PPO or SAC policy on a task (Stable-Baselines3, the rl extra): "
                       "policy.npz, the learning curve, train.json; resumable")
    p.add_argument("task", help="a benchmark task (snake-mj list --tasks)")
    p.add_argument("--algo", choices=ALGOS, required=True)
    p.add_argument("--engine", choices=("analytic", "mujoco"), required=True)
    p.add_argument("--timesteps", type=int, help="environment steps (default: the task's hyperparameters)")
    p.add_argument("--seed", type=int, default=0, help="the learner's seed (default 0)")
    p.add_argument("--envs", type=int, help="vector environments (default: the hyperparameters')")
    p.add_argument("--vec", choices=("inline", "process"), default="inline",
                   help="the vector environments in this process (default) or one process each")
    p.add_argument("--checkpoint-every", type=int, default=50_000, metavar="N", help="steps between checkpoints")
    p.add_argument("--eval-every", type=int, default=100_000, metavar="N",
                   help="steps between evaluations in the control loop (the learning curve's points)")
    p.add_argument("--out", help="output folder (default runs/train-TASK-ALGO-ENGINE-seedS/; rerun to resume)")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    p.set_defaults(func=cmd_train)


def cmd_train(args: Any) -> int:
    """``snake-mj train`` (exit 0; bad input raises ScenarioError: exit 2)."""
    s = TrainSettings(args.task, args.algo, args.engine, timesteps=args.timesteps, seed=args.seed, envs=args.envs,
                      out=Path(args.out) if args.out else None, vec=args.vec, checkpoint_every=args.checkpoint_every,
                      eval_every=args.eval_every, quiet=args.quiet)
    res = train(s)
    if not args.quiet:
        f = res["final"]
        print(f"{res['algo']} on {res['task']} ({res['engine']}): {res['steps']} steps in {res['wall_time_s']:.0f} s; "
              f"score {f['mean_score']:.3f} on seeds {res['budget']['eval_seeds']} (book's best "
              f"{res['book_reference']['best']}: {res['book_reference']['best_score']:.3f}); policy {res['policy']}")
    return 0


__all__ = ["add_parser", "cmd_train"]
