#!/usr/bin/env bash
# Quick start, command 1: installs what is missing, builds, and runs the main job:
# CIMADDPG on sparse_spread for a few minutes, then the evaluation protocol (1000 episodes).
# Extra arguments go to `cimarl train` (e.g. --episodes 2000, --seed 2).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/deploy/build.sh"
run_dir=${CIMARL_RUN_DIR:-$root/runs/quickstart_$(date +%Y%m%d-%H%M%S)}
"$root/build/cli/cimarl" train "$root/configs/cimaddpg_sparse_spread.pbtxt" \
  --out "$run_dir" --episodes "${CIMARL_EPISODES:-25000}" --set train.threads=2 "$@"
exec "$root/build/cli/cimarl" eval "$run_dir" --episodes 1000 --json
