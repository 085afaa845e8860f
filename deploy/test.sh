#!/usr/bin/env bash
# Quick start, command 2: installs what is missing, builds, and runs the whole test suite.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
CIMARL_BUILD_FUZZ=1 bash "$root/deploy/build.sh"  # the fuzz build too, for fuzz.smoke
cd "$root/build"
status=0
ctest --output-on-failure -j "${CIMARL_TEST_JOBS:-2}" --timeout 600 || status=$?
# clang-tidy over every source directory, warnings as errors (.clang-tidy; about 10 minutes
# of 2 cores), after the suite so that one run reports both.
bash "$root/deploy/tidy.sh" "$root/build" || status=1
exit "$status"
