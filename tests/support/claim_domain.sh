# Sourced by shell tests and benches: claims a DDS test domain the way
# tests/support/test_domains.h does (an flock on /tmp/cimarl-test-domains/<d>.lock held on
# file descriptor 9 for as long as the shell runs) and sets $domain. Domains 20..199;
# the search starts at an offset from $1 (e.g. the shell's pid) so that parallel runs spread.
claim_domain() {
  local start=${1:-$$} lock_dir=/tmp/cimarl-test-domains i d
  mkdir -p "$lock_dir" && chmod 1777 "$lock_dir" 2>/dev/null
  domain=
  for i in $(seq 0 179); do
    d=$((20 + (start + i) % 180))
    exec 9>>"$lock_dir/$d.lock" 2>/dev/null || continue
    if flock -n 9; then domain=$d; return 0; fi
    exec 9>&-
  done
  return 1
}
