#!/usr/bin/env bash
# Task calibration of docs/spec/tasks.md: DDPG and MADDPG only, tuning seeds only (100 and up),
# every reward variant, evaluated (1000 greedy episodes) at several training lengths by
# resuming the same run, so one run per (variant, algorithm, seed) gives every length.
#   bash bench/calibrate.sh SCENARIO [STAGES] [VARIANTS]
#   e.g. bash bench/calibrate.sh sparse_spread "10000 25000 50000 100000"
# Runs go to $CIMARL_RUNS (default runs/)/calibrate_<scenario>/<variant>_<algo>_s<seed>; an
# evaluation already written (<dir>.<episodes>.eval.json) is not redone. Two runs at a time.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
scenario=${1:?usage: bench/calibrate.sh SCENARIO [STAGES] [VARIANTS]}
stages=${2:-10000 25000 50000 100000}
case $scenario in
  sparse_spread) default_variants="team individual individual_touch" ;;
  sparse_domain) default_variants="team individual" ;;
  *) echo "calibrate.sh: unknown scenario '$scenario' (sparse_spread, sparse_domain)" >&2; exit 2 ;;
esac
variants=${3:-$default_variants}
seeds=${SEEDS:-100}
for s in $seeds; do
  ((s >= 100)) || { echo "calibrate.sh: seed $s is not a tuning seed (100 and up)" >&2; exit 2; }
done
bin=${CIMARL_BIN:-$root/build/cli/cimarl}  # a frozen copy keeps long runs off a rebuild
[[ -x "$bin" ]] || { echo "no $bin: run deploy/build.sh first" >&2; exit 2; }
out=${CIMARL_RUNS:-$root/runs}/calibrate_$scenario
mkdir -p "$out"
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2) x $(nproc)"
echo "commit: $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)"

run() {
  local v=$1 a=$2 s=$3 dir=$out/$1_$2_s$3 first=1
  for e in $stages; do
    if [[ -s "$dir.$e.eval.json" ]]; then first=0; continue; fi
    if ((first)); then
      rm -rf "$dir"
      echo "command: $bin train configs/${a}_$scenario.pbtxt --seed $s --episodes $e --set env.reward_variant=$v --set train.threads=1 --out $dir"
      "$bin" train "$root/configs/${a}_$scenario.pbtxt" --seed "$s" --episodes "$e" \
        --set "env.reward_variant=$v" --set train.threads=1 --out "$dir" --no-progress \
        >>"$dir.log" 2>&1
    else
      echo "command: $bin train --resume $dir --episodes $e"
      "$bin" train --resume "$dir" --episodes "$e" --no-progress >>"$dir.log" 2>&1
    fi
    first=0
    "$bin" eval "$dir" --episodes 1000 --json 2>/dev/null | tail -n 1 >"$dir.$e.eval.json"
    echo "$v $a seed $s at $e episodes: $(cat "$dir.$e.eval.json")"
  done
}
running=0
for s in $seeds; do
  for v in $variants; do
    for a in ddpg maddpg; do
      run "$v" "$a" "$s" &
      if ((++running >= 2)); then
        wait -n || true
        ((running--))
      fi
    done
  done
done
wait
