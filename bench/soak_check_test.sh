#!/usr/bin/env bash
# soak_check on made-up records: a clean soak passes, and each broken promise (gaps on a
# healthy stretch, memory growth, no progress after a kill, a replay kill without its
# snapshot) is reported by name with exit code 1.
# Usage: soak_check_test.sh SOAK_CHECK_BINARY
set -u
check=${1:?usage: soak_check_test.sh SOAK_CHECK_BINARY}
root=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d /tmp/cimarl_soak_check_XXXXXX)
trap 'rm -rf "$tmp"' EXIT
failures=0

# make NAME GAP_AT MEM_GROWTH_KB STALL_FROM: 200 status lines (one a second); gaps rise at
# line GAP_AT (0: never); RSS grows by MEM_GROWTH_KB a sample; updates stop at STALL_FROM.
make() {
  local d=$tmp/$1 gap_at=$2 growth=$3 stall=$4 i gaps updates
  mkdir -p "$d/run" "$d/rec"
  cp "$root/configs/launch_cimaddpg_sparse_spread.pbtxt" "$d/run/config.pbtxt"
  : >"$d/run/status.jsonl"
  echo "time_s,role,pid,rss_kb" >"$d/rec/memory.csv"
  for i in $(seq 0 199); do
    gaps=0; [ "$gap_at" -gt 0 ] && [ "$i" -ge "$gap_at" ] && gaps=3
    updates=$((i * 10)); [ "$i" -ge "$stall" ] && updates=$((stall * 10))
    echo "{\"time_s\": $i.5, \"updates\": $updates, \"env_steps\": $((i * 1000)), \"transitions_stored\": $((i * 900)), \"transition_gaps\": $gaps, \"transitions_published\": $((i * 1000)), \"worker_restarts\": 0, \"replay_restarts\": 0, \"learner_restarts\": 0, \"pids\": {\"replay\": 10, \"learner\": 11, \"workers\": [12]}}" >>"$d/run/status.jsonl"
    echo "$i.5,replay,10,$((500000 + i * growth))" >>"$d/rec/memory.csv"
  done
  : >"$d/rec/events.jsonl"
}
expect() {  # expect NAME CODE TEXT
  local out code
  out=$("$check" --run "$tmp/$1/run" --soak "$tmp/$1/rec" --warmup 10 2>&1); code=$?
  if [ "$code" != "$2" ] || ! grep -q -- "$3" <<<"$out"; then
    echo "FAIL: $1: expected exit $2 and '$3', got exit $code:"; echo "$out"; failures=$((failures + 1))
  else
    echo "ok: $1 ($3)"
  fi
}

make clean 0 0 1000
expect clean 0 "soak: PASS"

make gaps 120 0 1000
expect gaps 1 "FAIL gaps: transition_gaps rose from 0 to 3 at 120.5"

make memory 0 2000 1000
expect memory 1 "FAIL memory: replay grew"

make stall 0 0 50
echo '{"role": "worker0", "pid": 12, "line": 60}' >"$tmp/stall/rec/events.jsonl"
expect stall 1 "FAIL progress: updates or env steps did not rise within 90.* of kill 0 (worker0)"

make nosnap 0 0 1000
echo '{"role": "replay", "pid": 10, "line": 60}' >"$tmp/nosnap/rec/events.jsonl"
expect nosnap 1 "FAIL replay kill 0: no snapshot copy recorded"

# A gap right after that replay kill is the kill's, not a healthy stretch's.
make explained 70 0 1000
echo '{"role": "replay", "pid": 10, "line": 60}' >"$tmp/explained/rec/events.jsonl"
out=$("$check" --run "$tmp/explained/run" --soak "$tmp/explained/rec" --warmup 10 2>&1)
if grep -q "FAIL gaps" <<<"$out"; then echo "FAIL: explained: $out"; failures=$((failures + 1)); else echo "ok: explained"; fi

exit $((failures > 0))
