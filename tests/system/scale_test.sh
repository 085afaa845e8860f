#!/bin/bash
# Many workers on many simulated hosts (tests/system/sim_hosts.sh: network namespaces on a
# bridge, addresses that exist only inside them): replay and learner on host 0, K workers
# spread over hosts 1..H-1, each role configured by `cimarl dds-config` output alone (written
# on its own host, lease 3 s). Judged by replay's per-worker counts (replay_workers.json), the
# workers' own counters and the learner's (TensorBoard files, `cimarl tb-dump`).
#
#   steady:   every worker's transitions are stored exactly once (stored == published,
#             0 gaps, 0 repeats), every worker acts with weights at most MAX_LAG versions
#             behind the learner's (its reports, policy_lag_max), training proceeds.
#   linkdown: host 2's link goes down for twice the lease and comes back, host 3's never
#             does. Meanwhile host 1's workers and the learner go on; host 2's workers rejoin
#             with current weights and every batch they published is stored or counted as
#             a gap; the run stops cleanly with host 3 still cut off.
#
# Exit 77 (skipped) without root or netns, unless CIMARL_REQUIRE_NETNS=1 (CI).
# Usage: scale_test.sh CIMARL_BINARY CONFIG steady|linkdown [HOSTS WORKERS]
set -u
cimarl=${1:?usage: scale_test.sh CIMARL_BINARY CONFIG steady|linkdown [HOSTS WORKERS]}
config=${2:?usage: scale_test.sh CIMARL_BINARY CONFIG steady|linkdown [HOSTS WORKERS]}
mode=${3:?usage: scale_test.sh CIMARL_BINARY CONFIG steady|linkdown [HOSTS WORKERS]}
hosts=${4:-4}
workers=${5:-8}
lease=3
max_lag=${CIMARL_SCALE_MAX_LAG:-20}
# shellcheck source=tests/system/sim_hosts.sh
source "$(dirname "$0")/sim_hosts.sh"

skip() {
  if [ "${CIMARL_REQUIRE_NETNS:-0}" = 1 ]; then echo "FAIL: $* (CIMARL_REQUIRE_NETNS=1)"; exit 1; fi
  echo "SKIP: $*"; exit 77
}
if [ "$(id -u)" != 0 ]; then skip "needs root to create network namespaces"; fi
if ! ip netns list >/dev/null 2>&1; then skip "'ip netns' is not available"; fi
command -v jq >/dev/null || { echo "FAIL: jq missing (deploy/install-deps.sh)"; exit 1; }
[ "$mode" = steady ] || [ "$mode" = linkdown ] || { echo "FAIL: mode $mode"; exit 1; }
[ "$hosts" -ge 2 ] && [ "$workers" -ge 1 ] || { echo "FAIL: HOSTS >= 2, WORKERS >= 1"; exit 1; }
if [ "$mode" = linkdown ] && [ "$hosts" -lt 4 ]; then echo "FAIL: linkdown needs 4 hosts"; exit 1; fi
unset CYCLONEDDS_URI  # the configurations below, nothing from the environment

tag=$$
sim_claim_domain "$tag" || { echo "FAIL: no free test domain in 20..199"; exit 1; }
domain=$SIM_DOMAIN
run_id=scale-$tag
tmp=$(mktemp -d /tmp/cimarl_scale_XXXXXX)
pids=()
worker_pids=()

