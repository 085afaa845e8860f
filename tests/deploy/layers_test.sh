#!/usr/bin/env bash
# deploy/check-layers.sh: the repository keeps its layers, and the check finds an include
# that goes the wrong way (a copy of the tree with one planted). Usage: layers_test.sh SOURCE_DIR
set -euo pipefail
src=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $1"; exit 1; }

bash "$src/deploy/check-layers.sh" "$src" || fail "the repository breaks its layers (above)"

# The layer directories' sources only, then four includes against the layers: the learner
# in replay/, the DDS transport in learner/, the driver in learner/, distributed/ in ros2/.
for d in common nn sim replay actor learner driver distributed ros2; do
  (cd "$src" && find "$d" -type f \( -name '*.h' -o -name '*.cc' \) -print0 |
     xargs -0 cp --parents -t "$work")
done
bash "$src/deploy/check-layers.sh" "$work" >/dev/null || fail "the copy is not clean"
plant() {  # FILE INCLUDE: before the file's first project include; prints its line
  sed -i "0,/^#include \"[a-z]/s||#include \"$2\"\n&|" "$work/$1"
  grep -n "^#include \"$2\"" "$work/$1" | head -1 | cut -d: -f1
}
line1=$(plant replay/replay_buffer.cc learner/algorithm.h)
line2=$(plant learner/evaluate.cc common/dds/participant.h)
line3=$(plant learner/checkpoint.cc driver/training_driver.h)
line4=$(plant ros2/topics.cc distributed/service_context.h)  # ros2/ is beside distributed/
[[ -n $line1 && -n $line2 && -n $line3 && -n $line4 ]] || fail "includes not planted"
set +e
out=$(bash "$src/deploy/check-layers.sh" "$work" 2>&1)
rc=$?
set -e
[[ $rc -eq 1 ]] || fail "planted includes exit $rc, not 1: $out"
grep -qx "replay/replay_buffer.cc:$line1: replay may not include learner/" <<<"$out" ||
  fail "the learner in replay/ is not named: $out"
grep -qx "learner/evaluate.cc:$line2: learner may not include common/dds/" <<<"$out" ||
  fail "the DDS transport in learner/ is not named: $out"
grep -qx "learner/checkpoint.cc:$line3: learner may not include driver/" <<<"$out" ||
  fail "the driver in learner/ is not named: $out"
grep -qx "ros2/topics.cc:$line4: ros2 may not include distributed/" <<<"$out" ||
  fail "distributed/ in ros2/ is not named: $out"
[[ $(grep -c 'may not include' <<<"$out") -eq 4 ]] || fail "more than the planted ones: $out"
echo "PASS"
