#!/usr/bin/env bash
# The paper's Figure 5 from the runs of bench/turtlebot3_runs.sh: (a) the training episode
# return and (b) the success rate of the periodic evaluations (20 greedy test episodes every
# 1000 training episodes, eval/* in metrics.csv), against training episodes; per algorithm the
# mean over its seeds as a line and one standard deviation as a band. Drawn with gnuplot as
# PNG and SVG.
#   bash bench/turtlebot3_figures.sh RUNS_DIR OUT_DIR [ALGORITHMS]
#   e.g. bash bench/turtlebot3_figures.sh runs/turtlebot3_6000 docs/results/turtlebot3/figures "cimaddpg maddpg"
# RUNS_DIR holds <algo>_s<seed>/metrics.csv; writes OUT_DIR/turtlebot3_{return,success}.{dat,gp,png,svg}.
set -euo pipefail
[[ ${1:-} == -h || ${1:-} == --help || $# -lt 2 ]] && { sed -n 2,9p "$0" | sed 's/^# \{0,1\}//'; exit 0; }
runs=$1
out=$2
algorithms=${3:-cimaddpg maddpg}
command -v gnuplot >/dev/null || { echo "turtlebot3_figures.sh: gnuplot is missing (deploy/install-deps.sh installs it)" >&2; exit 2; }
mkdir -p "$out"

# Column number of a header name in a CSV file.
column_of() {  # file name
  head -n 1 "$1" | tr ',' '\n' | grep -nx "$2" | cut -d: -f1
}
# One block per algorithm: episode, mean, std over the seeds that logged that episode,
# seeds. For the return, a moving mean over the last `window` logged lines of each seed.
series() {  # value_column episode_column window
  local value=$1 episode=$2 window=$3 first=1
  for a in $algorithms; do
    local files=("$runs/${a}"_s*/metrics.csv)
    [[ -e ${files[0]} ]] || { echo "turtlebot3_figures.sh: no $runs/${a}_s*/metrics.csv" >&2; exit 2; }
    ((first)) || printf '\n\n'
    first=0
    echo "# $a: ${#files[@]} seeds (${files[*]})"
    for f in "${files[@]}"; do
      local vc ec
      vc=$(column_of "$f" "$value")
      ec=$(column_of "$f" "$episode")
      [[ -n $vc && -n $ec ]] || { echo "turtlebot3_figures.sh: $f has no column $value or $episode" >&2; exit 2; }
      awk -F, -v vc="$vc" -v ec="$ec" -v w="$window" 'NR > 1 && $ec != "" && $ec > 0 {
          if ($ec == last) next; last = $ec
          n++; buf[n % w] = $vc; sum = 0; k = (n < w ? n : w)
          for (i = 0; i < k; i++) sum += buf[(n - i) % w]
          print $ec, sum / k }' "$f"
    done | awk '{ n[$1]++; s[$1] += $2; q[$1] += $2 * $2 }
        END { for (e in n) { m = s[e] / n[e]; v = q[e] / n[e] - m * m; if (v < 0) v = 0;
                             printf "%s %.6g %.6g %d\n", e, m, sqrt(v), n[e] } }' | sort -n
  done
}
plot() {  # name title ylabel
  local name=$1 title=$2 ylabel=$3 colors=('#1f77b4' '#2ca02c' '#d62728' '#ff7f0e') i=0 lines=()
  for a in $algorithms; do
    local c=${colors[i % 4]} label
    label=$(tr '[:lower:]' '[:upper:]' <<<"$a")
    lines+=("'$name.dat' index $i using 1:(\$2-\$3):(\$2+\$3) with filledcurves fc rgb '$c' fs transparent solid 0.2 noborder notitle")
    lines+=("'' index $i using 1:2 with linespoints lc rgb '$c' lw 2 pt 7 ps 0.6 title '$label'")
    i=$((i + 1))
  done
  {
    echo "# turtlebot3_nav: $title (written by bench/turtlebot3_figures.sh; run in this directory)"
    echo "set title 'turtlebot3_nav: $title' noenhanced"
    echo "set xlabel 'training episodes'"
    echo "set ylabel '$ylabel'"
    echo "set key top left noenhanced"
    echo "set grid"
    echo "set terminal pngcairo size 960,600 font 'Sans,11'"
    echo "set output '$name.png'"
    local IFS=$'\n'
    echo "plot $(sed 's/$/, \\/' <<<"${lines[*]}" | sed '$ s/, \\$//')"
    echo "set output"
    echo "set terminal svg size 960,600 dynamic font 'Sans,11'"
    echo "set output '$name.svg'"
    echo "replot"
    echo "set output"
  } >"$out/$name.gp"
  (cd "$out" && gnuplot "$name.gp")
  echo "wrote $out/$name.png and $out/$name.svg"
}
series return episode 10 >"$out/turtlebot3_return.dat"
plot turtlebot3_return "training episode return (moving mean of 10 logged lines), mean ± 1 std over seeds" "episode return (per robot: +10 reached, -10 collided)"
series eval/success_rate eval/episode 1 >"$out/turtlebot3_success.dat"
plot turtlebot3_success "success rate of the periodic evaluations (20 greedy episodes), mean ± 1 std over seeds" "success rate"
