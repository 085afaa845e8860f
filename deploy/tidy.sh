#!/usr/bin/env bash
# clang-tidy over every C++ source the build compiles in the project's directories (common/,
# nn/, sim/, replay/, actor/, learner/, driver/, distributed/, ros2/, cli/, tests/, bench/; generated code
# under build/ is left out), with the checks of .clang-tidy (the kept ones, and why the others
# are off) and warnings as errors. deploy/test.sh runs it after the test suite.
#   bash deploy/tidy.sh [BUILD_DIR]   (default: ./build; needs its compile_commands.json)
# CIMARL_TIDY_JOBS: parallel clang-tidy processes (default 2). Prints the findings and the time
# taken; exit 1 on any finding, 2 if it cannot run. The libFuzzer targets (tests/fuzz/) are
# compiled only in the fuzz build and are not in BUILD_DIR's database.
set -euo pipefail
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then
  sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
db=$build/compile_commands.json
[[ -f $db ]] || { echo "tidy: $db: missing (configure the build first)" >&2; exit 2; }
runner=$(command -v run-clang-tidy-14 || command -v run-clang-tidy || true)
tidy=$(command -v clang-tidy-14 || command -v clang-tidy || true)
[[ -n $runner && -n $tidy ]] || {
  echo "tidy: run-clang-tidy and clang-tidy not found (package clang-tidy, deploy/install-deps.sh)" >&2
  exit 2
}
log=$(mktemp)
trap 'rm -f "$log"' EXIT
start=$SECONDS
status=0
# The build's own flags are GCC's: clang leaves the ones it does not know alone.
"$runner" -j "${CIMARL_TIDY_JOBS:-2}" -p "$build" -clang-tidy-binary "$tidy" -quiet \
  -extra-arg=-Wno-unknown-warning-option \
  -header-filter "^$root/(common|nn|sim|replay|actor|learner|driver|distributed|ros2|cli|tests|bench)/" \
  "^$root/(common|nn|sim|replay|actor|learner|driver|distributed|ros2|cli|tests|bench)/" >"$log" 2>&1 ||
  status=$?
files=$(grep -cE "^[^ ]*clang-tidy[^ ]* " "$log" || true)
# Each finding once (a header's findings come with every file that includes it).
findings=$(sed 's/\x1b\[[0-9;]*m//g' "$log" | grep -E '^[^ ]+:[0-9]+:[0-9]+: (warning|error):' |
             sed "s|^$root/||" | sort -u || true)
elapsed=$((SECONDS - start))
if [[ $status != 0 || -n $findings ]]; then
  if [[ -n $findings ]]; then
    echo "$findings"
    echo "tidy: $(wc -l <<<"$findings") finding(s) in $files files (${elapsed} s; checks: .clang-tidy)" >&2
  else
    tail -n 30 "$log" >&2
    echo "tidy: clang-tidy failed (${elapsed} s)" >&2
  fi
  exit 1
fi
echo "tidy: $files files, no finding (${elapsed} s, $(basename "$runner") -j ${CIMARL_TIDY_JOBS:-2})"
