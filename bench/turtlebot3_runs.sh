#!/usr/bin/env bash
# The paper's robot experiment (docs/turtlebot3.md, "Training"): CIMADDPG and MADDPG on
# turtlebot3_nav, seeds 1-3, two runs at a time (one core each), each trained on the planar
# world (with the periodic evaluation of the configs: every 1000 episodes, 20 test episodes,
# eval/* in metrics.csv), then evaluated over 100 episodes on planar and on dynamic (the
# sim-to-sim transfer). Prints the wall time of every run and every evaluation.
#   bash bench/turtlebot3_runs.sh [EPISODES] [ALGORITHMS]
#   e.g. bash bench/turtlebot3_runs.sh 6000 "cimaddpg maddpg"
#   SEEDS="1" bash bench/turtlebot3_runs.sh 300 cimaddpg     # one short run
# Runs go to $CIMARL_RUNS (default runs/)/turtlebot3_<episodes>/<algo>_s<seed>; a run whose
# directory already holds both evaluations is not redone.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
episodes=${1:-6000}
algorithms=${2:-cimaddpg maddpg}
seeds=${SEEDS:-1 2 3}
eval_episodes=${EVAL_EPISODES:-100}
bin=${CIMARL_BIN:-$root/build/cli/cimarl}  # a frozen copy keeps long runs off a rebuild
[[ -x "$bin" ]] || { echo "no $bin: run deploy/build.sh first" >&2; exit 2; }
out=${CIMARL_RUNS:-$root/runs}/turtlebot3_$episodes
mkdir -p "$out"
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2) x $(nproc), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "commit: $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)"

jobs_list=()
for s in $seeds; do
  for a in $algorithms; do jobs_list+=("$a $s"); done
done
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }
run() {
  local a=$1 s=$2 dir=$out/$1_s$2 t0 t1 t2 t3
  [[ -s "$dir.eval_planar.json" && -s "$dir.eval_dynamic.json" ]] && return 0
  local cfg=$root/configs/${a}_turtlebot3_nav.pbtxt
  echo "command: $bin train $cfg --seed $s --episodes $episodes --set train.threads=1 --out $dir"
  rm -rf "$dir"
  t0=$(date +%s.%N)
  "$bin" train "$cfg" --seed "$s" --episodes "$episodes" --set train.threads=1 --out "$dir" \
    --no-progress >"$dir.log" 2>&1
  t1=$(date +%s.%N)
  "$bin" eval "$dir" --episodes "$eval_episodes" --json 2>/dev/null | tail -n 1 \
    >"$dir.eval_planar.json"
  t2=$(date +%s.%N)
  "$bin" eval "$dir" --episodes "$eval_episodes" --set env.fidelity=dynamic --json 2>/dev/null |
    tail -n 1 >"$dir.eval_dynamic.json"
  t3=$(date +%s.%N)
  # The run's own counts (last line of `train`) for the rates.
  printf '%s seed %s: train %s s (%s), eval planar %s s, eval dynamic %s s\n' "$a" "$s" \
    "$(elapsed "$t0" "$t1")" "$(grep -m1 '^run ' "$dir.log" | cut -d: -f2- | cut -d';' -f1)" \
    "$(elapsed "$t1" "$t2")" "$(elapsed "$t2" "$t3")" | tee "$dir.time"
}
# Two at a time (one per core): a new run starts as soon as one ends.
running=0
for job in "${jobs_list[@]}"; do
  # shellcheck disable=SC2086
  run $job &
  if ((++running >= 2)); then
    wait -n || true
    ((running--))
  fi
done
wait
for a in $algorithms; do
  for s in $seeds; do
    printf '%s seed %s planar:  %s\n' "$a" "$s" "$(cat "$out/${a}_s$s.eval_planar.json")"
    printf '%s seed %s dynamic: %s\n' "$a" "$s" "$(cat "$out/${a}_s$s.eval_dynamic.json")"
    cat "$out/${a}_s$s.time" 2>/dev/null || true
  done
done
