# Simulated hosts for the multi-host tests and benchmarks (sourced, not run): H network
# namespaces, each with one veth whose other end is a port of a bridge in a namespace of its
# own, so the hosts reach each other and nothing else (the addresses exist only inside the
# namespaces; the root namespace gets no device and no address). Names carry a tag (the
# caller's pid), so concurrent runs never collide; sim_hosts_remove deletes every namespace,
# which removes their devices with them. Callers set `trap sim_hosts_remove EXIT`.
#
#   sim_claim_domain TAG        SIM_DOMAIN: a test domain in 20..199, locked on fd 9 while
#                               the caller runs (as tests/support/test_domains.h does)
#   sim_hosts_create H TAG      SIM_NS[i], SIM_ADDR[i], SIM_IF[i] for i = 0..H-1
#   sim_run I CMD...            CMD inside host I
#   sim_link I down|up          host I's cable: the bridge port of its veth
#   sim_hosts_remove            deletes the namespaces (safe to call twice)

SIM_NS=()
SIM_ADDR=()
SIM_IF=()
SIM_BRIDGE_NS=

sim_claim_domain() {
  local tag=$1 lock_dir=/tmp/cimarl-test-domains d i
  mkdir -p "$lock_dir" && chmod 1777 "$lock_dir" 2>/dev/null
  SIM_DOMAIN=
  for i in $(seq 0 179); do
    d=$((20 + (tag + i) % 180))
    { exec 9>>"$lock_dir/$d.lock"; } 2>/dev/null || continue  # fd 2 restored after
    if flock -n 9; then SIM_DOMAIN=$d; return 0; fi
    exec 9>&-
  done
  return 1
}

sim_hosts_create() {
  local hosts=$1 tag=$2 i
  SIM_BRIDGE_NS=cimarl_br_$tag
  ip netns add "$SIM_BRIDGE_NS" || return 1
  ip -n "$SIM_BRIDGE_NS" link add br0 type bridge || return 1
  ip -n "$SIM_BRIDGE_NS" link set br0 up || return 1
  for ((i = 0; i < hosts; i++)); do
    SIM_NS[i]=cimarl_h${i}_$tag
    SIM_IF[i]=eth$i
    SIM_ADDR[i]=10.232.0.$((i + 1))
    ip netns add "${SIM_NS[i]}" || return 1
    ip link add "${SIM_IF[i]}" netns "${SIM_NS[i]}" type veth peer name "port$i" \
      netns "$SIM_BRIDGE_NS" || return 1
    ip -n "$SIM_BRIDGE_NS" link set "port$i" master br0 || return 1
    ip -n "$SIM_BRIDGE_NS" link set "port$i" up || return 1
    ip -n "${SIM_NS[i]}" addr add "${SIM_ADDR[i]}/24" dev "${SIM_IF[i]}" || return 1
    ip -n "${SIM_NS[i]}" link set lo up || return 1
    ip -n "${SIM_NS[i]}" link set "${SIM_IF[i]}" up || return 1
  done
}

sim_run() {
  local host=$1
  shift
  ip netns exec "${SIM_NS[host]}" "$@"
}

sim_link() {
  ip -n "$SIM_BRIDGE_NS" link set "port$1" "$2"
}

sim_hosts_remove() {
  local ns
  for ns in "${SIM_NS[@]}" $SIM_BRIDGE_NS; do ip netns del "$ns" 2>/dev/null; done
  SIM_NS=()
  SIM_BRIDGE_NS=
}
