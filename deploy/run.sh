#!/usr/bin/env bash
# Quick start, command 1: installs what is missing, builds, and runs the main job.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/deploy/build.sh"
exec "$root/build/cli/cimarl" demo "$@"
