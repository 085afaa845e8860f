#!/usr/bin/env bash
# `cimarl report` seen by a browser: the page of a run opened in headless Chromium (no
# network: every fetch would fail, and the page needs none), a screenshot taken, and the DOM
# Chromium built checked for the run's final numbers (the last metrics.csv row's episode,
# env_steps and return), the report's evaluation table and the inline SVG charts.
#   bench/report_chromium.sh [--cimarl BIN] [--keep-dir DIR] [RUN_DIR]
# Without RUN_DIR a tiny maddpg simple_spread run is trained first (a couple of seconds).
# report.html, report.png (the screenshot) and dom.html go to DIR (default: RUN_DIR, or a
# new directory under /tmp). Exit 0 when every check passes, 1 otherwise (chromium missing
# included: deploy/install-deps.sh installs it). Each Chromium start is bounded (60 s).
set -euo pipefail

invocation="$0 $*"
root=$(cd "$(dirname "$0")/.." && pwd)
cimarl="$root/build/cli/cimarl"
keep=""
run=""
while [ $# -gt 0 ]; do
  case "$1" in
    --cimarl) cimarl=$2; shift 2 ;;
    --keep-dir) keep=$2; shift 2 ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) run=$1; shift ;;
  esac
done

fail() { echo "FAIL: $*" >&2; exit 1; }

browser=""
for name in chromium chromium-browser; do
  if command -v "$name" >/dev/null 2>&1; then browser=$(command -v "$name"); break; fi
done
[ -n "$browser" ] || fail "chromium is not installed (bash deploy/install-deps.sh installs the Debian package 'chromium')"
[ -x "$cimarl" ] || fail "no cimarl binary at $cimarl (build it, or pass --cimarl BIN)"

work=$(mktemp -d /tmp/cimarl_report_chromium_XXXXXX)
trap 'rm -rf "$work"' EXIT

if [ -z "$run" ]; then
  run="$work/run"
  nice -n 10 "$cimarl" train "$root/configs/maddpg_simple_spread.pbtxt" --episodes 300 --seed 5 \
    --out "$run" --no-progress --set train.batch_size=64 --set train.warmup_transitions=200 \
    --set train.checkpoint_every_episodes=100 --set train.log_every_episodes=20 \
    --set train.eval_every_episodes=100 --set train.eval_during_episodes=10 >"$work/train.log" 2>&1 ||
    { cat "$work/train.log"; fail "training the tiny run"; }
  out=${keep:-$(mktemp -d /tmp/cimarl_report_XXXXXX)}
else
  out=${keep:-$run}
fi
[ -f "$run/metrics.csv" ] || fail "$run/metrics.csv: absent (is $run a cimarl run directory?)"
mkdir -p "$out"
page="$out/report.html"
nice -n 10 "$cimarl" report "$run" --out "$page" --eval-episodes 20 --render-episodes 1 \
  >"$work/report.log" 2>&1 || { cat "$work/report.log"; fail "cimarl report $run"; }

# Chromium as it would run in CI: its own profile, nothing fetched or resolved.
flags=(--headless --disable-gpu --no-first-run --disable-background-networking --disable-sync
  --disable-extensions --disable-component-update --dns-prefetch-disable
  --host-resolver-rules="MAP * ~NOTFOUND" --user-data-dir="$work/profile")
if [ "$(id -u)" = 0 ]; then flags+=(--no-sandbox); fi
chrome() { nice -n 10 timeout --kill-after=5 60 "$browser" "${flags[@]}" "$@" 2>>"$work/chromium.log"; }

shot="$out/report.png"
rm -f "$shot"
chrome --window-size=1280,3000 --screenshot="$shot" "file://$(realpath "$page")" >/dev/null ||
  { tail -20 "$work/chromium.log"; fail "chromium --screenshot"; }
[ -s "$shot" ] || { tail -20 "$work/chromium.log"; fail "no screenshot written to $shot"; }
[ "$(head -c 8 "$shot" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "$shot is not a PNG"

dom="$out/dom.html"
chrome --dump-dom "file://$(realpath "$page")" >"$dom" ||
  { tail -20 "$work/chromium.log"; fail "chromium --dump-dom"; }

# The last row's numbers, as the page shows them (the cell as the CSV writes it).
header=$(head -1 "$run/metrics.csv")
last=$(tail -1 "$run/metrics.csv")
cell() { # the value of column $1 in the last row
  awk -F, -v h="$header" -v want="$1" 'BEGIN { n = split(h, names, ",") }
    { for (i = 1; i <= n; ++i) if (names[i] == want) print $i }' <<<"$last"
}
checks=0
expect() { # $1: what, $2: text the DOM must hold
  grep -qF -- "$2" "$dom" || fail "the DOM Chromium built lacks $1: '$2' (see $dom)"
  checks=$((checks + 1))
}
for column in episode env_steps return; do
  value=$(cell "$column")
  [ -n "$value" ] || fail "$run/metrics.csv: no column $column"
  expect "metrics.csv's last $column" "<td>$column</td><td class=\"num\">$value</td>"
done
expect "the evaluation table" '<table id="evaluation">'
expect "the evaluation's coverage row" '<td>coverage</td><td class="num">'
expect "a chart" '<svg class="chart"'
expect "the train/return chart" '<title>train/return</title>'
expect "a drawn episode" '<div class="episodes">'
if grep -qiE '(src|href)="(https?:)?//' "$dom"; then fail "the page refers to something outside it"; fi

echo "machine: $(uname -srm), $(nproc) cores; $("$browser" --version 2>/dev/null | head -1)"
echo "command: $invocation (run: $run)"
echo "report: $page ($(wc -c <"$page") bytes); screenshot: $shot ($(wc -c <"$shot") bytes); DOM: $dom"
echo "PASS: $checks checks on the DOM Chromium built"
