#!/usr/bin/env bash
# Long learning runs recorded in docs/history/first_task_definition.md: each algorithm on a scenario, seeds 1-3,
# two runs at a time (one update thread each), then the evaluation protocol (1000 greedy
# episodes) on every run.
#   bash bench/learning_runs.sh [SCENARIO] [EPISODES] [ALGORITHMS]
#   e.g. bash bench/learning_runs.sh sparse_spread 100000 "ddpg maddpg maac cimaddpg"
# Runs go to $CIMARL_RUNS (default runs/)/learning_<scenario>_<episodes>/<algo>_s<seed>;
# a run whose directory already holds a finished evaluation is not redone.
# Superseded by `cimarl experiment PLAN` (configs/plans/*.pbtxt): resumable runs, progress,
# and a results file with tables, t-tests and learning curves.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
scenario=${1:-sparse_spread}
episodes=${2:-25000}
algorithms=${3:-maddpg cimaddpg}
seeds=${SEEDS:-1 2 3}
bin=${CIMARL_BIN:-$root/build/cli/cimarl}  # a frozen copy keeps long runs off a rebuild
[[ -x "$bin" ]] || { echo "no $bin: run deploy/build.sh first" >&2; exit 2; }
out=${CIMARL_RUNS:-$root/runs}/learning_${scenario}_$episodes
mkdir -p "$out"
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2) x $(nproc)"
echo "commit: $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)"

jobs_list=()
for s in $seeds; do
  for a in $algorithms; do jobs_list+=("$a $s"); done
done
run() {
  local a=$1 s=$2 dir=$out/$1_s$2
  [[ -s "$dir.eval.json" ]] && return 0
  echo "command: $bin train configs/${a}_$scenario.pbtxt --seed $s --episodes $episodes --set train.threads=1 --out $dir"
  rm -rf "$dir"
  "$bin" train "$root/configs/${a}_$scenario.pbtxt" --seed "$s" --episodes "$episodes" \
    --set train.threads=1 --out "$dir" --no-progress >"$dir.log" 2>&1
  "$bin" eval "$dir" --episodes 1000 --json 2>/dev/null | tail -n 1 >"$dir.eval.json"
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
    printf '%s seed %s: %s\n' "$a" "$s" "$(cat "$out/${a}_s$s.eval.json")"
  done
done
