#!/usr/bin/env bash
# Quick start, command 1: installs what is missing, builds, and runs the main job:
# distributed CIMADDPG training on sparse_spread (replay, learner and one rollout worker as
# processes over loopback DDS) for a few minutes, then the evaluation protocol.
# Extra arguments go to `cimarl launch` (e.g. --workers 2, --episodes 3000).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/deploy/build.sh"
run_dir=${CIMARL_RUN_DIR:-$root/runs/quickstart_$(date +%Y%m%d-%H%M%S)}
exec "$root/build/cli/cimarl" launch "$root/configs/launch_cimaddpg_sparse_spread.pbtxt" \
  --workers 1 --out "$run_dir" "$@"
