#!/usr/bin/env bash
# Fuzzes every decoder of outside input (tests/fuzz/, docs/fuzzing.md): builds the clang
# fuzz build (ASan + UBSan + libFuzzer) in its own directory, runs each target from the seed
# corpus, prints the machine, every command and a table (target, inputs, time, crashes), and
# exits 1 on any crash, leak, timeout or broken invariant.
set -euo pipefail

usage() {
  cat <<'EOF'
usage: bench/fuzz.sh [RUNS] [--seconds S] [--build-dir DIR] [--targets a,b,...] [--jobs N]

  RUNS             inputs per target (libFuzzer -runs), default 1000000
  --seconds S      run each target for S seconds instead (-max_total_time; the CI smoke test)
  --build-dir DIR  the fuzz build (default build-fuzz), configured with CC=clang-14
                   CXX=clang++-14 -DCIMARL_FUZZ=ON and built (target `fuzzers`) if needed
  --targets LIST   only these (default: all of tests/fuzz/*_fuzzer.cc)
  --jobs N         build jobs (default 2)
  --help           this text

Exit codes: 0 no crash; 1 a target crashed (reproducer: DIR/fuzz/artifacts/); 2 bad
arguments or build failure; 77 clang-14 or libFuzzer missing (a failure instead when
CIMARL_REQUIRE_FUZZ=1, as in CI).
EOF
}

root=$(cd "$(dirname "$0")/.." && pwd)
runs=1000000
seconds=""
build_dir="$root/build-fuzz"
targets=""
jobs=2
while [[ $# -gt 0 ]]; do
  case $1 in
    --help | -h) usage; exit 0 ;;
    --seconds) seconds=${2:?--seconds needs a value}; shift 2 ;;
    --build-dir) build_dir=${2:?--build-dir needs a value}; shift 2 ;;
    --targets) targets=${2:?--targets needs a value}; shift 2 ;;
    --jobs) jobs=${2:?--jobs needs a value}; shift 2 ;;
    -*) echo "fuzz.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) runs=$1; shift ;;
  esac
done
for v in "$runs" "$jobs" ${seconds:+"$seconds"}; do
  [[ $v =~ ^[0-9]+$ && $v -ge 1 ]] || { echo "fuzz.sh: '$v' is not a positive integer" >&2; exit 2; }
done

missing() {
  echo "fuzz.sh: $1; install clang-14 and libfuzzer-14-dev (deploy/install-deps.sh)" >&2
  [[ ${CIMARL_REQUIRE_FUZZ:-0} == 1 ]] && exit 1
  exit 77
}
command -v clang++-14 >/dev/null || missing "clang++-14 not found"
probe=$(mktemp -d)
trap 'rm -rf "$probe"' EXIT
printf 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }\n' \
  >"$probe/probe.cc"
clang++-14 -fsanitize=fuzzer,address,undefined "$probe/probe.cc" -o "$probe/probe" 2>"$probe/log" ||
  missing "clang++-14 cannot link -fsanitize=fuzzer ($(head -1 "$probe/log"))"

echo "machine: $(uname -srm), $(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1)"
echo "compiler: $(clang++-14 --version | head -1)"
echo "date: $(date -u '+%Y-%m-%d %H:%M UTC'), load average: $(cut -d' ' -f1-3 /proc/loadavg)"

configure=(cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCIMARL_FUZZ=ON)
if command -v ccache >/dev/null; then
  configure+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
if [[ ! -f $build_dir/CMakeCache.txt ]]; then  # else as configured (cmake --build reconfigures)
  echo "\$ CC=clang-14 CXX=clang++-14 ${configure[*]}"
  CC=clang-14 CXX=clang++-14 "${configure[@]}" >"$probe/configure.log" 2>&1 ||
    { cat "$probe/configure.log" >&2; exit 2; }
fi
echo "\$ cmake --build $build_dir -j $jobs --target fuzzers"
cmake --build "$build_dir" -j "$jobs" --target fuzzers >"$probe/build.log" 2>&1 ||
  { tail -50 "$probe/build.log" >&2; exit 2; }

if [[ -z $targets ]]; then
  targets=$(cd "$root/tests/fuzz" && ls ./*_fuzzer.cc | sed 's|^\./||; s|_fuzzer\.cc$||' | paste -sd,)
fi
artifacts="$build_dir/fuzz/artifacts"
mkdir -p "$artifacts"
work="$probe/corpus"
if [[ -n $seconds ]]; then limit=(-max_total_time="$seconds"); else limit=(-runs="$runs"); fi

declare -a rows
failed=0
IFS=, read -ra names <<<"$targets"
for t in "${names[@]}"; do
  bin="$build_dir/fuzz/${t}_fuzzer"
  seeds="$root/tests/fuzz/corpus/$t"
  [[ -x $bin && -d $seeds ]] || { echo "fuzz.sh: no target $t ($bin, $seeds)" >&2; exit 2; }
  mkdir -p "$work/$t"
  # New inputs go to a scratch corpus (first directory); the committed seeds stay as they are.
  cmd=("$bin" "${limit[@]}" -rss_limit_mb=2048 -timeout=30 -error_exitcode=1 -timeout_exitcode=1
    -print_final_stats=1 -artifact_prefix="$artifacts/$t-" "$work/$t" "$seeds")
  case $t in config_text | set_override) cmd+=(-dict="$root/tests/fuzz/corpus/config.dict") ;; esac
  echo "\$ ${cmd[*]}"
  log="$build_dir/fuzz/$t.log"
  start=$(date +%s.%N)
  status=0
  "${cmd[@]}" >"$log" 2>&1 || status=$?
  end=$(date +%s.%N)
  inputs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  crashes=0
  if [[ $status -ne 0 ]]; then
    crashes=1
    failed=1
    echo "--- $t crashed (exit $status); log $log:" >&2
    grep -E 'ERROR|SUMMARY|invariant|Test unit written|runtime error' "$log" | head -20 >&2
  fi
  rows+=("$(printf '| %-16s | %10s | %8.1f | %7d |' "$t" "${inputs:-?}" "$(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }')" "$crashes")")
  echo "  ${rows[-1]}"
done

echo
echo "| target           |     inputs |   time s | crashes |"
echo "|------------------|-----------:|---------:|--------:|"
printf '%s\n' "${rows[@]}"
if [[ $failed -ne 0 ]]; then
  echo "fuzz.sh: crashes found; reproducers in $artifacts (run: TARGET_fuzzer FILE)" >&2
  exit 1
fi
echo "fuzz.sh: no crash in ${#names[@]} targets"
