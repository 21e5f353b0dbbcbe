#!/usr/bin/env bash
# The tuning campaign of issue 24: one `snake-mj tune` study per (task, controller, engine) under the
# shipped budget, the best gains written into snake_mj/scenarios/tuned/<task>/<controller>-<engine>.toml,
# then the board of book against tuned gains on held-out seeds (tuning seeds 1000.., board seeds 0..).
#
#   scripts/tune_all.sh                # the whole campaign (resumable: rerun it after an interruption)
#   ONLY=planar-track-v2 scripts/tune_all.sh      # the studies of one task (then the board of all)
#   BOARD=0 scripts/tune_all.sh        # the studies only
#
# Budget (environment, defaults): TRIALS=40 trials x SEEDS=2 seeds x DURATION=30 s per study,
# WORKERS=2 runs in parallel, each gain searched within its book value x/÷ FACTOR=100 (the same rule
# for every law; stability bounds still cap it; x/÷ 10 holds no gains that move C1 on MuJoCo: docs/tuning.md); the board: BOARD_SEEDS=5 seeds x BOARD_DURATION=60 s.
# Each study resumes from OUT/tune-<task>-<controller>-<engine>/study.db: finished trials stay.
# Commit before running: each tuned file names the commit that made it ("with local changes" if dirty).
set -euo pipefail
cd "$(dirname "$0")/.."
SNAKE=${SNAKE:-.venv/bin/snake-mj}
TRIALS=${TRIALS:-40}
SEEDS=${SEEDS:-2}
DURATION=${DURATION:-30}
FACTOR=${FACTOR:-100}
WORKERS=${WORKERS:-2}
BOARD_SEEDS=${BOARD_SEEDS:-5}
BOARD_DURATION=${BOARD_DURATION:-60}
OUT=${OUT:-runs/tune-campaign}
ONLY=${ONLY:-}
BOARD=${BOARD:-1}

PLANAR_TASKS="planar-track-v2 planar-uncertain-v2"
PLANAR_CONTROLLERS="baseline smc asmc tdc artdc flat flat-arc"    # C1-C7
CHANNEL_TASKS="channel-v3"
CHANNEL_CONTROLLERS="channel-baseline channel-flat-arc"           # C8, C9
ENGINES="analytic mujoco"

if ! git diff --quiet HEAD -- snake_mj controllers 2>/dev/null; then
  echo "tune_all.sh: warning: snake_mj/ or controllers/ has local changes; the tuned files will say so" >&2
fi
mkdir -p "$OUT"
log="$OUT/campaign.log"
echo "campaign $(date -u +%FT%TZ): $TRIALS trials x $SEEDS seeds x $DURATION s, x/÷ $FACTOR, $WORKERS workers" \
  | tee -a "$log"

study() {  # task controller engine
  local t0=$SECONDS
  "$SNAKE" tune "$1" --controller "$2" --engine "$3" --trials "$TRIALS" --seeds "$SEEDS" --duration "$DURATION" \
    --factor "$FACTOR" --workers "$WORKERS" --out "$OUT/tune-$1-$2-$3" --write-tuned --quiet | tee -a "$log"
  echo "  $1 $2 $3: $((SECONDS - t0)) s" | tee -a "$log"
}

for engine in $ENGINES; do
  for task in $PLANAR_TASKS; do
    [ -n "$ONLY" ] && [ "$ONLY" != "$task" ] && continue
    for c in $PLANAR_CONTROLLERS; do study "$task" "$c" "$engine"; done
  done
  for task in $CHANNEL_TASKS; do
    [ -n "$ONLY" ] && [ "$ONLY" != "$task" ] && continue
    for c in $CHANNEL_CONTROLLERS; do study "$task" "$c" "$engine"; done
  done
done

# book and best score on the tuning seeds, and which gains moved, per study
"${PYTHON:-.venv/bin/python}" -m snake_mj.experiments.tune_output "$OUT"/tune-* | tee "$OUT/gains.md"

if [ "$BOARD" = "1" ]; then
  # held out: seeds 0..BOARD_SEEDS-1, none of them a tuning seed; book and tuned rows side by side
  # one board per task (a page each): book, tuned and, where one is documented, the hand-tune's rows
  for task in $PLANAR_TASKS $CHANNEL_TASKS; do
    "$SNAKE" leaderboard --tasks "$task" --gains all --seed-start 0 --seeds "$BOARD_SEEDS" \
      --duration "$BOARD_DURATION" --engine both --jobs "$WORKERS" --out "$OUT/board-$task" | tee -a "$log"
  done
fi
