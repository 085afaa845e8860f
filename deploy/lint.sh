#!/usr/bin/env bash
# Lint: clang-format over every tracked C/C++ source (.clang-format in the root).
#   bash deploy/lint.sh          # check; exit 1 and list files that need formatting
#   bash deploy/lint.sh --fix    # format them in place
#   bash deploy/lint.sh --tidy   # clang-tidy instead (deploy/tidy.sh); needs ./build
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
mapfile -t files < <(git ls-files '*.cc' '*.h')
case "${1:-}" in
  --fix) clang-format -i "${files[@]}"; echo "lint: formatted ${#files[@]} files" ;;
  --tidy) exec bash "$root/deploy/tidy.sh" "$root/build" ;;
  *)
    # One clang-format call over all files; its diagnostics name the files to fix.
    if ! report=$(clang-format --dry-run --Werror "${files[@]}" 2>&1); then
      printf 'lint: not clang-formatted (run bash deploy/lint.sh --fix):\n'
      grep -oE '^[^:]+:[0-9]+:[0-9]+: (error|warning)' <<<"$report" | cut -d: -f1 | sort -u |
        sed 's/^/  /'
      exit 1
    fi
    echo "lint: ${#files[@]} files clang-formatted" ;;
esac
