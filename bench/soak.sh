#!/usr/bin/env bash
# A soak with faults: `cimarl launch` with 2 workers for MINUTES minutes over loopback,
# SIGKILLing a random role (a worker, replay or the learner) at random intervals, sampling
# every role's memory; then `soak_check` judges the record against the spec's promises (no
# gaps on healthy stretches, replay losses only what its last snapshot allows, the learner
# never behind its last checkpoint, progress after every kill, flat memory).
# Results of a 30-minute run: docs/distributed.md, "Soak".
set -euo pipefail

usage() {
  cat <<'EOF'
usage: bench/soak.sh MINUTES [options]
  --workers N     rollout worker processes (default 2)
  --min-gap S     shortest interval between kills, seconds (default 20)
  --max-gap S     longest interval between kills, seconds (default 90)
  --seed S        seed of the kill schedule (default 1)
  --config FILE   launch config (default configs/launch_cimaddpg_sparse_spread.pbtxt)
  --out DIR       where the run and the record go (default runs/soak-<date>)
Environment: CIMARL_BIN (default build/cli/cimarl), SOAK_CHECK (default build/bench/soak_check).
DDS: the built-in loopback configuration, a domain claimed like the tests' (20..199).
Exit code: soak_check's (0 = every check held).
EOF
}

root=$(cd "$(dirname "$0")/.." && pwd)
minutes= workers=2 min_gap=20 max_gap=90 seed=1 out=
config=$root/configs/launch_cimaddpg_sparse_spread.pbtxt
while [ $# -gt 0 ]; do
  case $1 in
    -h|--help) usage; exit 0 ;;
    --workers) workers=$2; shift 2 ;;
    --min-gap) min_gap=$2; shift 2 ;;
    --max-gap) max_gap=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -*) echo "soak.sh: unknown option $1" >&2; usage >&2; exit 2 ;;
    *) [ -z "$minutes" ] || { echo "soak.sh: one MINUTES only" >&2; exit 2; }; minutes=$1; shift ;;
  esac
done
is_int() { [[ $1 =~ ^[0-9]+$ ]]; }
is_int "${minutes:-x}" && [ "$minutes" -ge 1 ] || { echo "soak.sh: MINUTES must be a whole number >= 1 (got '${minutes}')" >&2; exit 2; }
for v in workers min_gap max_gap seed; do
  is_int "${!v}" || { echo "soak.sh: --${v/_/-} must be a whole number (got '${!v}')" >&2; exit 2; }
done
[ "$workers" -ge 1 ] || { echo "soak.sh: --workers must be >= 1" >&2; exit 2; }
[ "$min_gap" -ge 5 ] && [ "$max_gap" -ge "$min_gap" ] ||
  { echo "soak.sh: need 5 <= --min-gap <= --max-gap (got $min_gap, $max_gap)" >&2; exit 2; }
[ -f "$config" ] || { echo "soak.sh: --config $config: no such file" >&2; exit 2; }
cimarl=${CIMARL_BIN:-$root/build/cli/cimarl}
check=${SOAK_CHECK:-$root/build/bench/soak_check}
for b in "$cimarl" "$check"; do [ -x "$b" ] || { echo "soak.sh: $b not built (deploy/build.sh)" >&2; exit 2; }; done
out=${out:-$root/runs/soak-$(date +%Y%m%d-%H%M%S)}
run=$out/run
rec=$out/record
mkdir -p "$rec"
[ ! -e "$run/status.jsonl" ] || { echo "soak.sh: $run already holds a run; pick another --out" >&2; exit 2; }
unset CYCLONEDDS_URI  # the built-in loopback configuration, nothing from the environment
. "$root/tests/support/claim_domain.sh"
claim_domain $$ || { echo "soak.sh: no free DDS domain in 20..199" >&2; exit 1; }

echo "machine: $(uname -n), $(nproc) cores, $(awk '/MemTotal/ {printf "%.0f GB", $2/1048576}' /proc/meminfo), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "soak: $minutes min, $workers workers, kills every ${min_gap}-${max_gap} s (seed $seed), domain $domain, into $out"
# Short periods so that every kill meets a recent snapshot and checkpoint; a replay that
# fills within minutes (memory must be flat after it); restarts are the point here, so
# launch must not give up on them.
sets=(--set replay.snapshot_period_s=10 --set dds.checkpoint_period_s=10
      --set dds.status_period_ms=200 --set train.replay_capacity=200000
      --set train.checkpoint_every_episodes=1000000)
cmd=("$cimarl" launch "$config" --workers "$workers" --out "$run" --episodes 1000000000
     --domain "$domain" --run-id "soak-$$" --eval-episodes 100 --no-progress
     --max-restarts 1000 --restart-window 1 "${sets[@]}")
echo "command: ${cmd[*]}"
"${cmd[@]}" >"$out/launch.out" 2>&1 &
launch_pid=$!
stop_launch() { kill -TERM "$launch_pid" 2>/dev/null || true; }
trap 'stop_launch; wait "$launch_pid" 2>/dev/null' INT TERM
trap 'kill -KILL "$launch_pid" 2>/dev/null || true' EXIT

