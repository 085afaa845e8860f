#!/usr/bin/env bash
# Long learning runs recorded in docs/results.md: MADDPG and CIMADDPG on a scenario,
# seeds 1-3, 25,000 episodes each (two runs at a time), then the evaluation protocol.
#   bash bench/learning_runs.sh sparse_spread [episodes]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
scenario=${1:-sparse_spread}
episodes=${2:-25000}
bin=$root/build/cli/cimarl
out=${CIMARL_RUNS:-$root/runs}/learning_$scenario
mkdir -p "$out"
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2) x $(nproc)"
run() {
  "$bin" train "$root/configs/$1_$scenario.pbtxt" --seed "$2" --episodes "$episodes" \
    --out "$out/$1_s$2" --no-progress > "$out/$1_s$2.log" 2>&1
}
for s in 1 2 3; do
  echo "command: $bin train configs/{maddpg,cimaddpg}_$scenario.pbtxt --seed $s --episodes $episodes"
  run maddpg "$s" & run cimaddpg "$s" & wait
done
for a in maddpg cimaddpg; do
  for s in 1 2 3; do
    printf '%s seed %s: ' "$a" "$s"
    "$bin" eval "$out/${a}_s$s" --episodes 1000 --json | tail -n 1
  done
done
