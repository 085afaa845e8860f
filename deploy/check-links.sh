#!/usr/bin/env bash
# Every relative link of the project's Markdown pages (README.md, docs/, deploy/, tests/,
# bench/) points to a file or folder that exists. Web links (http, https, mailto) and
# in-page anchors are not followed; "page.md#anchor" is checked for page.md.
#
# Usage: deploy/check-links.sh [ROOT]   (default: the repository this script is in)
# Prints every broken link as FILE:LINE: TARGET, and exits 1 if there is one.
set -euo pipefail

if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then
  sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
root="${1:-$(cd "$(dirname "$0")/.." && pwd)}"
[[ -d "$root" ]] || { echo "check-links: $root: no such directory" >&2; exit 2; }

bad=0
pages=0
while IFS= read -r -d '' page; do
  pages=$((pages + 1))
  dir="$(dirname "$page")"
  # LINE:](TARGET) for every inline link or image.
  while IFS=: read -r line target; do
    target="${target#](}"
    target="${target%)}"
    target="${target%% *}"  # a title after the target
    case "$target" in
      http://* | https://* | mailto:* | '#'* | '') continue ;;
    esac
    path="${target%%#*}"
    if [[ ! -e "$dir/$path" ]]; then
      echo "${page#"$root"/}:$line: $target"
      bad=$((bad + 1))
    fi
  done < <(grep -noE '\]\([^)]+\)' "$page" || true)
done < <(find "$root" \( -path "$root/build*" -o -path "$root/.git" -o -name node_modules \) -prune -o \
              -type f -name '*.md' -print0)

if ((bad > 0)); then
  echo "check-links: $bad broken link(s) in $pages pages" >&2
  exit 1
fi
echo "check-links: $pages pages, every relative link resolves"
