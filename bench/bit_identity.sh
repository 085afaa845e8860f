#!/usr/bin/env bash
# Are two builds bit-identical on the particle tasks? Trains each algorithm on sparse_spread
# with both binaries (300 episodes, batch 128, warm-up 2000: about 55 update rounds) and
# compares metrics.csv (the old build's columns but wall_s) and the final checkpoint byte for
# byte; where the checkpoints differ, `cimarl eval` of both on the same 200 test episodes says
# whether the policies act alike.
#   bash bench/bit_identity.sh OLD_CIMARL NEW_CIMARL [ALGORITHMS]
# Exit 1 if any run differs.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
old=${1:?usage: bash bench/bit_identity.sh OLD_CIMARL NEW_CIMARL [ALGORITHMS]}
new=${2:?usage: bash bench/bit_identity.sh OLD_CIMARL NEW_CIMARL [ALGORITHMS]}
algorithms=${3:-ddpg maddpg cimaddpg maac cimaac}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2) x $(nproc)"
status=0
for a in $algorithms; do
  for v in old new; do
    bin=$old
    [[ $v == new ]] && bin=$new
    echo "command: $bin train configs/${a}_sparse_spread.pbtxt --episodes 300 --set train.batch_size=128 --set train.warmup_transitions=2000 --set train.checkpoint_every_episodes=300 --out $work/${a}_$v"
    (cd "$root" && "$bin" train "configs/${a}_sparse_spread.pbtxt" --episodes 300 \
      --set train.batch_size=128 --set train.warmup_transitions=2000 \
      --set train.checkpoint_every_episodes=300 --out "$work/${a}_$v" --no-progress \
      >"$work/${a}_$v.log" 2>&1)
  done
  # The old build's columns (a newer build may add some), wall_s left out, from both files.
  for v in old new; do
    awk -F, -v OFS=, 'NR == FNR { if (FNR == 1) for (i = 1; i <= NF; i++) if ($i != "wall_s") want[++n] = $i; next }
      FNR == 1 { for (i = 1; i <= NF; i++) at[$i] = i }
      { line = ""; for (k = 1; k <= n; k++) line = line (k > 1 ? OFS : "") (want[k] in at ? $at[want[k]] : "MISSING"); print line }' \
      "$work/${a}_old/metrics.csv" "$work/${a}_$v/metrics.csv" >"$work/${a}_$v.csv"
  done
  ckpt=$(ls "$work/${a}_new/checkpoints/" | tail -n 1)
  m=identical c=identical
  cmp -s "$work/${a}_old.csv" "$work/${a}_new.csv" || { m=DIFFERENT; status=1; }
  if ! cmp -s "$work/${a}_old/checkpoints/$ckpt" "$work/${a}_new/checkpoints/$ckpt"; then
    e_old=$("$new" eval "$work/${a}_old" --episodes 200 --json 2>/dev/null | tail -n 1 | sed 's/"algorithm": "[^"]*", //')
    e_new=$("$new" eval "$work/${a}_new" --episodes 200 --json 2>/dev/null | tail -n 1 | sed 's/"algorithm": "[^"]*", //')
    if [[ $e_old == "$e_new" ]]; then
      c="different bytes (the newer format), same evaluation over 200 episodes"
    else
      c=DIFFERENT
      status=1
    fi
  fi
  printf '%-9s metrics.csv %s (%s lines, %s updates), %s %s\n' "$a" "$m" \
    "$(wc -l <"$work/${a}_new.csv")" "$(tail -n 1 "$work/${a}_new.csv" | cut -d, -f3)" "$ckpt" "$c"
done
exit $status
