# Sourced by the bench scripts: one ddsperf publisher/subscriber pair on loopback.
#   run_ddsperf_pair CONFIG DOMAIN SECONDS SIZE DIR
# Prints both commands (the Cyclone configuration on the same command line), runs them under
# bash's `time` ("user sys real" in DIR/pub.time and DIR/sub.time), leaves their output in
# DIR/pub.out and DIR/sub.out, and sets ddsperf_rate to the subscriber's samples/s: the mean
# of its per-second rates after the first (discovery and start-up).
run_ddsperf_pair() {
  local config=$1 domain=$2 seconds=$3 size=$4 dir=$5
  local TIMEFORMAT='%U %S %R'
  local pub=(timeout $((seconds + 15)) ddsperf -i "$domain" -k all -D $((seconds + 2)) pub size "$size")
  local sub=(timeout $((seconds + 15)) ddsperf -i "$domain" -k all -D $((seconds + 1)) sub)
  echo "\$ CYCLONEDDS_URI=file://$config ${pub[*]} &"
  echo "\$ CYCLONEDDS_URI=file://$config ${sub[*]}"
  { time CYCLONEDDS_URI="file://$config" "${pub[@]}" >"$dir/pub.out" 2>&1; } 2>"$dir/pub.time" &
  local pub_job=$!
  { time CYCLONEDDS_URI="file://$config" "${sub[@]}" >"$dir/sub.out" 2>&1; } 2>"$dir/sub.time" || true
  wait "$pub_job" || true
  # Per-second lines: "... size 50800 total N lost L delta D lost L rate R kS/s ...".
  ddsperf_rate=$(awk '/size '"$size"' total/ { for (i = 1; i <= NF; ++i) if ($i == "rate") r = $(i + 1);
                   if (++n > 1) { sum += r; ++m } } END { if (m) printf "%.0f", sum / m * 1000; else print 0 }' \
    "$dir/sub.out")
}
