#!/usr/bin/env bash
# Regenerates every results page of the documentation site (docs/results/) from fresh runs, in one go:
# the chapter studies (ch1-ch6, ch5-wmr, ch6-native, kappa) on their engines, the leaderboard, the
# cross-check, the bench, the main job with its video, the side examples, the executor throughput, any tuning results
# (runs/tune*/ or TUNE_DIRS), then `snake-mj report`. The run folders stay under $RESULTS_RUNS
# (default runs/results/), out of the repository; docs/results/ is what gets committed, with the
# commit that made it. The learned policies' trainings (runs/train*/, scripts/train_all.sh) and the
# tuning campaigns (runs/tune*/, scripts/tune_all.sh) are not rerun here: their pages come from their folders.
#
#   scripts/make_results.sh                              the real thing: long (see the docs' "Results"
#                                                        page for its measured wall time)
#   SNAKE_MJ_RESULTS_QUICK=1 scripts/make_results.sh     every run shortened to seconds: checks the
#                                                        pipeline; each page says so
#
# Settings (environment): SNAKE_MJ (the command, default .venv/bin/snake-mj), RESULTS_RUNS, JOBS
# (parallel runs, default 2), RESULTS_OUT (default docs/results), TUNE_DIRS (tuning output folders),
# EXECUTORS=0 (skip the executor throughput measurement), RESUME=1 (keep $RESULTS_RUNS: a step whose
# result file is already there is not run again, a study without its claims.json reuses its finished
# runs (--resume), the sweep resumes; a step killed before writing its result file runs again whole), BENCH_MEMORY=0 (skip the bench's --memory cases:
# 300 s and 3000 s runs of ch2-baseline on both engines, two at a time, about as long as the
# 3000 s MuJoCo run, 3 min at the real-time factor 19 of the committed bench page; without them the bench page has no memory rows).
set -euo pipefail
cd "$(dirname "$0")/.."

read -r -a SNAKE <<< "${SNAKE_MJ:-.venv/bin/snake-mj}"
RUNS=${RESULTS_RUNS:-runs/results}
OUT=${RESULTS_OUT:-docs/results}
JOBS=${JOBS:-2}
PY=${PYTHON:-.venv/bin/python}
if [ "${SNAKE_MJ_RESULTS_QUICK:-0}" = "1" ]; then
  STUDY=(--duration 2); BOARD=(--seeds 1 --duration 2); TRANSFER=(--seeds 1 --duration 2); CROSS=(--duration 2)
  BENCH=(--quick)
  MAIN=(--duration 4); SIDE=(--duration 2); EXEC=(--runs 4 --rounds 1); SEEDS=(--seeds 2 --duration 2)
  SPEED=(--duration 2)
  NOTE="Quick form of scripts/make_results.sh (SNAKE_MJ_RESULTS_QUICK=1): every run shortened to a few seconds to check the pipeline. These are not the project's results: regenerate with scripts/make_results.sh."
else
  STUDY=(); BOARD=(); TRANSFER=(--seeds 5); CROSS=(); BENCH=(); MAIN=(--duration 60); SIDE=(); EXEC=()
  if [ "${BENCH_MEMORY:-1}" = "1" ]; then BENCH=(--memory); fi
  SEEDS=(--seeds 10 --duration 60); SPEED=()
  NOTE=""
fi

# exit 3 (a run diverged or failed: its outputs are kept and the study records it) and the
# cross-check's 1 (a gap above its threshold) are results; anything else stops the script
allow() {
  local ok=$1; shift
  echo "+ $*" >&2
  local rc=0
  "$@" > /dev/null || rc=$?
  if [ "$rc" != 0 ] && [ "$rc" != "$ok" ]; then echo "make_results: '$*' exited $rc" >&2; exit "$rc"; fi
}

# with RESUME=1, true (and a note) when a step's result file is already there
have() {
  if [ "${RESUME:-0}" = "1" ] && [ -f "$1" ]; then echo "make_results: $1 is there (RESUME=1), not rerun" >&2; return 0; fi
  return 1
}

start=$SECONDS
RESUMING=()
if [ "${RESUME:-0}" = "1" ]; then RESUMING=(--resume); else rm -rf "$RUNS"; fi
mkdir -p "$RUNS"
for s in ch1 ch2 ch3 ch4 ch5 ch5-wmr ch6 ch6-native kappa; do
  have "$RUNS/study-$s/claims.json" || allow 3 "${SNAKE[@]}" study "$s" --engine both --jobs "$JOBS" --no-rrd \
    --out "$RUNS/study-$s" "${RESUMING[@]}" "${STUDY[@]}"
