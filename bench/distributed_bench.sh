#!/usr/bin/env bash
# Figures of the distributed system (docs/distributed.md), all on loopback with cimarl's
# built-in configuration; DDS tools get it on their own command line.
#   bench/distributed_bench.sh [BUILD_DIR] [EPISODES] [SECONDS]
# 1. transitions/s from one worker to replay (no learner, no rate limit) vs ddsperf with
#    the same sample size (100 simple_spread transitions of 127 floats = 50800 bytes)
# 2. weight broadcast latency learner -> worker (bench/distributed_weights_bench)
# 3. end to end: `cimarl launch --workers 1` vs `cimarl train`, episodes/s and greedy eval;
#    the learner's time waiting for batches comes from launch's status.jsonl
set -euo pipefail
# shellcheck source=bench/ddsperf_pair.sh
source "$(dirname "$0")/ddsperf_pair.sh"

build=${1:-build-sys}
episodes=${2:-3000}
seconds=${3:-10}
cimarl="$build/cli/cimarl"
config=configs/maddpg_simple_spread.pbtxt
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$work"' EXIT
lo="$work/loopback.xml"
"$build/bench/dds_bench" --print-loopback-config >"$lo"
size=50800

echo "machine: $(uname -srm), $(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1)"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"

echo
echo "== 1. worker -> replay, ${seconds} s, no rate limit (replay.max_unserved_rounds=0, warm-up never ends:"
echo "   the learner only publishes its initial weights). CPU = user + system seconds per wall second."
TIMEFORMAT='%U %S %R'
# cpu_share FILE: "user sys real" of bash's time -> cores used
cpu_share() { awk '{ if ($3 > 0) printf "%.2f", ($1 + $2) / $3; else print 0 }' "$1"; }
for setting in "1 1" "8 1" "64 1" "64 2"; do
  read -r envs threads <<<"$setting"
  tag=$envs-$threads
  common=(--domain 214 --run-id tp-$tag --set replay.max_unserved_rounds=0
          --set rollout.envs=$envs --set rollout.threads=$threads --set train.warmup_transitions=100000000)
  # Each process stops on SIGTERM from its timeout: the worker after $seconds, replay and
  # learner (started 0.5 s earlier) 1.5 s after the worker.
  echo "\$ timeout -s TERM $((seconds + 2)) $cimarl replay $config --out $work/tp$tag ${common[*]} &"
  echo "\$ timeout -s TERM $((seconds + 2)) $cimarl learner $config --out $work/tp$tag ${common[*]} &"
  echo "\$ timeout -s TERM $seconds $cimarl worker $config ${common[*]}"
  { time timeout -s TERM $((seconds + 2)) "$cimarl" replay "$config" --out "$work/tp$tag" --fresh \
      "${common[@]}" --set replay.snapshot_period_s=0 >"$work/replay$tag.log" 2>&1; } \
    2>"$work/replay$tag.time" &
  replay_job=$!
  timeout -s TERM $((seconds + 2)) "$cimarl" learner "$config" --out "$work/tp$tag" --fresh \
    "${common[@]}" >"$work/learner$tag.log" 2>&1 &
  learner_job=$!
  sleep 0.5
  { time timeout -s TERM "$seconds" "$cimarl" worker "$config" "${common[@]}" \
      >"$work/worker$tag.log" 2>&1; } 2>"$work/worker$tag.time" || true
  wait "$replay_job" "$learner_job" || true
  stored=$(sed -n 's/.*replay: stopped with \([0-9]*\) transitions stored, \([0-9]*\) gaps.*/\1 \2/p' "$work/replay$tag.log")
  echo "envs=$envs threads=$threads: stored, gaps = $stored -> $(awk -v s="${stored%% *}" -v t="$seconds" 'BEGIN{printf "%.0f", s/t}') transitions/s;" \
       "CPU worker $(cpu_share "$work/worker$tag.time"), replay $(cpu_share "$work/replay$tag.time") cores"
done
run_ddsperf_pair "$lo" 215 5 "$size" "$work"
echo "ddsperf: $ddsperf_rate samples/s of $size bytes = $((ddsperf_rate * 100)) transitions/s;" \
     "CPU pub $(cpu_share "$work/pub.time"), sub $(cpu_share "$work/sub.time") cores"
echo "acting alone (one thread, the worker's ceiling before env, packing and transport):"
echo "\$ $build/bench/learner_bench --benchmark_filter=BM_Actor"
"$build/bench/learner_bench" --benchmark_filter=BM_Actor 2>/dev/null | grep '^BM_'

echo
echo "== 2. weight broadcast latency"
echo "\$ timeout 90 $build/bench/distributed_weights_bench --config $config --domain 216"
timeout 90 "$build/bench/distributed_weights_bench" --config "$config" --domain 216

echo
echo "== 3. end to end, $episodes episodes"
echo "\$ $cimarl train $config --episodes $episodes --no-progress"
t0=$(date +%s.%N)
timeout 1200 "$cimarl" train "$config" --episodes "$episodes" --out "$work/train" --no-progress >/dev/null 2>&1
t1=$(date +%s.%N)
train_eval=$(timeout 600 "$cimarl" eval "$work/train" --episodes 1000 --json | tail -1)
echo "\$ $cimarl launch $config --workers 1 --episodes $episodes --domain 217 --no-progress"
t2=$(date +%s.%N)
launch_eval=$(timeout 1200 "$cimarl" launch "$config" --workers 1 --episodes "$episodes" --out "$work/launch" \
  --domain 217 --no-progress --eval-episodes 1000 2>/dev/null | tail -1)
t3=$(date +%s.%N)
last=$(tail -1 "$work/launch/status.jsonl")
launch_s=$(sed -n 's/.*"time_s":\([0-9.]*\).*/\1/p' <<<"$last")
launch_episodes=$(sed -n 's/.*"episodes":\([0-9]*\).*/\1/p' <<<"$last")
awk -v a="$t0" -v b="$t1" -v ls="$launch_s" -v le="$launch_episodes" -v e="$episodes" 'BEGIN {
  printf "train:  %d episodes in %.1f s (process start to exit), %.1f episodes/s\n", e, b - a, e / (b - a)
  printf "launch: %d episodes in %.1f s (launch start to stop, from status.jsonl), %.1f episodes/s, ratio %.2f\n",
         le, ls, le / ls, (le / ls) / (e / (b - a)) }'
echo "train eval:  $train_eval"
echo "launch eval: $launch_eval"
echo "launch last status: $last"
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
