#!/usr/bin/env bash
# Figures of the distributed system (docs/distributed.md), all on loopback with cimarl's
# built-in configuration; DDS tools get it on their own command line.
#   bench/distributed_bench.sh [BUILD_DIR] [EPISODES] [SECONDS]
# 1. transitions/s from one worker to replay (no learner, no rate limit) vs ddsperf with
#    the same sample size (100 simple_spread transitions = 50500 bytes)
# 2. weight broadcast latency learner -> worker (bench/distributed_weights_bench)
# 3. end to end: `cimarl launch --workers 1` vs `cimarl train`, episodes/s and greedy eval;
#    the learner's time waiting for batches comes from launch's status.jsonl
set -euo pipefail

build=${1:-build-sys}
episodes=${2:-3000}
seconds=${3:-10}
cimarl="$build/cli/cimarl"
config=configs/maddpg_simple_spread.pbtxt
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$work"' EXIT
lo="$work/loopback.xml"
"$build/bench/dds_bench" --print-loopback-config >"$lo"
size=50500

echo "machine: $(uname -srm), $(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1)"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"

echo
echo "== 1. worker -> replay, ${seconds} s, no rate limit (replay.max_unserved_rounds=0, warm-up never ends:\n   the learner only publishes its initial weights)"
for envs in 1 8; do
  common=(--domain 214 --run-id tp-$envs --set replay.max_unserved_rounds=0
          --set rollout.envs=$envs --set train.warmup_transitions=100000000)
  echo "\$ timeout 60 $cimarl replay $config --out $work/tp$envs ${common[*]} &"
  echo "\$ timeout 60 $cimarl learner $config --out $work/tp$envs ${common[*]} &"
  echo "\$ timeout 60 $cimarl worker $config ${common[*]}   (SIGTERM after ${seconds} s)"
  timeout 60 "$cimarl" replay "$config" --out "$work/tp$envs" --fresh "${common[@]}" \
    --set replay.snapshot_period_s=0 >"$work/replay$envs.log" 2>&1 &
  replay_pid=$!
  timeout 60 "$cimarl" learner "$config" --out "$work/tp$envs" --fresh "${common[@]}" \
    >"$work/learner$envs.log" 2>&1 &
  learner_pid=$!
  sleep 0.5
  timeout 60 "$cimarl" worker "$config" "${common[@]}" >"$work/worker$envs.log" 2>&1 &
  worker_pid=$!
  sleep "$seconds"
  kill -TERM "$worker_pid"; wait "$worker_pid" || true
  sleep 0.5
  kill -TERM "$replay_pid" "$learner_pid"; wait "$replay_pid" "$learner_pid" || true
  stored=$(sed -n 's/.*replay: stopped with \([0-9]*\) transitions stored, \([0-9]*\) gaps.*/\1 \2/p' "$work/replay$envs.log")
  echo "envs=$envs: stored, gaps = $stored -> $(awk -v s="${stored%% *}" -v t="$seconds" 'BEGIN{printf "%.0f", s/t}') transitions/s"
done
pub_cmd="CYCLONEDDS_URI=file://$lo timeout 20 ddsperf -i 215 -k all -D 7 pub size $size"
sub_cmd="CYCLONEDDS_URI=file://$lo timeout 20 ddsperf -i 215 -k all -D 6 sub"
echo "\$ $pub_cmd &"; echo "\$ $sub_cmd"
CYCLONEDDS_URI="file://$lo" timeout 20 ddsperf -i 215 -k all -D 7 pub size "$size" >"$work/pub.out" 2>&1 &
pub_pid=$!
CYCLONEDDS_URI="file://$lo" timeout 20 ddsperf -i 215 -k all -D 6 sub >"$work/sub.out" 2>&1 || true
wait "$pub_pid" || true
ddsperf_rate=$(awk '/size '"$size"' total/ { for (i = 1; i <= NF; ++i) if ($i == "rate") r = $(i + 1);
                 if (++n > 1) { sum += r; ++m } } END { if (m) printf "%.0f", sum / m * 1000; else print 0 }' "$work/sub.out")
echo "ddsperf: $ddsperf_rate samples/s of $size bytes = $((ddsperf_rate * 100)) transitions/s"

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
