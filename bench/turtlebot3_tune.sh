#!/usr/bin/env bash
# The settings search of turtlebot3_nav (docs/turtlebot3.md, "Settings"): each candidate is a
# label and a list of --set overrides on top of configs/<algorithm>_turtlebot3_nav.pbtxt,
# trained on tuning seeds only (100 and up), two runs at a time, then evaluated greedily over
# EVAL_EPISODES (default 100) planar test episodes (eval seed 12345). Prints one line per run
# and writes them to $out/table.tsv.
#   bash bench/turtlebot3_tune.sh CANDIDATES_FILE
# CANDIDATES_FILE: one candidate a line, "label algorithm episodes set1 set2 ...", e.g.
#   lr1e-3 maddpg 3000 train.actor_lr=1e-3 train.critic_lr=1e-3
# SEEDS (default "101 102"), EVAL_EPISODES, CIMARL_BIN, CIMARL_RUNS (default runs/) as usual.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
candidates=${1:?usage: bash bench/turtlebot3_tune.sh CANDIDATES_FILE}
seeds=${SEEDS:-101 102}
eval_episodes=${EVAL_EPISODES:-100}
bin=${CIMARL_BIN:-$root/build/cli/cimarl}
[[ -x "$bin" ]] || { echo "no $bin: run deploy/build.sh first" >&2; exit 2; }
out=${CIMARL_RUNS:-$root/runs}/turtlebot3_tune
mkdir -p "$out"
for s in $seeds; do
  ((s >= 100)) || { echo "seed $s: the search uses tuning seeds (100 and up) only" >&2; exit 2; }
done
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2) x $(nproc), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "commit: $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)"

run() {
  local label=$1 algo=$2 episodes=$3 seed=$4
  shift 4
  local dir=$out/${label}_s$seed t0 t1
  if [[ -s "$dir.eval.json" ]]; then return 0; fi
  local sets=()
  for kv in "$@"; do sets+=(--set "$kv"); done
  local cfg=$root/configs/${algo}_turtlebot3_nav.pbtxt
  echo "command: $bin train $cfg --seed $seed --episodes $episodes --set train.threads=1 ${sets[*]} --out $dir"
  rm -rf "$dir"
  t0=$(date +%s.%N)
  "$bin" train "$cfg" --seed "$seed" --episodes "$episodes" --set train.threads=1 "${sets[@]}" \
    --out "$dir" --no-progress >"$dir.log" 2>&1
  t1=$(date +%s.%N)
  "$bin" eval "$dir" --episodes "$eval_episodes" --json 2>/dev/null | tail -n 1 >"$dir.eval.json"
  local train_s
  train_s=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.0f", b - a }')
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$label" "$seed" "$episodes" \
    "$(jq -r '.success_rate' "$dir.eval.json")" "$(jq -r '.collision_rate' "$dir.eval.json")" \
    "$(jq -r '.steps_to_goal_mean' "$dir.eval.json")" "$train_s" | tee -a "$out/table.tsv"
}

running=0
while read -r label algo episodes rest; do
  [[ -z "$label" || "$label" == \#* ]] && continue
  for s in $seeds; do
    # shellcheck disable=SC2086
    run "$label" "$algo" "$episodes" "$s" $rest &
    if ((++running >= 2)); then
      wait -n || true
      ((running--))
    fi
  done
done <"$candidates"
wait
echo "label seed episodes success collision steps_to_goal train_s"
sort "$out/table.tsv"
