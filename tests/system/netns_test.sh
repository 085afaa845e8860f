#!/bin/bash
# Two network namespaces joined by a veth pair (addresses that exist only inside them):
# a worker in one, replay and learner in the other, unicast peers written by
# `cimarl dds-config`. Training must proceed (transitions stored > 0, updates > 0).
# The namespaces are removed afterwards, always. Exit 77 (skipped) without root or netns.
# Usage: netns_test.sh CIMARL_BINARY CONFIG
set -u
cimarl=${1:?usage: netns_test.sh CIMARL_BINARY CONFIG}
config=${2:?usage: netns_test.sh CIMARL_BINARY CONFIG}

if [ "$(id -u)" != 0 ]; then echo "SKIP: needs root to create network namespaces"; exit 77; fi
if ! ip netns list >/dev/null 2>&1; then echo "SKIP: 'ip netns' is not available"; exit 77; fi

tag=$$
ns_a=cimarl_a_$tag
ns_b=cimarl_b_$tag
veth_a=cva$tag
veth_b=cvb$tag
addr_a=10.231.0.1
addr_b=10.231.0.2
domain=$((140 + tag % 10))  # system gtests use 40..139, tests/dds 150..200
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
ip netns exec "$ns_a" timeout 90 "$cimarl" worker "$config" --worker-id 0 \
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

stored=$(sed -n 's/.*replay: stopped with \([0-9]*\) transitions stored.*/\1/p' "$tmp/replay.log")
gaps=$(sed -n 's/.*transitions stored, \([0-9]*\) gaps.*/\1/p' "$tmp/replay.log")
updates=$(sed -n 's/.*learner: stopped after \([0-9]*\) updates.*/\1/p' "$tmp/learner.log")
echo "netns: stored=$stored gaps=$gaps updates=$updates"
[ -n "$stored" ] && [ "$stored" -gt 0 ] || fail "no transitions stored"
[ -n "$updates" ] && [ "$updates" -gt 0 ] || fail "no updates"
[ "$gaps" = 0 ] || fail "gaps: $gaps"
grep -q "configuration file '$tmp/a.xml'" "$tmp/worker.log" || fail "worker did not use the netns configuration"
echo "PASS"
exit 0