lines() { [ -f "$run/status.jsonl" ] && wc -l <"$run/status.jsonl" || echo 0; }
last_time() { tail -1 "$run/status.jsonl" 2>/dev/null | jq -r '.time_s // 0' 2>/dev/null || echo 0; }
# The roles by name (replay, learner, worker0, worker1, ...) and the pid launch lists for one.
roles=(replay learner)
for k in $(seq 0 $((workers - 1))); do roles+=("worker$k"); done
role_pid() {
  local path=".$1"
  [[ $1 == worker* ]] && path=".workers[${1#worker}]"
  jq -r "$path" "$run/children.json" 2>/dev/null || echo -1
}
echo "time_s,role,pid,rss_kb" >"$rec/memory.csv"
sample_memory() {
  local t role pid rss
  t=$(last_time)
  for role in "${roles[@]}"; do
    pid=$(role_pid "$role")
    rss=$(awk '/VmRSS/ {print $2}' "/proc/$pid/status" 2>/dev/null) && [ -n "$rss" ] &&
      echo "$t,$role,$pid,$rss" >>"$rec/memory.csv"
  done
  return 0
}

# Training must be under way before the first kill.
deadline=$((SECONDS + 120))
until [ "$(tail -1 "$run/status.jsonl" 2>/dev/null | jq -r '.updates // 0' 2>/dev/null || echo 0)" -gt 10 ]; do
  kill -0 "$launch_pid" 2>/dev/null || { echo "soak.sh: launch ended early:"; tail -20 "$out/launch.out"; exit 1; }
  [ $SECONDS -lt $deadline ] || { echo "soak.sh: no updates within 120 s"; tail -20 "$out/launch.out"; exit 1; }
  sleep 1
done

RANDOM=$seed
end=$((SECONDS + minutes * 60))
next_kill=$((SECONDS + min_gap + RANDOM % (max_gap - min_gap + 1)))
kills=0
: >"$rec/events.jsonl"
while [ $SECONDS -lt $end ]; do
  kill -0 "$launch_pid" 2>/dev/null || { echo "soak.sh: launch ended during the soak:"; tail -20 "$out/launch.out"; break; }
  sample_memory
  if [ $SECONDS -ge $next_kill ] && [ $((SECONDS + 60)) -lt $end ]; then
    role=${roles[$((RANDOM % ${#roles[@]}))]}
    pid=$(role_pid "$role")
    if [ "$pid" -gt 0 ] 2>/dev/null && kill -KILL "$pid" 2>/dev/null; then
      kills=$((kills + 1))
      line=$(lines)
      extra=
      if [ "$role" = replay ]; then
        # Nothing writes the snapshot now; its head (state and buffer header) is what the
        # restart restores.
        head -c 1048576 "$run/replay_service.snapshot" >"$rec/snapshot-$kills.head" 2>/dev/null || true
        extra=", \"snapshot\": \"$rec/snapshot-$kills.head\""
      elif [ "$role" = learner ]; then
        newest=$(ls "$run/checkpoints" 2>/dev/null | grep '^ckpt-.*\.pb$' | sort | tail -1)
        cp "$run/checkpoints/$newest" "$rec/checkpoint-$kills.pb"
        old_resume=$(stat -c %Y.%s "$run/learner_resume.json" 2>/dev/null || echo none)
        # The restarted learner writes learner_resume.json when it has read a checkpoint.
        for _ in $(seq 1 300); do
          now_resume=$(stat -c %Y.%s "$run/learner_resume.json" 2>/dev/null || echo none)
          [ "$now_resume" != "$old_resume" ] && jq -e . "$run/learner_resume.json" >/dev/null 2>&1 && break
          sleep 0.2
        done
        cp "$run/learner_resume.json" "$rec/resume-$kills.json" 2>/dev/null || true
        extra=", \"checkpoint\": \"$rec/checkpoint-$kills.pb\", \"checkpoint_name\": \"$newest\", \"resume\": \"$rec/resume-$kills.json\""
      fi
      echo "{\"role\": \"$role\", \"pid\": $pid, \"line\": $line, \"wall\": \"$(date +%T)\"$extra}" >>"$rec/events.jsonl"
      printf '[soak] %s kill %d: %s (pid %s) at status line %s\n' "$(date +%T)" "$kills" "$role" "$pid" "$line"
    fi
    next_kill=$((SECONDS + min_gap + RANDOM % (max_gap - min_gap + 1)))
  fi
  if [ $((SECONDS % 60)) -eq 0 ]; then
    tail -1 "$run/status.jsonl" | jq -c '{time_s: (.time_s|floor), updates, env_steps, transitions_stored, transition_gaps, worker_restarts, replay_restarts, learner_restarts}' 2>/dev/null || true
  fi
  sleep 1
done

echo "[soak] $(date +%T) stopping the run ($kills kills)"
stop_launch
wait "$launch_pid" && code=0 || code=$?
echo "[soak] launch exited with $code; last line: $(tail -1 "$out/launch.out")"
"$check" --run "$run" --soak "$rec" | tee "$out/soak_check.txt"
exit "${PIPESTATUS[0]}"
