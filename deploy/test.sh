#!/usr/bin/env bash
# Quick start, command 2: installs what is missing, builds, and runs the whole test suite.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
CIMARL_BUILD_FUZZ=1 bash "$root/deploy/build.sh"  # the fuzz build too, for fuzz.smoke
cd "$root/build"
ctest --output-on-failure -j "${CIMARL_TEST_JOBS:-2}" --timeout 600
