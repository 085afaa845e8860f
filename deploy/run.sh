#!/usr/bin/env bash
# Quick start, command 1: installs what is missing, builds, and runs the main job:
# distributed CIMADDPG training on sparse_spread (replay, learner and one rollout worker as
# processes over loopback DDS, configs/launch_cimaddpg_sparse_spread.pbtxt, 25,000 episodes,
# about 3-4 minutes on 2 cores), then
#   1. the evaluation protocol on the final policy (exploration off, 1000 test episodes),
#   2. the same test episodes with the run's untrained policy (`cimarl eval --untrained`),
#   3. the two side by side (also kept as RUN_DIR/eval.json and eval_untrained.json), and the
#      run's report page (`cimarl report`).
#
# Usage: bash deploy/run.sh [cimarl launch options]
#   e.g. --workers 2, --episodes 5000, --eval-episodes 200, --set train.batch_size=256
# Environment: CIMARL_RUN_DIR (run directory, default runs/quickstart_<time>);
#   CIMARL_BIN (a built cimarl: skips install and build).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
for arg in "$@"; do
  if [[ $arg == -h || $arg == --help ]]; then
    sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'
    echo "cimarl launch options: build/cli/cimarl launch --help"
    exit 0
  fi
done

if [[ -n ${CIMARL_BIN:-} ]]; then
  bin=$CIMARL_BIN
  [[ -x $bin ]] || { echo "run.sh: CIMARL_BIN=$bin is not an executable" >&2; exit 2; }
else
  bash "$root/deploy/build.sh"
  bin=$root/build/cli/cimarl
fi
run_dir=${CIMARL_RUN_DIR:-$root/runs/quickstart_$(date +%Y%m%d-%H%M%S)}

# The untrained policy is evaluated on the launch's test episodes: same count, same seed.
eval_episodes=1000
eval_seed=12345
args=("$@")
for ((i = 0; i < ${#args[@]}; ++i)); do
  case ${args[i]} in
    --eval-episodes) eval_episodes=${args[i + 1]:-} ;;
    --eval-episodes=*) eval_episodes=${args[i]#*=} ;;
    --eval-seed) eval_seed=${args[i + 1]:-} ;;
    --eval-seed=*) eval_seed=${args[i]#*=} ;;
  esac
done

log=$(mktemp)
trap 'rm -f "$log"' EXIT
"$bin" launch "$root/configs/launch_cimaddpg_sparse_spread.pbtxt" --workers 1 \
  --out "$run_dir" "$@" | tee "$log"
trained=$(tail -n 1 "$log")
untrained=$("$bin" eval "$run_dir" --untrained --episodes "$eval_episodes" \
  --seed "$eval_seed" --json | tail -n 1)
# Kept with the run: the report page shows eval.json.
printf '%s\n' "$trained" >"$run_dir/eval.json"
printf '%s\n' "$untrained" >"$run_dir/eval_untrained.json"

# "<metric>_mean": <number> pairs of the eval JSON (one object on one line).
value_of() {  # json key
  grep -o "\"$2\": [-+0-9.eE]*" <<<"$1" | head -n 1 | sed 's/.*: //'
}
echo
echo "Evaluation of $run_dir over $eval_episodes test episodes (seed $eval_seed, exploration off):"
printf '  %-16s %12s %12s\n' metric untrained trained
for key in $(grep -o '"[a-z_]*_mean"' <<<"$trained" | tr -d '"'); do
  printf '  %-16s %12.3f %12.3f\n' "${key%_mean}" "$(value_of "$untrained" "$key")" \
    "$(value_of "$trained" "$key")"
done
"$bin" report "$run_dir" --out "$run_dir/report.html" >/dev/null
echo "Report page: $run_dir/report.html"
