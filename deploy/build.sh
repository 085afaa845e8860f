#!/usr/bin/env bash
# Installs what is missing and builds cimarl into ./build (Release); with CIMARL_BUILD_FUZZ=1
# (deploy/test.sh) also the fuzz targets (clang, sanitizers; test fuzz.smoke) into
# ./build/fuzz-build.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/deploy/install-deps.sh"
jobs=${CIMARL_JOBS:-$(nproc)}
cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$root/build" -j "$jobs"
if [[ ${CIMARL_BUILD_FUZZ:-0} == 1 ]]; then
  CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$root/build/fuzz-build" -G Ninja \
    -DCMAKE_BUILD_TYPE=Release -DCIMARL_FUZZ=ON >/dev/null
  cmake --build "$root/build/fuzz-build" -j "$jobs" --target fuzzers
fi
