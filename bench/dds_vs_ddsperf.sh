#!/usr/bin/env bash
# Transition throughput of cimarl's DDS layer (bench/dds_bench) against ddsperf, both on
# loopback with the same Cyclone configuration (cimarl's built-in loopback one) and the same
# sample size (100 simple_spread transitions of 127 floats = 50800 bytes of payload).
#   bench/dds_vs_ddsperf.sh [BUILD_DIR] [SECONDS]
set -euo pipefail
# shellcheck source=bench/ddsperf_pair.sh
source "$(dirname "$0")/ddsperf_pair.sh"

build_dir=${1:-build-dds}
seconds=${2:-5}
bench="$build_dir/bench/dds_bench"
[[ -x "$bench" ]] || { echo "no $bench: build target dds_bench first" >&2; exit 2; }
command -v ddsperf >/dev/null || { echo "ddsperf not found (cyclonedds-tools)" >&2; exit 2; }

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
config="$work/loopback.xml"
"$bench" --print-loopback-config >"$config"
size=50800

echo "machine: $(uname -srm), $(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1)"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "config: $config (interface lo, no multicast, unicast peer 127.0.0.1)"

echo
bench_cmd="CYCLONEDDS_URI=file://$config timeout $((seconds + 60)) $bench --seconds $seconds --domain 210 --dds-config $config"
echo "\$ $bench_cmd"
bench_line=$(CYCLONEDDS_URI="file://$config" timeout $((seconds + 60)) "$bench" --seconds "$seconds" \
  --domain 210 --dds-config "$config")
echo "$bench_line"
bench_rate=$(sed -n 's/.* batches\/s=\([0-9.]*\).*/\1/p' <<<"$bench_line")

echo
run_ddsperf_pair "$config" 211 "$seconds" "$size" "$work"
grep "size $size total" "$work/sub.out" | sed 's/^/  ddsperf sub: /'
echo "ddsperf: samples/s=$ddsperf_rate (mean of per-second rates after the first)"

echo
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
awk -v ours="$bench_rate" -v theirs="$ddsperf_rate" 'BEGIN {
  printf "result: dds_bench %.0f batches/s (%.0f transitions/s), ddsperf %.0f samples/s of %d bytes, ratio %.2f\n",
         ours, ours * 100, theirs, '"$size"', (theirs > 0 ? ours / theirs : 0) }'
