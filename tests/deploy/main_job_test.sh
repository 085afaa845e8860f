#!/usr/bin/env bash
# The README's main job (deploy/run.sh) on reduced episode counts, for both tasks: it trains
# over loopback DDS, evaluates the trained and the untrained policy (and on the robots the
# heading controller) on the same test episodes, prints them side by side and writes the
# report page. Usage: main_job_test.sh CIMARL_BIN SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
domain=$((150 + $$ % 20))
out=$work/output.txt
if ! CIMARL_BIN=$bin CIMARL_RUN_DIR=$work/run timeout 240 bash "$src/deploy/run.sh" \
  --task sparse_spread --episodes 300 --eval-episodes 40 --no-progress --domain "$domain" --max-participants 8 \
  --set train.batch_size=64 --set train.warmup_transitions=500 >"$out" 2>&1; then
  echo "FAIL: deploy/run.sh exited non-zero"; cat "$out"; exit 1
fi
fail() { echo "FAIL: $1"; cat "$out"; exit 1; }
grep -q "Evaluation of $work/run over 40 test episodes (seed 12345" "$out" || fail "no comparison header"
grep -Eq '^  metric +untrained +trained$' "$out" || fail "no table header"
for m in coverage distance return; do
  grep -Eq "^  $m +-?[0-9]+\.[0-9]{3} +-?[0-9]+\.[0-9]{3}$" "$out" || fail "no row for $m"
done
# The trained column is the launch's own evaluation (its JSON line), the untrained one that
# of `eval --untrained` on the same episodes.
trained_cov=$(grep -o '"coverage_mean": [-0-9.e+]*' "$out" | tail -n 1 | sed 's/.*: //')
row=$(grep -E '^  coverage ' "$out")
[[ $(awk '{print $3}' <<<"$row") == $(printf '%.3f' "$trained_cov") ]] || fail "trained column is not the launch's evaluation"
untrained_json=$("$bin" eval "$work/run" --untrained --episodes 40 --json | tail -n 1)
untrained_cov=$(grep -o '"coverage_mean": [-0-9.e+]*' <<<"$untrained_json" | sed 's/.*: //')
[[ $(awk '{print $2}' <<<"$row") == $(printf '%.3f' "$untrained_cov") ]] || fail "untrained column differs from eval --untrained"
grep -q "Report page: $work/run/report.html" "$out" || fail "no report path"
[[ -s $work/run/report.html ]] || fail "report.html missing"
echo "main job, sparse_spread: ok"

# The default task: the TurtleBot3 robots (a few episodes: the pipeline, not the learning).
out=$work/output_tb3.txt
if ! CIMARL_BIN=$bin CIMARL_RUN_DIR=$work/run_tb3 timeout 240 bash "$src/deploy/run.sh" \
  --episodes 24 --eval-episodes 6 --no-progress --domain "$domain" --max-participants 8 \
  --set train.batch_size=64 --set train.warmup_transitions=500 >"$out" 2>&1; then
  echo "FAIL: deploy/run.sh (turtlebot3) exited non-zero"; cat "$out"; exit 1
fi
grep -q "Evaluation of $work/run_tb3 over 6 test episodes (seed 12345" "$out" || fail "no comparison header (turtlebot3)"
grep -Eq '^  metric +untrained +trained +heading$' "$out" || fail "no table header with the heading controller"
for m in success_rate collision_rate steps_to_goal return; do
  grep -Eq "^  $m +-?[0-9]+\.[0-9]{3} +-?[0-9]+\.[0-9]{3} +-?[0-9]+\.[0-9]{3}$" "$out" || fail "no row for $m (turtlebot3)"
done
[[ -s $work/run_tb3/eval_heading_controller.json ]] || fail "eval_heading_controller.json missing"
[[ -s $work/run_tb3/report.html ]] || fail "report.html missing (turtlebot3)"
echo "main job, turtlebot3: ok"