cleanup() {
  for p in "${pids[@]}" "${worker_pids[@]}"; do kill -KILL "$p" 2>/dev/null; done
  wait 2>/dev/null
  sim_hosts_remove
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  [ -f "$tmp/run/replay_workers.json" ] && cat "$tmp/run/replay_workers.json"
  for f in "$tmp"/*.log; do echo "--- $f"; tail -8 "$f"; done
  exit 1
}

sim_hosts_create "$hosts" "$tag" || fail "could not create $hosts simulated hosts"
peers=$(IFS=,; echo "${SIM_ADDR[*]}")
# The busiest host runs ceil(K / (H-1)) workers; replay and learner share host 0.
per_host=$(( (workers + hosts - 2) / (hosts - 1) ))
[ "$per_host" -lt 2 ] && per_host=2
for ((h = 0; h < hosts; h++)); do
  sim_run $h "$cimarl" dds-config --interface "${SIM_IF[h]}" --peers "$peers" \
    --max-participants $((per_host + 1)) --lease-duration $lease --domain $domain \
    --out "$tmp/host$h.xml" 2>>"$tmp/dds-config.log" || fail "dds-config on host $h"
done

# Tiny env counts and batches: 2 cores run K + 2 processes.
common=(--domain $domain --run-id $run_id --set rollout.envs=1 --set dds.transitions_per_message=50
        --set train.batch_size=64 --set train.warmup_transitions=400 --set dds.checkpoint_period_s=2)
sim_run 0 timeout 150 "$cimarl" replay "$config" --out "$tmp/run" --dds-config "$tmp/host0.xml" \
  "${common[@]}" >"$tmp/replay.log" 2>&1 &
pids+=($!)
sim_run 0 timeout 150 "$cimarl" learner "$config" --out "$tmp/run" --dds-config "$tmp/host0.xml" \
  "${common[@]}" >"$tmp/learner.log" 2>&1 &
pids+=($!)
host_of=()
for ((k = 0; k < workers; k++)); do
  h=$((1 + k % (hosts - 1)))
  host_of[k]=$h
  sim_run $h timeout 150 "$cimarl" worker "$config" --worker-id $k --out "$tmp/host$h" \
    --dds-config "$tmp/host$h.xml" "${common[@]}" >"$tmp/worker$k.log" 2>&1 &
  worker_pids+=($!)
done

report=$tmp/run/replay_workers.json
# jq over the latest report (rewritten atomically every second); "null" until it exists.
rq() { jq -r "$1" "$report" 2>/dev/null || echo null; }
worker_field() { rq ".workers[] | select(.worker_id == $1) | .$2"; }
# Waits up to $1 s until the jq condition $2 over the report holds.
wait_for() {
  local limit=$1 i
  for ((i = 0; i < limit * 2; i++)); do
    [ "$(rq "$2")" = true ] && return 0
    sleep 0.5
  done
  return 1
}
wait_for 60 "[.workers[] | select(.batches > 0)] | length == $workers" ||
  fail "not every worker's transitions reached replay within 60 s"
wait_for 30 ".batches_served > 0" || fail "the learner was served no batches within 30 s"
echo "all $workers workers stored, learner fed (t=$SECONDS s)"

if [ "$mode" = steady ]; then
  sleep 8
else
  cp "$report" "$tmp/before.json"
  sim_link 2 down || fail "link down"
  sim_link 3 down || fail "link down"
  echo "hosts 2 and 3 cut off (t=$SECONDS s)"
  sleep $((lease + 1))
  cp "$report" "$tmp/lease_over.json"
  sleep $((lease + 1))  # cut off for 2 x (lease + 1) s in all
  cp "$report" "$tmp/outage_end.json"
  sim_link 2 up || fail "link up"
  echo "host 2 back (t=$SECONDS s)"
  # Rejoined: every host-2 worker's stored batches grow past what they were at the end of
  # the outage (found again within 0.8 x lease, then the insert budget lets it publish).
  cond="true"
  for ((k = 0; k < workers; k++)); do
    [ "${host_of[k]}" = 2 ] || continue
    b=$(jq ".workers[] | select(.worker_id == $k) | .batches" "$tmp/outage_end.json")
    cond="$cond and ([.workers[] | select(.worker_id == $k and .batches > $b)] | length == 1)"
  done
  wait_for 30 "$cond" || fail "host 2's workers did not rejoin within 30 s of the link coming back"
  echo "host 2's workers rejoined (t=$SECONDS s)"
  sleep 3
  cp "$report" "$tmp/rejoined.json"
fi

# Stop in order: the workers (host 3's are cut off, they stop by themselves on SIGTERM too),
# then learner and replay, which write their final counts.
# SIGTERM to each cimarl itself, the child of its `timeout` (which would exit 143 if signalled).
for p in "${worker_pids[@]}"; do pkill -TERM -P "$p"; done
for p in "${worker_pids[@]}"; do wait "$p"; done
worker_pids=()
for p in "${pids[@]}"; do pkill -TERM -P "$p"; done
wait "${pids[1]}"; learner_rc=$?
wait "${pids[0]}"; replay_rc=$?
pids=()
[ "$learner_rc" = 0 ] && [ "$replay_rc" = 0 ] || fail "learner/replay exit codes $learner_rc/$replay_rc"
echo "stopped (t=$SECONDS s)"

# The last value (or the maximum) of a scalar in a role's TensorBoard events.
tb_scalar() {
  local file
  file=$(ls "$1"/events.out.tfevents.* 2>/dev/null | tail -1)
  [ -n "$file" ] || { echo -1; return; }
  "$cimarl" tb-dump "$file" | awk -v t="$2" -v m="${3:-last}" '
    $2 == t { if (!n || m != "max" || $3 + 0 > v + 0) v = $3; n++ }
    END { if (n) printf "%d\n", v; else print -1 }'
}
updates=$(tb_scalar "$tmp/run/tb/learner" system/updates)
learner_version=$(tb_scalar "$tmp/run/tb/learner" system/policy_version)
lag_max=$(tb_scalar "$tmp/run/tb/learner" system/policy_lag_max max)
lag_p50=$(tb_scalar "$tmp/run/tb/learner" system/policy_lag_p50 max)
ldrops=$(tb_scalar "$tmp/run/tb/learner" system/learner_drops)
stored=$(rq .transitions_stored)
echo "learner: updates=$updates version=$learner_version policy_lag max=$lag_max (p50 at most $lag_p50)" \
     "drops=$ldrops; replay: stored=$stored gaps=$(rq .transition_gaps) dropped=$(rq .dropped)"
[ "$updates" -gt 0 ] || fail "no updates"
[ "$ldrops" = 0 ] && [ "$(rq .dropped)" = 0 ] || fail "messages dropped"
[ "$(rq '[.workers[].transitions] | add')" = "$stored" ] || fail "per-worker transitions do not add up to $stored"
[ "$(rq '.workers | length')" = "$workers" ] || fail "replay knows $(rq '.workers | length') workers, not $workers"
grep -q "configuration file '$tmp/host1.xml'" "$tmp/worker0.log" || fail "worker 0 did not use host 1's configuration"

for ((k = 0; k < workers; k++)); do
  h=${host_of[k]}
  tb=$tmp/host$h/tb/worker$k
  published=$(tb_scalar "$tb" system/transitions_published)
  messages=$(tb_scalar "$tb" system/messages_published)
  version=$(tb_scalar "$tb" system/policy_version)
  wdrops=$(tb_scalar "$tb" system/worker_drops)
  s_trans=$(worker_field $k transitions)
  s_batches=$(worker_field $k batches)
  s_gaps=$(worker_field $k gaps)
  s_repeats=$(worker_field $k repeats)
  s_restarts=$(worker_field $k restarts)
  echo "worker $k (host $h): published $published in $messages batches, version $version;" \
       "stored $s_trans in $s_batches batches, gaps $s_gaps, repeats $s_repeats"
  [ "$wdrops" = 0 ] || fail "worker $k dropped messages"
  [ "$s_repeats" = 0 ] && [ "$s_restarts" = 0 ] || fail "worker $k: repeats or restarts"
  [ "$version" -gt 0 ] || fail "no weights reached worker $k"
  if [ "$mode" = steady ] || [ "$h" = 1 ]; then
    [ "$s_gaps" = 0 ] || fail "worker $k: $s_gaps batches lost on a healthy link"
    [ "$s_trans" = "$published" ] && [ "$s_batches" = "$messages" ] ||
      fail "worker $k: published $published/$messages, stored $s_trans/$s_batches"
  elif [ "$h" = 2 ]; then
    # Cut off and back: each published batch is stored, or counted as a gap.
    [ $((s_batches + s_gaps)) = "$messages" ] ||
      fail "worker $k: $messages batches published, $s_batches stored + $s_gaps gaps"
  else
    # Never back: what it wrote into the void after the cut is lost with no later batch to
    # reveal it; nothing is stored twice or made up.
    [ "$s_batches" -le "$messages" ] && [ "$s_trans" -le "$published" ] ||
      fail "worker $k: stored more than it published"
  fi
done

if [ "$mode" = steady ]; then
  [ "$lag_max" -le "$max_lag" ] || fail "policy lag $lag_max above $max_lag"
else
  # Nothing else stalled while hosts 2 and 3 were cut off, also after their lease expired.
  for pair in "before outage_end" "lease_over outage_end"; do
    read -r a b <<<"$pair"
    for ((k = 0; k < workers; k++)); do
      [ "${host_of[k]}" = 1 ] || continue
      ta=$(jq ".workers[] | select(.worker_id == $k) | .transitions" "$tmp/$a.json")
      tb=$(jq ".workers[] | select(.worker_id == $k) | .transitions" "$tmp/$b.json")
      [ "$tb" -gt "$ta" ] || fail "worker $k (host 1) stalled between $a and $b: $ta -> $tb"
    done
    sa=$(jq .batches_served "$tmp/$a.json")
    sb=$(jq .batches_served "$tmp/$b.json")
    [ "$sb" -gt "$sa" ] || fail "the learner was fed nothing between $a and $b: $sa -> $sb"
  done
  # Rejoined with current weights: host 2's latest batches acted with a version close to that
  # of host 1's (the learner's version then, minus their own small lag).
  newest=$(jq '[.workers[] | .policy_version] | max' "$tmp/rejoined.json")
  for ((k = 0; k < workers; k++)); do
    [ "${host_of[k]}" = 2 ] || continue
    v_out=$(jq ".workers[] | select(.worker_id == $k) | .policy_version" "$tmp/outage_end.json")
    v_back=$(jq ".workers[] | select(.worker_id == $k) | .policy_version" "$tmp/rejoined.json")
    echo "worker $k (host 2): acting version $v_out when cut off, $v_back after rejoining (newest $newest)"
    [ "$v_back" -gt "$v_out" ] || fail "worker $k acts with the weights it had before the outage"
    [ $((newest - v_back)) -le "$max_lag" ] || fail "worker $k rejoined $((newest - v_back)) versions behind"
  done
fi
echo "PASS"
exit 0
