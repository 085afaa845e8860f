#!/usr/bin/env bash
# Prints the calibration results of bench/calibrate.sh as a Markdown table: every variant,
# algorithm, tuning seed and training length, with the paper's DDPG and MADDPG rows and the
# distance of each (variant, length) from them (|dcov| + |ddist| summed over DDPG and MADDPG).
#   bash bench/calibration_table.sh SCENARIO
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
scenario=${1:?usage: bench/calibration_table.sh SCENARIO}
dir=${CIMARL_RUNS:-$root/runs}/calibrate_$scenario
case $scenario in
  sparse_spread) paper_ddpg="1.91 0.86" paper_maddpg="2.28 0.57" ;;
  sparse_domain) paper_ddpg="0.87 1.89" paper_maddpg="1.09 1.26" ;;
  *) echo "calibration_table.sh: unknown scenario '$scenario'" >&2; exit 2 ;;
esac
field() { sed -n "s/.*\"$2\": \([-0-9.e+]*\).*/\1/p" "$1"; }
echo "| variant | episodes | seed | DDPG coverage | DDPG distance | MADDPG coverage | MADDPG distance | gap to paper |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|"
for f in "$dir"/*_ddpg_s*.*.eval.json; do
  [[ -e $f ]] || continue
  base=$(basename "$f")
  variant=${base%%_ddpg_s*}
  rest=${base#*_ddpg_s}
  seed=${rest%%.*}
  episodes=$(echo "$rest" | cut -d. -f2)
  m="$dir/${variant}_maddpg_s$seed.$episodes.eval.json"
  dc=$(field "$f" coverage_mean) dd=$(field "$f" distance_mean)
  if [[ -s $m ]]; then
    mc=$(printf '%.3f' "$(field "$m" coverage_mean)") md=$(printf '%.3f' "$(field "$m" distance_mean)")
    gap=$(awk -v dc="$dc" -v dd="$dd" -v mc="$mc" -v md="$md" -v p="$paper_ddpg $paper_maddpg" \
      'function abs(x){return x<0?-x:x} BEGIN{split(p,q," "); printf "%.2f", abs(dc-q[1])+abs(dd-q[2])+abs(mc-q[3])+abs(md-q[4])}')
  else
    mc="-" md="-" gap="-"
  fi
  printf '| %s | %s | %s | %.3f | %.3f | %s | %s | %s |\n' "$variant" "$episodes" "$seed" "$dc" "$dd" "$mc" "$md" "$gap"
done | sort -t'|' -k2,2 -k3,3n
read -r a b <<<"$paper_ddpg"; read -r c d <<<"$paper_maddpg"
echo "| paper | | | $a | $b | $c | $d | |"
