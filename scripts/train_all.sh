#!/usr/bin/env bash
# The learned baselines (issue 34): PPO and SAC on every released task and engine with the budgets of
# snake_mj/learn/hyper/{ppo,sac}.toml, two trainings at a time on the 2 cores (each single-threaded:
# torch.set_num_threads(1)), then each policy.npz shipped as snake_mj/scenarios/policies/<task>/<algo>-<engine>.npz.
#
#   scripts/train_all.sh                 # everything (resumable: rerun it after an interruption)
#   ONLY=planar-track-v2 scripts/train_all.sh
#   ALGOS="ppo" scripts/train_all.sh     # the PPO trainings only
#
# Settings (environment): SNAKE (default .venv/bin/snake-mj), OUT (default runs/), ALGOS, ENGINES, JOBS
# (trainings at a time, default 2), SEED (the learners' seed, default 0).
set -euo pipefail
cd "$(dirname "$0")/.."
SNAKE=${SNAKE:-.venv/bin/snake-mj}
OUT=${OUT:-runs}
ALGOS=${ALGOS:-"ppo sac"}
ENGINES=${ENGINES:-"analytic mujoco"}
JOBS=${JOBS:-2}
SEED=${SEED:-0}
ONLY=${ONLY:-}
TASKS=$("${PYTHON:-.venv/bin/python}" -c "from snake_mj.experiments.tasks import task_names; print(' '.join(task_names()))")
export OMP_NUM_THREADS=1

one() {  # task algo engine
  local t0=$SECONDS out="$OUT/train-$1-$2-$3"
  "$SNAKE" train "$1" --algo "$2" --engine "$3" --seed "$SEED" --out "$out" --quiet
  mkdir -p "snake_mj/scenarios/policies/$1"
  cp "$out/policy.npz" "snake_mj/scenarios/policies/$1/$2-$3.npz"
  echo "  $1 $2 $3: $((SECONDS - t0)) s"
}
export -f one
export SNAKE OUT SEED

jobs=()
for task in $TASKS; do
  [ -n "$ONLY" ] && [ "$ONLY" != "$task" ] && continue
  for algo in $ALGOS; do for engine in $ENGINES; do jobs+=("$task $algo $engine"); done; done
done
start=$SECONDS
printf '%s\n' "${jobs[@]}" | xargs -P "$JOBS" -L 1 bash -c 'one "$0" "$1" "$2"'
echo "train_all: ${#jobs[@]} trainings in $((SECONDS - start)) s with JOBS=$JOBS" >&2
