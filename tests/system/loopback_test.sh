#!/bin/bash
# "Bound to loopback" at the socket level (issue 19, 1): `cimarl launch` with the built-in
# loopback configuration runs inside network namespace A, which also has a veth to namespace
# B (addresses that exist only inside the two; both removed afterwards, always). Then:
#  - every UDP socket of every role (launch, replay, learner, worker) is bound to a loopback
#    address or to the device lo (`ss -uanp` shows %lo);
#  - malformed RTPS datagrams sent from B to A's veth address, at every port the roles
#    listen on, reach no role: nothing of them in any role's log (they carry a marker that
#    Cyclone would print), no drop counted in status.jsonl; the kernel of A counted them as
#    arriving for no socket (Udp NoPorts);
#  - the same flood over loopback (the control: Cyclone does parse it) writes a bounded number
#    of lines, then one line that counts the rest (rate limit), and the role logs are rotated
#    at --log-max-mb (<log>.1), so the flood cannot fill the disk.
# Exit 77 (skipped) without root or netns, unless CIMARL_REQUIRE_NETNS=1 (CI): a failure then.
# Usage: loopback_test.sh CIMARL_BINARY CONFIG
set -u
cimarl=${1:?usage: loopback_test.sh CIMARL_BINARY CONFIG}
config=${2:?usage: loopback_test.sh CIMARL_BINARY CONFIG}

skip() {
  if [ "${CIMARL_REQUIRE_NETNS:-0}" = 1 ]; then echo "FAIL: $* (CIMARL_REQUIRE_NETNS=1)"; exit 1; fi
  echo "SKIP: $*"; exit 77
}
if [ "$(id -u)" != 0 ]; then skip "needs root to create network namespaces"; fi
if ! ip netns list >/dev/null 2>&1; then skip "'ip netns' is not available"; fi
command -v python3 >/dev/null || skip "python3 (the datagram sender) is missing"
unset CYCLONEDDS_URI  # the built-in configuration, nothing from the environment

tag=$$
ns_a=cimarl_lba_$tag
ns_b=cimarl_lbb_$tag
veth_a=cla$tag
veth_b=clb$tag
addr_a=10.234.0.1
addr_b=10.234.0.2
. "$(dirname "$0")/../support/claim_domain.sh"
claim_domain "$tag"
[ -n "$domain" ] || { echo "FAIL: no free test domain in 20..199"; exit 1; }
tmp=$(mktemp -d /tmp/cimarl_loopback_XXXXXX)
run=$tmp/run
launch_pid=

