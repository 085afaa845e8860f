#!/usr/bin/env bash
# deploy/make-security.sh writes nothing through a planted symbolic link and refuses folders
# that are links, not the caller's, or writable by others (issue 19, section 2).
# Usage: tests/deploy/make_security_test.sh SOURCE_DIR
set -euo pipefail
src=$1
script="$src/deploy/make-security.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
# refused CASE ARGS...: the script fails and its message has CASE.
refused() {
  local expect=$1
  shift
  if out=$(bash "$script" "$@" --roles worker 2>&1); then fail "accepted: $* ($out)"; fi
  grep -qF -- "$expect" <<<"$out" || fail "'$expect' not in: $out"
}

echo "victim" >"$work/victim.txt"
bash "$script" "$work/sec" --roles worker >/dev/null || fail "a fresh DIR was refused"
[ "$(stat -c %a "$work/sec/worker/key.pem")" = 600 ] || fail "key not 0600"

# A key planted as a link into another file: --force refuses, the file is untouched.
rm "$work/sec/worker/key.pem"
ln -s "$work/victim.txt" "$work/sec/worker/key.pem"
refused "$work/sec/worker/key.pem is a symbolic link" "$work/sec" --force
[ "$(cat "$work/victim.txt")" = victim ] || fail "victim.txt was written through the link"
rm "$work/sec/worker/key.pem"

# A role folder that is a link.
mv "$work/sec/worker" "$work/elsewhere"
ln -s "$work/elsewhere" "$work/sec/worker"
refused "$work/sec/worker is a symbolic link" "$work/sec" --force
rm "$work/sec/worker"

# DIR itself a link; DIR writable by others.
ln -s "$work/sec" "$work/link"
refused "$work/link is a symbolic link" "$work/link"
mkdir -m 0777 "$work/open"
chmod 0777 "$work/open"
refused "$work/open is writable by group or others (mode 777)" "$work/open"

# Not the caller's (only root can hand a folder to another user).
if [ "$(id -u)" = 0 ] && id nobody >/dev/null 2>&1; then
  mkdir -m 0700 "$work/theirs"
  chown nobody "$work/theirs"
  refused "is owned by uid $(id -u nobody), not by you" "$work/theirs"
fi

# --force over the caller's own, clean DIR still works.
bash "$script" "$work/sec" --roles worker --force >/dev/null || fail "--force over own DIR refused"
echo "make_security_test: ok"
