#!/usr/bin/env bash
# Quick start, command 1: installs what is missing, builds, and runs the main job as processes
# over loopback DDS (replay, learner and one rollout worker), then
#   1. the evaluation protocol on the final policy (exploration off),
#   2. the same test episodes with the run's untrained policy (`cimarl eval --untrained`) and,
#      on the robots, with the hand-written heading controller (`cimarl eval --controller`),
#   3. them side by side (also kept as RUN_DIR/eval*.json), and the run's report page.
#
# Tasks (--task):
#   turtlebot3     (default) CIMADDPG on three TurtleBot3 robots in the DART arena,
#                  configs/launch_cimaddpg_turtlebot3_nav.pbtxt, 3000 episodes, 100 test
#                  episodes: success, collisions, steps to goal (docs/turtlebot3.md)
#   sparse_spread  CIMADDPG on the calibrated particle task, configs/launch_cimaddpg_sparse_spread.pbtxt,
#                  25,000 episodes, 1000 test episodes: coverage, distance
#
# Usage: bash deploy/run.sh [--task turtlebot3|sparse_spread] [cimarl launch options]
#   e.g. --workers 2, --episodes 5000, --eval-episodes 200, --set train.batch_size=256
# Environment: CIMARL_RUN_DIR (run directory, default runs/quickstart_<task>_<time>);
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

# --task is this script's; every other argument goes to `cimarl launch`.
task=turtlebot3
args=()
while (($#)); do
  case $1 in
    --task) task=${2:-}; shift 2 || { echo "run.sh: --task needs a value" >&2; exit 2; } ;;
    --task=*) task=${1#*=}; shift ;;
    *) args+=("$1"); shift ;;
  esac
done
case $task in
  turtlebot3) config=configs/launch_cimaddpg_turtlebot3_nav.pbtxt eval_episodes=100 episodes=(--episodes 3000) ;;
  sparse_spread) config=configs/launch_cimaddpg_sparse_spread.pbtxt eval_episodes=1000 episodes=() ;;
  *) echo "run.sh: --task '$task': unknown (known: turtlebot3, sparse_spread)" >&2; exit 2 ;;
esac

if [[ -n ${CIMARL_BIN:-} ]]; then
  bin=$CIMARL_BIN
  [[ -x $bin ]] || { echo "run.sh: CIMARL_BIN=$bin is not an executable" >&2; exit 2; }
else
  bash "$root/deploy/build.sh"
  bin=$root/build/cli/cimarl
fi
run_dir=${CIMARL_RUN_DIR:-$root/runs/quickstart_${task}_$(date +%Y%m%d-%H%M%S)}

# The untrained policy is evaluated on the launch's test episodes: same count, same seed. The
# task's default episode counts are passed only when the user passes none.
eval_seed=12345
eval_default=(--eval-episodes "$eval_episodes")
for ((i = 0; i < ${#args[@]}; ++i)); do
  case ${args[i]} in
    --eval-episodes) eval_episodes=${args[i + 1]:-} eval_default=() ;;
    --eval-episodes=*) eval_episodes=${args[i]#*=} eval_default=() ;;
    --eval-seed) eval_seed=${args[i + 1]:-} ;;
    --eval-seed=*) eval_seed=${args[i]#*=} ;;
    --episodes | --episodes=*) episodes=() ;;
  esac
done

log=$(mktemp)
trap 'rm -f "$log"' EXIT
"$bin" launch "$root/$config" --workers 1 "${eval_default[@]}" "${episodes[@]}" \
  --out "$run_dir" "${args[@]}" | tee "$log"
trained=$(tail -n 1 "$log")
untrained=$("$bin" eval "$run_dir" --untrained --episodes "$eval_episodes" \
  --seed "$eval_seed" --json | tail -n 1)
# Kept with the run: the report page shows eval.json.
printf '%s\n' "$trained" >"$run_dir/eval.json"
printf '%s\n' "$untrained" >"$run_dir/eval_untrained.json"
# The table's columns: name and eval JSON.
names=(untrained trained)
results=("$untrained" "$trained")
if [[ $task == turtlebot3 ]]; then
  heading=$("$bin" eval "$run_dir" --controller heading --episodes "$eval_episodes" \
    --seed "$eval_seed" --json | tail -n 1)
  printf '%s\n' "$heading" >"$run_dir/eval_heading_controller.json"
  names+=(heading)
  results+=("$heading")
fi

# "<metric>_mean": <number> pairs of the eval JSON (one object on one line).
value_of() {  # json key
  grep -o "\"$2\": [-+0-9.eE]*" <<<"$1" | head -n 1 | sed 's/.*: //'
}
echo
echo "Evaluation of $run_dir over $eval_episodes test episodes (seed $eval_seed, exploration off):"
printf '  %-16s' metric
printf ' %12s' "${names[@]}"
echo
for key in $(grep -o '"[a-z_]*_mean"' <<<"$trained" | tr -d '"'); do
  printf '  %-16s' "${key%_mean}"
  for result in "${results[@]}"; do printf ' %12.3f' "$(value_of "$result" "$key")"; done
  echo
done
if [[ $task == turtlebot3 ]]; then
  echo "  (heading: a hand-written controller that steers at its goal and sees no obstacle)"
fi
"$bin" report "$run_dir" --out "$run_dir/report.html" >/dev/null
echo "Report page: $run_dir/report.html"
