#!/bin/bash
# Two network namespaces joined by a veth pair (addresses that exist only inside them):
# a worker in one, replay and learner in the other, unicast peers written by
# `cimarl dds-config`. Training must proceed, judged by the counters the roles record in
# their TensorBoard files (`cimarl tb-dump`): the learner's updates (batches of transitions
# that crossed the veth), the episodes the worker reported over it, and the weight version
# that reached the worker. The namespaces are removed afterwards, always. Exit 77 (skipped)
# without root or netns, unless CIMARL_REQUIRE_NETNS=1 (CI): then that is a failure.
# Usage: netns_test.sh CIMARL_BINARY CONFIG
set -u
cimarl=${1:?usage: netns_test.sh CIMARL_BINARY CONFIG}
config=${2:?usage: netns_test.sh CIMARL_BINARY CONFIG}

skip() {
  if [ "${CIMARL_REQUIRE_NETNS:-0}" = 1 ]; then echo "FAIL: $* (CIMARL_REQUIRE_NETNS=1)"; exit 1; fi
  echo "SKIP: $*"; exit 77
}
if [ "$(id -u)" != 0 ]; then skip "needs root to create network namespaces"; fi
if ! ip netns list >/dev/null 2>&1; then skip "'ip netns' is not available"; fi
unset CYCLONEDDS_URI  # the configurations below, nothing from the environment

tag=$$
ns_a=cimarl_a_$tag
ns_b=cimarl_b_$tag
veth_a=cva$tag
veth_b=cvb$tag
addr_a=10.231.0.1
addr_b=10.231.0.2
# A test domain claimed as tests/support/test_domains.h does: a lock held while this runs.
. "$(dirname "$0")/../support/claim_domain.sh"
claim_domain "$tag"
[ -n "$domain" ] || { echo "FAIL: no free test domain in 20..199"; exit 1; }
run_id=netns-$tag
tmp=$(mktemp -d /tmp/cimarl_netns_XXXXXX)
pids=()

cleanup() {
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null; done
  wait 2>/dev/null
  ip netns del "$ns_a" 2>/dev/null
  ip netns del "$ns_b" 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; for f in "$tmp"/*.log; do echo "--- $f"; tail -20 "$f"; done; exit 1; }

ip netns add "$ns_a" || fail "ip netns add $ns_a"
ip netns add "$ns_b" || fail "ip netns add $ns_b"
ip link add "$veth_a" netns "$ns_a" type veth peer name "$veth_b" netns "$ns_b" || fail "veth"
ip -n "$ns_a" addr add $addr_a/24 dev "$veth_a"
ip -n "$ns_b" addr add $addr_b/24 dev "$veth_b"
for ns in "$ns_a" "$ns_b"; do ip -n "$ns" link set lo up; done
ip -n "$ns_a" link set "$veth_a" up
ip -n "$ns_b" link set "$veth_b" up

"$cimarl" dds-config --interface "$veth_a" --peers $addr_a,$addr_b --max-participants 8 \
  --out "$tmp/a.xml" || fail "dds-config a"
"$cimarl" dds-config --interface "$veth_b" --peers $addr_a,$addr_b --max-participants 8 \
  --out "$tmp/b.xml" || fail "dds-config b"

common=(--domain $domain --run-id $run_id --set train.batch_size=128
        --set train.warmup_transitions=500 --set dds.checkpoint_period_s=1)
ip netns exec "$ns_b" timeout 90 "$cimarl" replay "$config" --out "$tmp/run" \
  --dds-config "$tmp/b.xml" "${common[@]}" >"$tmp/replay.log" 2>&1 &
pids+=($!)
ip netns exec "$ns_b" timeout 90 "$cimarl" learner "$config" --out "$tmp/run" \
  --dds-config "$tmp/b.xml" "${common[@]}" >"$tmp/learner.log" 2>&1 &
pids+=($!)
ip netns exec "$ns_a" timeout 90 "$cimarl" worker "$config" --worker-id 0 --out "$tmp/wrun" \
  --dds-config "$tmp/a.xml" "${common[@]}" >"$tmp/worker.log" 2>&1 &
pids+=($!)

# The learner checkpoints only after update rounds: a checkpoint means training proceeds.
for _ in $(seq 1 60); do
  ls "$tmp/run/checkpoints/"ckpt-*.pb >/dev/null 2>&1 && break
  sleep 1
done
ls "$tmp/run/checkpoints/"ckpt-*.pb >/dev/null 2>&1 || fail "no checkpoint within 60 s"
sleep 2
# Stop in order: the worker, then learner and replay (which log their final counts).
kill -TERM "${pids[2]}"; wait "${pids[2]}"
kill -TERM "${pids[1]}" "${pids[0]}"; wait "${pids[1]}" "${pids[0]}"

# The last value of a scalar in a role's TensorBoard events.
scalar() {
  local file
  file=$(ls "$1"/events.out.tfevents.* 2>/dev/null | tail -1)
  [ -n "$file" ] || { echo -1; return; }
  "$cimarl" tb-dump "$file" | awk -v t="$2" '$2 == t { v = $3 } END { printf "%d\n", v }'
}
updates=$(scalar "$tmp/run/tb/learner" system/updates)
episodes=$(scalar "$tmp/run/tb/learner" system/episodes)
replay_size=$(scalar "$tmp/run/tb/learner" system/replay_size)
version=$(scalar "$tmp/wrun/tb/worker0" system/policy_version)
wdrops=$(scalar "$tmp/wrun/tb/worker0" system/worker_drops)
ldrops=$(scalar "$tmp/run/tb/learner" system/learner_drops)
echo "netns: updates=$updates episodes=$episodes replay_size=$replay_size worker_version=$version drops=$wdrops/$ldrops"
[ "$updates" -gt 0 ] || fail "no updates"
[ "$episodes" -gt 0 ] || fail "the learner saw no worker episodes"
[ "$replay_size" -gt 0 ] || fail "replay stored nothing"
[ "$version" -gt 0 ] || fail "no weights reached the worker"
[ "$wdrops" = 0 ] && [ "$ldrops" = 0 ] || fail "messages dropped"
grep -q "configuration file '$tmp/a.xml'" "$tmp/worker.log" || fail "worker did not use the netns configuration"
echo "PASS"
exit 0
