#!/usr/bin/env bash
# Time to success on turtlebot3_nav (docs/turtlebot3.md, "Time to success"): wall time and env
# steps until the greedy success over 100 test episodes first reaches LEVEL (default 0.8),
# for `cimarl train` on 1 core, on 2 cores (train.threads 2, rollout.threads 2) and for
# `cimarl launch --workers 1` (replay, learner and one worker as processes over loopback DDS),
# all with the same config and seed. The runs evaluate 100 greedy episodes every EVERY
# (default 200) training episodes (train.eval2_*), and a run is stopped at its first
# evaluation at or above LEVEL. Wall time is the run's own `wall_s` column (it includes the
# evaluations); env steps are training steps only.
#   bash bench/turtlebot3_time_to_success.sh [ALGORITHM] [SEED]     # default cimaddpg 1
# MODES (default "train1 train2 launch1"), LEVEL, EVERY, MAX_EPISODES (6000), CIMARL_BIN,
# CIMARL_RUNS (default runs/) as usual. Prints the machine, every command and one line a mode.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
algo=${1:-cimaddpg}
seed=${2:-1}
modes=${MODES:-train1 train2 launch1}
level=${LEVEL:-0.8}
every=${EVERY:-200}
max_episodes=${MAX_EPISODES:-6000}
bin=${CIMARL_BIN:-$root/build/cli/cimarl}
[[ -x "$bin" ]] || { echo "no $bin: run deploy/build.sh first" >&2; exit 2; }
out=${CIMARL_RUNS:-$root/runs}/turtlebot3_time_to_success
mkdir -p "$out"
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2) x $(nproc), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "binary: $("$bin" --version)"
sets=(--set "train.eval2_every_episodes=$every" --set train.eval2_episodes=100
      --set train.eval_every_episodes=0 --set "train.log_every_episodes=$every")

# The first metrics.csv line whose eval2/success_rate is >= level: "episode env_steps wall_s
# success", or nothing.
reached() {
  [[ -s $1 ]] || return 0
  awk -F, -v level="$level" 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
    col["eval2/success_rate"] && $col["eval2/episode"] > 0 && $col["eval2/success_rate"] >= level {
      print $1, $2, $4, $col["eval2/success_rate"]; exit }' "$1"
}

for mode in $modes; do
  dir=$out/${algo}_s${seed}_$mode
  rm -rf "$dir"
  case $mode in
    train1 | train2)
      threads=${mode#train}
      cmd=("$bin" train "$root/configs/${algo}_turtlebot3_nav.pbtxt" --seed "$seed"
           --episodes "$max_episodes" --set "train.threads=$threads"
           --set "rollout.threads=$threads" "${sets[@]}" --out "$dir" --no-progress) ;;
    launch1)
      [[ $algo == cimaddpg ]] || { echo "launch1: only configs/launch_cimaddpg_turtlebot3_nav.pbtxt exists" >&2; continue; }
      cmd=("$bin" launch "$root/configs/launch_cimaddpg_turtlebot3_nav.pbtxt" --workers 1
           --set "seed=$seed" --episodes "$max_episodes" "${sets[@]}" --eval-episodes 1
           --out "$dir" --no-progress) ;;
    *) echo "unknown mode $mode (train1, train2, launch1)" >&2; exit 2 ;;
  esac
  echo "command: ${cmd[*]}"
  t0=$(date +%s.%N)
  "${cmd[@]}" >"$dir.log" 2>&1 &
  pid=$!
  hit=
  while kill -0 "$pid" 2>/dev/null; do
    hit=$(reached "$dir/metrics.csv")
    [[ -n $hit ]] && break
    sleep 1
  done
  t1=$(date +%s.%N)
  kill -TERM "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  [[ -n $hit ]] || hit=$(reached "$dir/metrics.csv")
  if [[ -z $hit ]]; then
    printf '%-8s not reached in %s episodes\n' "$mode" "$max_episodes" | tee "$dir.result"
    continue
  fi
  read -r episode steps wall success <<<"$hit"
  printf '%-8s success %.2f at episode %s: %s env steps, %.0f s of the run (%.0f s since start)\n' \
    "$mode" "$success" "$episode" "$steps" "$wall" \
    "$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')" | tee "$dir.result"
done