done
# C8 on MuJoCo from channel-v2's initial heading, ten seeds at both physics steps (the plant's fidelity
# under feedback: chapter 6)
have "$RUNS/sweep-ch6-seeds/sweep.json" || allow 0 "${SNAKE[@]}" sweep ch6-channel --grid perturb.initial_heading_sd_rad=0.02 --grid physics_dt_s=0.001,0.00025 \
  --engine mujoco --workers "$JOBS" --quiet --out "$RUNS/sweep-ch6-seeds" "${SEEDS[@]}"
have "$RUNS/leaderboard/leaderboard.json" || allow 0 "${SNAKE[@]}" leaderboard --engine both --jobs "$JOBS" --out "$RUNS/leaderboard" "${BOARD[@]}"
# the shipped PPO and SAC policies on both engines, each trained on one (the transfer page), beside the
# book's laws on both; half the default board's seeds, whose runs of the book's laws and of each engine's
# own policies it takes from the default board (the same runs of the same code: docs/leaderboard.md)
have "$RUNS/transfer/leaderboard.json" || allow 0 "${SNAKE[@]}" leaderboard --engine both --learned transfer --jobs "$JOBS" --out "$RUNS/transfer" \
  --reuse "$RUNS/leaderboard" "${TRANSFER[@]}"
have "$RUNS/crosscheck/crosscheck.json" || allow 1 "${SNAKE[@]}" crosscheck --workers "$JOBS" --out "$RUNS/crosscheck" "${CROSS[@]}"
have "$RUNS/bench/bench.json" || allow 0 "${SNAKE[@]}" bench --out "$RUNS/bench" "${BENCH[@]}"
have "$RUNS/main/ch6-channel-mujoco/metrics.json" || allow 3 "${SNAKE[@]}" run ch6-channel --engine mujoco --video --quiet --out "$RUNS/main/ch6-channel-mujoco" "${MAIN[@]}"
for s in ex-double-pendulum ex-wmr-circle ex-wmr-cubic; do
  for e in analytic mujoco; do
    have "$RUNS/side/$s-$e/metrics.json" || allow 3 "${SNAKE[@]}" run "$s" --engine "$e" --quiet --no-rrd --out "$RUNS/side/$s-$e" "${SIDE[@]}"
  done
done
if [ "${EXECUTORS:-1}" = "1" ]; then
  have "$RUNS/executors/bench.json" || allow 0 "$PY" scripts/bench_executors.py --out "$RUNS/executors" "${EXEC[@]}"
fi
tune=()
if [ -n "${TUNE_DIRS:-}" ]; then read -r -a tune <<< "$TUNE_DIRS"; else
  for d in runs/tune*/; do [ -d "$d" ] && tune+=("$d"); done
fi
# the trainings of the shipped policies (snake-mj train; scripts/train_all.sh), or TRAIN_DIRS
if [ -n "${TRAIN_DIRS:-}" ]; then read -r -a train <<< "$TRAIN_DIRS"; tune+=("${train[@]}"); else
  for d in runs/train*/; do [ -d "$d" ] && tune+=("$d"); done
fi
# C8's speed map and the equilibria of its speed loop (chapter 6): its own page, copied in after the
# report (which empties $OUT)
have "$RUNS/ch6-speed-map/speed_map.md" || allow 0 "$PY" scripts/channel_speed_map.py --out "$RUNS/ch6-speed-map" "${SPEED[@]}"
took=$((SECONDS - start))
cpus=$(nproc 2>/dev/null || echo "?")
memory="without the bench's --memory cases (BENCH_MEMORY=0)"
[ "${BENCH[*]:-}" = "--memory" ] && memory="with the bench's --memory cases"
resumed=""
[ "${RESUME:-0}" = "1" ] && resumed=" (RESUME=1: this pass only, over runs made earlier where their result files were there)"
SUMMARY="scripts/make_results.sh${NOTE:+ (quick form)} took $((took / 60)) min $((took % 60)) s of wall time for the runs$resumed, $memory, with JOBS=$JOBS on $cpus CPU cores, finished $(date -u +%Y-%m-%dT%H:%M:%SZ)."
"${SNAKE[@]}" report "$RUNS" "${tune[@]}" --out "$OUT" --main "$RUNS/main/ch6-channel-mujoco" --summary "$SUMMARY" \
  ${NOTE:+--note "$NOTE"}
cp -r "$RUNS/ch6-speed-map" "$OUT/"
echo "make_results: $SUMMARY Pages in $OUT" >&2