cleanup() {
  # `timeout` leads the process group of launch; launch's children die with it (PDEATHSIG).
  [ -n "$launch_pid" ] && kill -KILL -- -"$launch_pid" 2>/dev/null
  wait 2>/dev/null
  ip netns del "$ns_a" 2>/dev/null
  ip netns del "$ns_b" 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in "$tmp"/launch.out "$run"/logs/*; do [ -f "$f" ] && { echo "--- $f"; tail -15 "$f"; }; done
  exit 1
}

ip netns add "$ns_a" || fail "ip netns add $ns_a"
ip netns add "$ns_b" || fail "ip netns add $ns_b"
ip link add "$veth_a" netns "$ns_a" type veth peer name "$veth_b" netns "$ns_b" || fail "veth"
ip -n "$ns_a" addr add $addr_a/24 dev "$veth_a"
ip -n "$ns_b" addr add $addr_b/24 dev "$veth_b"
for ns in "$ns_a" "$ns_b"; do ip -n "$ns" link set lo up; done
ip -n "$ns_a" link set "$veth_a" up
ip -n "$ns_b" link set "$veth_b" up

# Bounded in time: killed after 150 s whatever happens here. `ip netns exec` execs `timeout`,
# which makes its own process group: $launch_pid is its id.
ip netns exec "$ns_a" timeout -s KILL 150 "$cimarl" launch "$config" --workers 1 \
  --domain "$domain" --out "$run" --episodes 100000000 --eval-episodes 1 --no-progress \
  --max-participants 8 --log-max-mb 0.004 --set train.batch_size=64 \
  --set train.warmup_transitions=200 --set dds.status_period_ms=100 \
  >"$tmp/launch.out" 2>&1 &
launch_pid=$!

last_status() { tail -n 1 "$run/status.jsonl" 2>/dev/null; }
json_get() {  # json_get KEY.PATH < line
  python3 -c 'import json,sys
v = json.loads(sys.stdin.read() or "null")
for k in sys.argv[1].split("."): v = v[k] if isinstance(v, dict) else None
print(json.dumps(v))' "$1"
}
for _ in $(seq 600); do
  u=$(last_status | json_get updates 2>/dev/null)
  [ -n "$u" ] && [ "$u" != null ] && [ "$u" -gt 0 ] && break
  kill -0 "$launch_pid" 2>/dev/null || fail "launch ended early"
  sleep 0.1
done
[ "${u:-0}" != null ] && [ "${u:-0}" -gt 0 ] || fail "no updates within 60 s"

pids=$(python3 -c 'import json,sys
c = json.load(open(sys.argv[1]))
print(" ".join(str(p) for p in [c["launcher"], c["replay"], c["learner"]] + c["workers"]))' \
  "$run/children.json") || fail "children.json"
echo "roles: $pids"

# 1. Every UDP socket of every role is on loopback.
ip netns exec "$ns_a" ss -uanpH >"$tmp/ss.txt"
ports=
for p in $pids; do
  n=0
  while read -r _ _ _ local _ users; do
    case "$users" in *"pid=$p,"*) ;; *) continue ;; esac
    n=$((n + 1))
    case "$local" in
      127.*|*%lo:*) ;;
      *) fail "pid $p has a UDP socket on $local, not on loopback: $(grep "pid=$p," "$tmp/ss.txt")" ;;
    esac
    ports="$ports ${local##*:}"
  done <"$tmp/ss.txt"
  [ "$n" -ge 2 ] || fail "pid $p: $n UDP sockets found (expected Cyclone's): $(cat "$tmp/ss.txt")"
done
echo "UDP sockets on loopback, ports:$ports"

# Malformed RTPS: a valid header (RTPS 2.1, vendor 1.16, a GUID prefix carrying the marker
# byte) and a DATA submessage claiming more bytes than follow: Cyclone logs it, with the
# header's bytes, as "malformed packet received".
send() {  # send NS ADDRESS MARKER_BYTE COUNT PORTS...
  local ns=$1 address=$2 marker=$3 count=$4
  shift 4
  ip netns exec "$ns" timeout 60 python3 -c 'import socket,sys
address, marker, count = sys.argv[1], int(sys.argv[2], 16), int(sys.argv[3])
packet = b"RTPS\x02\x01\x01\x10" + bytes([marker]) * 12 + b"\x15\x01\xf0\xff" + bytes(8)
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
for port in sys.argv[4:]:
    for _ in range(count):
        try: s.sendto(packet, (address, int(port)))
        except OSError: pass  # ICMP port unreachable from an earlier datagram
' "$address" "$marker" "$count" "$@"
}
nopkts() { ip netns exec "$ns_a" awk '/^Udp:/ && $2 ~ /^[0-9]+$/ {print $3; exit}' /proc/net/snmp; }
dropped() { last_status | json_get dropped; }
role_logs() { cat "$run"/logs/*.log "$run"/logs/*.log.1 2>/dev/null; }

# 2. From B to A's other address: reaches no role.
no_ports_before=$(nopkts)
dropped_before=$(dropped)
nports=$(echo $ports | wc -w)
send "$ns_b" $addr_a ee 50 $ports || fail "sending from $ns_b"
no_ports_after=$(nopkts)
[ $((no_ports_after - no_ports_before)) -ge $((50 * nports)) ] ||
  fail "namespace A counted $((no_ports_after - no_ports_before)) datagrams for no socket, sent $((50 * nports))"
# 3. The control over loopback: Cyclone parses these and logs them (rate-limited).
send "$ns_a" 127.0.0.1 cc 2000 $ports || fail "sending over loopback"
for _ in $(seq 300); do
  role_logs | grep -q "malformed packet received.*cccccccc" && break
  sleep 0.1
done
role_logs | grep -q "malformed packet received.*cccccccc" ||
  fail "the control flood over loopback was not logged: the test sees nothing"
role_logs | grep -q "eeeeeeee" && fail "a datagram from $ns_b reached a role: $(role_logs | grep -m1 eeeeeeee)"
[ "$(dropped)" = "$dropped_before" ] || fail "drop counters moved: $dropped_before -> $(dropped)"
echo "datagrams from $ns_b: none reached a role; control over loopback: logged"

# 4. Rate limit: $((2000 * nports)) malformed datagrams, a bounded number of lines; the rest
#    counted in one line once the interval (10 s) ends.
lines=$(role_logs | grep -c "malformed packet received")
[ "$lines" -le $((4 * 20 * 4)) ] || fail "$lines malformed-packet lines for the flood: not rate-limited"
for _ in $(seq 300); do
  role_logs | grep -q "more log lines like this one in 10 s, not written: malformed packet" && break
  sleep 0.1
done
role_logs | grep -q "more log lines like this one in 10 s, not written: malformed packet" ||
  fail "no summary of the suppressed lines within 30 s"
# 5. Rotation at --log-max-mb 0.004 (4 KiB): a rotated log exists, none is far past the limit.
ls "$run"/logs/*.log.1 >/dev/null 2>&1 || fail "no role log was rotated: $(ls -l "$run"/logs)"
for f in "$run"/logs/*; do
  size=$(stat -c %s "$f")
  [ "$size" -le $((4 * 1024 + 4096)) ] || fail "$f has $size bytes, above the limit"
done
echo "rate-limited ($lines lines written), logs rotated: $(ls "$run"/logs | tr '\n' ' ')"

kill -TERM "$launch_pid"
for _ in $(seq 600); do kill -0 "$launch_pid" 2>/dev/null || break; sleep 0.1; done
kill -0 "$launch_pid" 2>/dev/null && fail "launch did not stop within 60 s of SIGTERM"
echo "PASS"
