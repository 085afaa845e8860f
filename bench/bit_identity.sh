#!/usr/bin/env bash
# Are two builds bit-identical on the particle tasks? Trains each algorithm on sparse_spread
# with both binaries (300 episodes, batch 128, warm-up 2000: about 55 update rounds) and
# compares metrics.csv (all columns but wall_s) and the final checkpoint byte for byte.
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
    cut -d, -f1-3,5- "$work/${a}_$v/metrics.csv" >"$work/${a}_$v.csv"  # column 4 is wall_s
  done
  ckpt=$(ls "$work/${a}_new/checkpoints/" | tail -n 1)
  m=identical c=identical
  cmp -s "$work/${a}_old.csv" "$work/${a}_new.csv" || { m=DIFFERENT; status=1; }
  cmp -s "$work/${a}_old/checkpoints/$ckpt" "$work/${a}_new/checkpoints/$ckpt" || { c=DIFFERENT; status=1; }
  printf '%-9s metrics.csv %s (%s lines, %s updates), %s %s\n' "$a" "$m" \
    "$(wc -l <"$work/${a}_new.csv")" "$(tail -n 1 "$work/${a}_new.csv" | cut -d, -f3)" "$ckpt" "$c"
done
exit $status
