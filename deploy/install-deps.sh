#!/usr/bin/env bash
# Installs every Debian package cimarl needs to build, run, test and benchmark.
# Idempotent and non-interactive: packages already present are left alone, and
# `apt-get update` runs once, only when something is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config ninja-build git
  cyclonedds-dev cyclonedds-tools          # DDS transport; idlc and ddsperf
  libeigen3-dev                            # networks
  libprotobuf-dev protobuf-compiler        # configs, checkpoints, snapshots
  libspdlog-dev libfmt-dev                 # logging
  libcli11-dev                             # command line
  nlohmann-json3-dev                       # reference-data and JSON output
  libgtest-dev libgmock-dev googletest     # tests
  libbenchmark-dev                         # benchmarks
  iproute2                                 # network-namespace tests
  jq                                       # JSON in the simulated-host tests and bench/scale.sh
  openssl                                  # deploy/make-security.sh (DDS Security, --secure)
  libdart-dev libdart-collision-bullet-dev # TurtleBot3 world (DART 6.12, Bullet contacts and rays)
  libcairo2-dev                            # cimarl render (SVG and PNG episodes)
  gnuplot-nox                              # learning-curve pictures (bench/experiment)
  chromium                                 # cimarl report's page in a browser (bench/report_chromium.sh)
  clang-format clang-tidy                  # lint
  clang-14 libclang-rt-14-dev libfuzzer-14-dev  # fuzz build: ASan, UBSan, libFuzzer (bench/fuzz.sh)
)

# npm packages of the ROS 2 tests (tests/ros2/js/package.json, package-lock.json: fixed
# versions): independent readers of ROS 2 CDR and MCAP, installed into tests/ros2/js/node_modules.
ros2_js_dir="$(cd "$(dirname "$0")/.." && pwd)/tests/ros2/js"
install_ros2_js() {
  local stamp="$ros2_js_dir/node_modules/.package-lock.json"
  if [ -f "$stamp" ] && [ "$stamp" -nt "$ros2_js_dir/package-lock.json" ]; then
    echo "install-deps: npm packages of tests/ros2/js present"
    return 0
  fi
  echo "install-deps: npm ci in tests/ros2/js"
  (cd "$ros2_js_dir" && npm ci --ignore-scripts --no-audit --no-fund --loglevel=error)
}

missing=()
# Node.js and npm (the ROS 2 tests' independent codecs): any installed node >= 18 will do.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  packages+=(nodejs npm)
fi
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  install_ros2_js
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
install_ros2_js
echo "install-deps: done"
