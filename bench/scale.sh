#!/usr/bin/env bash
# Scale-out figures (docs/SCALING.md): K rollout workers spread over simulated hosts
# (tests/system/sim_hosts.sh: network namespaces on a bridge, addresses that exist only inside
# them), replay and learner on host 0, every role configured by `cimarl dds-config` alone.
#   bench/scale.sh [BUILD_DIR] [SECONDS] [K ...]        (default: build 10 1 2 4 8 16)
# Per K, two runs of SECONDS each once every worker is storing:
#   ingest: no rate limit and no learning (warm-up never ends): how fast one replay takes
#           transitions from K writers, and the CPU each side spends per transition;
#   train:  the shipped schedule (replay.max_unserved_rounds 2): transitions stored, learner
#           updates and its time waiting for batches, weight broadcast latency to every
#           worker (source timestamp of the learner's write to the worker taking it), the
#           time from a worker's start to its first weights (discovery), CPU per role.
# CPU = utime + stime of each process over the measured window (/proc/PID/stat), per wall
# second. Needs root (network namespaces) and jq.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=tests/system/sim_hosts.sh
source "$here/../tests/system/sim_hosts.sh"

build=${1:-build}
seconds=${2:-10}
shift $(($# > 2 ? 2 : $#))
ks=("$@")
[ ${#ks[@]} -gt 0 ] || ks=(1 2 4 8 16)
cimarl=$(cd "$build" && pwd)/cli/cimarl
config=$here/../configs/maddpg_simple_spread.pbtxt
envs=4            # per worker: small, so that 2 cores can run 16 workers
worker_hosts_max=4
lease=10
[ "$(id -u)" = 0 ] || { echo "bench/scale.sh: needs root (network namespaces)"; exit 1; }
command -v jq >/dev/null || { echo "bench/scale.sh: needs jq (deploy/install-deps.sh)"; exit 1; }
unset CYCLONEDDS_URI

tag=$$
sim_claim_domain "$tag" || { echo "no free domain"; exit 1; }
domain=$SIM_DOMAIN
work=$(mktemp -d /tmp/cimarl_scale_bench_XXXXXX)
jobs_started=()
cleanup() {
  for p in "${jobs_started[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  sim_hosts_remove
  rm -rf "$work"
}
trap cleanup EXIT

hz=$(getconf CLK_TCK)
# CPU seconds (user + system) a process has used so far; 0 once it is gone.
cpu_s() { awk -v hz="$hz" '{ sub(/^.*\) /, ""); printf "%.3f\n", ($12 + $13) / hz }' "/proc/$1/stat" 2>/dev/null || echo 0; }
# The cimarl process under `ip netns exec ... timeout ...` (timeout's child).
child_of() {
  local i c
  for i in $(seq 1 50); do
    c=$(pgrep -P "$1" | head -1) && [ -n "$c" ] && { echo "$c"; return; }
    sleep 0.1
  done
  echo "$1"
}
now() { date +%s.%N; }

echo "machine: $(uname -srm), $(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1)"
echo "cyclone: $(dpkg-query -W -f='${Version}' cyclonedds-dev 2>/dev/null || echo ?)"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "date: $(date -u '+%Y-%m-%d %H:%M UTC')"
echo "config: $config, rollout.envs=$envs per worker, ${seconds} s measured per run, lease ${lease} s"
echo

# run_case K MODE: starts replay + learner on host 0 and K workers on hosts 1.., waits until
# every worker's transitions are stored, measures for $seconds, stops; appends a row.
run_case() {
  local k=$1 mode=$2 dir=$work/$2-$1 whosts hosts h i
  whosts=$((k < worker_hosts_max ? k : worker_hosts_max))
  hosts=$((whosts + 1))
  mkdir -p "$dir"
  sim_hosts_create "$hosts" "$tag" || { echo "sim_hosts_create failed"; exit 1; }
  local peers per_host
  peers=$(IFS=,; echo "${SIM_ADDR[*]}")
  per_host=$(((k + whosts - 1) / whosts + 1))
  for ((h = 0; h < hosts; h++)); do
    sim_run $h "$cimarl" dds-config --interface "${SIM_IF[h]}" --peers "$peers" \
      --max-participants "$per_host" --domain "$domain" --out "$dir/host$h.xml" 2>/dev/null
  done
  local common=(--domain "$domain" --run-id "scale-$mode-$k" --set rollout.envs=$envs)
  if [ "$mode" = ingest ]; then
    common+=(--set replay.max_unserved_rounds=0 --set train.warmup_transitions=1000000000
             --set replay.snapshot_period_s=0)
  fi
  local pids=() roles=()
  # start ROLE HOST ARGS...: the role in the background, its cimarl pid into pids.
  start() {
    local role=$1 host=$2
    shift 2
    # `ip netns exec` execs timeout, whose child is cimarl (child_of).
    ip netns exec "${SIM_NS[host]}" timeout $((seconds + 120)) "$cimarl" "$@" >"$dir/$role.log" 2>&1 &
    jobs_started+=($!)
    pids+=("$(child_of $!)")
    roles+=("$role")
  }
  local t_start
  t_start=$(now)
  start replay 0 replay "$config" --out "$dir/run" --fresh --dds-config "$dir/host0.xml" "${common[@]}"
  start learner 0 learner "$config" --out "$dir/run" --fresh --dds-config "$dir/host0.xml" "${common[@]}"
  for ((i = 0; i < k; i++)); do
    h=$((1 + i % whosts))
    start "worker$i" $h worker "$config" --worker-id $i --out "$dir/host$h" \
      --dds-config "$dir/host$h.xml" "${common[@]}"
  done
  local report=$dir/run/replay_workers.json ok=0
  for i in $(seq 1 240); do
    if [ "$(jq "[.workers[] | select(.batches > 0)] | length == $k" "$report" 2>/dev/null)" = true ]; then
      ok=1
      break
    fi
    sleep 0.25
  done
  [ $ok = 1 ] || { echo "K=$k $mode: not every worker stored within 60 s"; tail -3 "$dir"/*.log; exit 1; }
  local t_all
  t_all=$(now)
  sleep 1  # the report is rewritten every second: start from a fresh one
  local s0 c0=() t0 s1 c1=() t1 p
  s0=$(jq .transitions_stored "$report")
  t0=$(now)
  for p in "${pids[@]}"; do c0+=("$(cpu_s "$p")"); done
  sleep "$seconds"
  s1=$(jq .transitions_stored "$report")
  for p in "${pids[@]}"; do c1+=("$(cpu_s "$p")"); done
  cp "$report" "$dir/report_end.json"
  t1=$(now)
  kill -TERM "${pids[@]:2}" 2>/dev/null || true
  sleep 1
  kill -TERM "${pids[0]}" "${pids[1]}" 2>/dev/null || true
  wait "${jobs_started[@]}" 2>/dev/null || true
  jobs_started=()
  sim_hosts_remove
  # CPU per role over the window (cores): replay, learner, the workers' sum.
  local cpu_replay cpu_learner cpu_workers
  read -r cpu_replay cpu_learner cpu_workers < <(
    for i in "${!pids[@]}"; do echo "${roles[i]} ${c0[i]} ${c1[i]}"; done |
      awk -v dt="$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')" '
        { d = ($3 - $2) / dt; if ($1 == "replay") r = d; else if ($1 == "learner") l = d; else w += d }
        END { printf "%.2f %.2f %.2f\n", r, l, w }')
  local rate
  rate=$(awk -v a="$s0" -v b="$s1" -v x="$t0" -v y="$t1" 'BEGIN { printf "%.0f", (b - a) / (y - x) }')
  local us_replay us_worker
  us_replay=$(awk -v c="$cpu_replay" -v r="$rate" 'BEGIN { printf "%.2f", (r > 0 ? c / r * 1e6 : 0) }')
  us_worker=$(awk -v c="$cpu_workers" -v r="$rate" 'BEGIN { printf "%.2f", (r > 0 ? c / r * 1e6 : 0) }')
  local gaps
  gaps=$(jq .transition_gaps "$report")
  if [ "$mode" = ingest ]; then
    printf "| %2d | %d | %9s | %d | %s | %s | %s | %s |\n" "$k" "$hosts" "$rate" "$gaps" \
      "$cpu_replay" "$us_replay" "$cpu_workers" "$us_worker" >>"$work/ingest.md"
    return
  fi
  # Learner: updates/s over the window are not in a file; rounds over the run and the wait.
  local tbl wait_frac updates
  tbl=$(ls "$dir/run/tb/learner"/events.out.tfevents.* | tail -1)
  "$cimarl" tb-dump "$tbl" >"$dir/learner.tb"
  wait_frac=$(awk '$2 == "system/learner_wait_fraction" { v = $3 } END { printf "%.2f", v }' "$dir/learner.tb")
  updates=$(awk '$2 == "system/updates" { v = $3 } END { printf "%d", v }' "$dir/learner.tb")
  # Weights: every (version, worker) latency but each worker's first version (it joined late);
  # per version taken by all K workers, the latest of them ("to all workers").
  : >"$dir/weights.txt"
  : >"$dir/first.txt"
  for ((i = 0; i < k; i++)); do
    h=$((1 + i % whosts))
    local f
    f=$(ls "$dir/host$h/tb/worker$i"/events.out.tfevents.* | tail -1)
    "$cimarl" tb-dump "$f" | awk -v w=$i '
      $2 == "weights/latency_ms" { if (n++) print $1, w, $3 }' >>"$dir/weights.txt"
    "$cimarl" tb-dump "$f" | awk '$2 == "system/seconds_to_first_weights" { print $3 }' >>"$dir/first.txt"
  done
  local pct='function pct(a, n, q,   i) { i = int(q * (n - 1) + 0.5); return a[i + 1] }'
  local all_p50 all_p99 fan_p50 fan_p99 nver
  read -r all_p50 all_p99 < <(sort -g -k3 "$dir/weights.txt" | awk "$pct"' { a[++n] = $3 }
    END { if (n) printf "%.2f %.2f\n", pct(a, n, 0.5), pct(a, n, 0.99); else print "- -" }')
  read -r fan_p50 fan_p99 nver < <(awk -v k="$k" '{ c[$1]++; if ($3 > m[$1]) m[$1] = $3 }
    END { for (v in c) if (c[v] == k) print m[v] }' "$dir/weights.txt" | sort -g |
    awk "$pct"' { a[++n] = $1 } END { if (n) printf "%.2f %.2f %d\n", pct(a, n, 0.5), pct(a, n, 0.99), n; else print "- - 0" }')
  local disc_med disc_max
  read -r disc_med disc_max < <(sort -g "$dir/first.txt" | awk "$pct"' { a[++n] = $1 }
    END { printf "%.2f %.2f\n", pct(a, n, 0.5), a[n] }')
  printf "| %2d | %d | %9s | %d | %s | %s | %s / %s | %s / %s (%d versions) | %s / %s | %s | %s | %s |\n" \
    "$k" "$hosts" "$rate" "$updates" "$wait_frac" "$gaps" "$all_p50" "$all_p99" "$fan_p50" "$fan_p99" \
    "$nver" "$disc_med" "$disc_max" "$cpu_replay" "$cpu_learner" "$cpu_workers" >>"$work/train.md"
  : "$t_start" "$t_all"
}

for k in "${ks[@]}"; do
  for mode in ingest train; do
    echo "K=$k $mode: $cimarl replay|learner $config --dds-config HOST0.xml --domain $domain" \
         "--set rollout.envs=$envs$([ $mode = ingest ] && echo ' --set replay.max_unserved_rounds=0 --set train.warmup_transitions=1000000000')" \
         "and $k x $cimarl worker ... --worker-id I --dds-config HOSTh.xml (dds-config --interface ethH --peers ALL --max-participants N --domain $domain)"
    run_case "$k" "$mode"
  done
done

echo
echo "ingest (no rate limit, no learning): transitions/s stored by one replay from K workers"
echo "| K | hosts | stored/s | gaps | replay CPU (cores) | replay us/transition | workers CPU (cores) | worker us/transition |"
echo "|---|---|---|---|---|---|---|---|"
cat "$work/ingest.md"
echo
echo "train (shipped schedule): weights latency in ms (p50 / p99): every (version, worker); 'to all' = per version, the last of the K workers to take it"
echo "| K | hosts | stored/s | updates (run) | learner wait | gaps | weights p50 / p99 | to all p50 / p99 | first weights s (median / max) | CPU replay | CPU learner | CPU workers |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
cat "$work/train.md"
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
