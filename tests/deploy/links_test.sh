#!/usr/bin/env bash
# deploy/check-links.sh: the repository's Markdown links resolve, and the check finds one that
# does not (a copy of the pages with one planted). Usage: links_test.sh SOURCE_DIR
set -euo pipefail
src=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $1"; exit 1; }

bash "$src/deploy/check-links.sh" "$src" || fail "the repository has broken links (above)"

mkdir -p "$work/docs/sub"
printf '# A\n\n[ok](sub/b.md#part) [web](https://example.org) [here](#a)\n' >"$work/docs/a.md"
printf '# B\n\n[up](../a.md)\n![pic](missing.png)\n' >"$work/docs/sub/b.md"
set +e
out=$(bash "$src/deploy/check-links.sh" "$work" 2>&1)
rc=$?
set -e
[[ $rc -eq 1 ]] || fail "a planted broken link exits $rc, not 1: $out"
[[ "$out" == *"docs/sub/b.md:4: missing.png"* ]] || fail "the broken link is not named: $out"
[[ "$(grep -c ': ' <<<"$out")" -ge 1 && "$out" != *"a.md:3"* ]] || fail "a good link was reported: $out"
echo "PASS"
