#!/usr/bin/env bash
# The project's layers go one way (README.md, "Layout"): a directory
# includes only its own headers and those of the layers below it.
#
#   common            common/ (not common/dds/)
#   common/dds        common/, idl/ (the DDS transport)
#   nn, sim, replay   common/ and themselves
#   actor             + nn, sim, replay
#   learner           + actor
#   driver            + learner (what drives an algorithm: schedule, files, resume)
#   distributed       + driver, common/dds, idl
#   ros2              + learner, common/dds, idl (beside distributed/: ROS 2 robots)
#   cli, tests, bench anything
#
# So only distributed/, ros2/ (and cli/) touch DDS.
#
# Usage: deploy/check-layers.sh [ROOT]   (default: the repository this script is in)
# Prints every include that goes the wrong way as FILE:LINE: DIR may not include PREFIX/,
# and exits 1 if there is one.
set -euo pipefail

if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then
  sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
root="${1:-$(cd "$(dirname "$0")/.." && pwd)}"
[[ -d "$root" ]] || { echo "check-layers: $root: no such directory" >&2; exit 2; }

# allowed[DIR] = the top-level directories DIR's sources may include from.
declare -A allowed=(
  [common]="common"
  [common/dds]="common common/dds idl"
  [nn]="common nn"
  [sim]="common sim"
  [replay]="common replay"
  [actor]="common nn sim replay actor"
  [learner]="common nn sim replay actor learner"
  [driver]="common nn sim replay actor learner driver"
  [distributed]="common common/dds idl nn sim replay actor learner driver distributed"
  [ros2]="common common/dds idl nn sim replay actor learner ros2"
)

bad=0
checked=0
for dir in "${!allowed[@]}"; do
  [[ -d "$root/$dir" ]] || { echo "check-layers: $root/$dir: missing" >&2; exit 2; }
  # common/ is checked without common/dds, which has its own rule.
  prune=()
  [[ "$dir" == common ]] && prune=(-path "$root/common/dds" -prune -o)
  while IFS= read -r -d '' file; do
    checked=$((checked + 1))
    while IFS=: read -r line prefix; do
      [[ " ${allowed[$dir]} " == *" $prefix "* ]] && continue
      echo "${file#"$root"/}:$line: $dir may not include $prefix/"
      bad=$((bad + 1))
    # LINE:PREFIX, the prefix being the top directory, or common/dds.
    done < <(grep -noE '^[[:space:]]*#[[:space:]]*include[[:space:]]*"[a-z_0-9]+/([a-z_0-9]+/)?' "$file" |
               sed -E 's/^([0-9]+):.*"(common\/dds|[a-z_0-9]+)\/.*$/\1:\2/')
  done < <(find "$root/$dir" "${prune[@]}" -type f \( -name '*.h' -o -name '*.cc' \) -print0)
done

if ((bad > 0)); then
  echo "check-layers: $bad include(s) against the layers in $checked files" >&2
  exit 1
fi
echo "check-layers: $checked files, every include within its layer"
