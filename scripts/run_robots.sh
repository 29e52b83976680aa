#!/bin/bash
# A team of robot processes over DDS on this machine (issue 15): writes
# trial 0's per-robot streams and the evaluation times with dclipse_sim (or
# dclipse_miluv), starts one dclipse_robot per
# robot on comm/loopback.xml (and, in lockstep, the coordinator), shows a
# progress line, waits, and gathers the robots' estimates into one
# summary.json (the same binary with --robot_estimates: the usual result
# files, scored against the trial's truth). If one process fails (or on Ctrl-C) it
# stops every process it started and exits 1; a robot killed on purpose
# (--kill) is not a failure, and the others carry on without it.
#
#   scripts/run_robots.sh [options] [-- flags for dclipse_sim (or dclipse_miluv) and every robot]
#     --build_dir=DIR    the build's folder (default build/release)
#     --output_dir=DIR   where streams/, logs/ and robot_<k>.estimates go
#                        (default results/robots)
#     --scenario=S1|S2|miluv_0b|miluv   dclipse_sim's scenarios, or miluv:
#                        dclipse_miluv's MILUV experiment (its flags in --data_flags)
#     --num_robots=N     (dclipse_sim's; MILUV has 3)  --duration_s=D (default 10)
#     --estimator=NAME   proposed (default), proposed_no_passive, sota, sota_no_passive
#     --eval_rate_hz=R   the evaluation rate (by default the scenario's)
#     --robot_flags="F.."  more flags for the robots only (e.g. --timeout_s=5)
#     --data_flags="F.."   more flags for dclipse_sim or dclipse_miluv only
#                        (e.g. "--miluv_root=/data/miluv --experiment=default_3_random_0b")
#     --clock=lockstep|real_time   the robots' clock (default lockstep)
#     --real_time_factor=F         real time: trial seconds per wall second (1)
#     --kill=K@S         kill robot K (SIGKILL) S wall seconds after the start
#     --session=NAME     the DDS partition (default: unique to this run)
#     --robot_wrapper="CMD.."  a command each robot runs under, {k} its id (e.g.
#                        "ip netns exec robot_{k} env CYCLONEDDS_URI=file:///cfg/{k}.xml",
#                        test/experiments/robot_netns_test.sh)
# The proposed method's CI weight is the binary's default for the scenario
# (trace; 0.5 in miluv_0b and MILUV) unless --omega is among the flags after --.
#
#   scripts/run_robots.sh --num_robots=3 --duration_s=10
#   scripts/run_robots.sh --scenario=miluv_0b
#   scripts/run_robots.sh --scenario=miluv --data_flags="--miluv_root=../shared/datasets/miluv"
#
# Output: <output_dir>/robot_<k>.estimates (experiments/robot_process.h),
# <output_dir>/estimates.list (their paths, one a line, robot order; a killed
# robot's is missing), <output_dir>/summary.json and timeseries/ (the
# robots' estimates scored), the streams, and each process's log in
# <output_dir>/logs/.
set -u
repo="$(cd "$(dirname "$0")/.." && pwd)"
build_dir="$repo/build/release"
output_dir="results/robots"
scenario=S1
num_robots=3
duration_s=10
estimator=proposed
eval_rate_hz=""
robot_flags=""
data_flags=""
clock=lockstep
real_time_factor=1
kill_robot=""
kill_after=""
robot_wrapper=""
session="dclipse-robots-$$-$(date +%s%N)"
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --build_dir=*) build_dir="${1#*=}" ;;
    --output_dir=*) output_dir="${1#*=}" ;;
    --scenario=*) scenario="${1#*=}" ;;
    --num_robots=*) num_robots="${1#*=}" ;;
    --duration_s=*) duration_s="${1#*=}" ;;
    --estimator=*) estimator="${1#*=}" ;;
    --eval_rate_hz=*) eval_rate_hz="${1#*=}" ;;
    --robot_flags=*) robot_flags="${1#*=}" ;;
    --data_flags=*) data_flags="${1#*=}" ;;
    --clock=*) clock="${1#*=}" ;;
    --real_time_factor=*) real_time_factor="${1#*=}" ;;
    --kill=*@*) kill_robot="${1#*=}"; kill_after="${kill_robot#*@}"; kill_robot="${kill_robot%@*}" ;;
    --session=*) session="${1#*=}" ;;
    --robot_wrapper=*) robot_wrapper="${1#*=}" ;;
    --) shift; extra=("$@"); break ;;
    *) echo "run_robots.sh: unknown option '$1' (see the script's header)" >&2; exit 2 ;;
  esac
  shift
done
if [ "$clock" != lockstep ] && [ "$clock" != real_time ]; then
  echo "run_robots.sh: --clock=$clock: expected lockstep or real_time" >&2; exit 2
fi
omega=trace
case "$scenario" in
  S1 | S2) ;;
  miluv_0b) omega=0.5 ;;
  miluv) omega=0.5 ;;
  *) echo "run_robots.sh: --scenario=$scenario: expected S1, S2, miluv_0b or miluv" >&2; exit 2 ;;
esac
if [ "$scenario" = miluv ]; then
  data="$build_dir/experiments/dclipse_miluv"
  data_args=()
else
  data="$build_dir/experiments/dclipse_sim"
  data_args=(--scenario="$scenario" --num_robots="$num_robots" --trials=1)
fi
data_args+=(--duration_s="$duration_s" --estimators="$estimator" --plot=false --progress=false)
if [ -n "$eval_rate_hz" ]; then data_args+=(--eval_rate_hz="$eval_rate_hz"); fi
read -r -a data_extra <<< "$data_flags"
robot="$build_dir/experiments/dclipse_robot"
for binary in "$data" "$robot"; do
  if [ ! -x "$binary" ]; then echo "run_robots.sh: $binary is not built" >&2; exit 2; fi
done
export CYCLONEDDS_URI="${CYCLONEDDS_URI:-file://$repo/comm/loopback.xml}"
mkdir -p "$output_dir/logs" || exit 1
rm -rf "$output_dir"/robot_*.estimates "$output_dir/estimates.list" "$output_dir/streams"

echo "run_robots.sh: writing the streams ($scenario, $duration_s s)"
if ! "$data" "${data_args[@]}" --output_dir="$output_dir/sim" \
    --write_robot_streams="$output_dir/streams" "${data_extra[@]}" "${extra[@]}" \
    > "$output_dir/logs/sim.log" 2>&1; then
  echo "run_robots.sh: $(basename "$data") failed:" >&2; tail -5 "$output_dir/logs/sim.log" >&2
  exit 1
fi
num_robots=$(find "$output_dir/streams" -name 'robot_*.stream' | wc -l)

pids=()
names=()
stop_all() {
  for pid in "${pids[@]}"; do kill "$pid" 2> /dev/null; done
  wait 2> /dev/null
}
interrupted() {
  echo "run_robots.sh: interrupted, stopping every process" >&2
  stop_all
  exit 1
}
trap interrupted INT TERM
rm -f "$output_dir/logs/coordinator.log"
if [ "$clock" = lockstep ]; then
  "$robot" --mode=coordinator --num_robots="$num_robots" --session="$session" \
    > "$output_dir/logs/coordinator.log" 2>&1 &
  pids+=($!); names+=(coordinator)
fi
robot_pid=()
for ((k = 1; k <= num_robots; ++k)); do
  read -r -a wrapper <<< "${robot_wrapper//\{k\}/$k}"
  "${wrapper[@]}" "$robot" --id="$k" --stream="$output_dir/streams/robot_$k.stream" \
    --output="$output_dir/robot_$k.estimates" --session="$session" --estimators="$estimator" \
    --eval_times="$output_dir/streams/evaluation_times" --omega="$omega" --clock="$clock" --real_time_factor="$real_time_factor" "${extra[@]}" \
    $robot_flags > "$output_dir/logs/robot_$k.log" 2>&1 &
  pids+=($!); names+=("robot $k"); robot_pid[$k]=$!
done
echo "${pids[@]}" > "$output_dir/logs/pids"
echo "run_robots.sh: started $num_robots robots ($clock)${kill_robot:+, robot $kill_robot to be killed after $kill_after s} (session $session)"
killed_pid=""

start=$(date +%s)
start_ns=$(date +%s%N)
declare -A ended
shown=""
while :; do
  alive=0
  for i in "${!pids[@]}"; do
    pid="${pids[$i]}"
    if [ -n "${ended[$pid]:-}" ]; then continue; fi
    if kill -0 "$pid" 2> /dev/null; then alive=$((alive + 1)); continue; fi
    wait "$pid"
    status=$?
    ended[$pid]=1
    if [ "$pid" = "$killed_pid" ]; then continue; fi
    if [ "$status" -ne 0 ]; then
      echo "run_robots.sh: ${names[$i]} failed (exit status $status), stopping every process:" >&2
      tail -5 "$output_dir/logs/${names[$i]// /_}.log" >&2
      stop_all
      exit 1
    fi
  done
  if [ "$alive" -eq 0 ]; then break; fi
  if [ -n "$kill_robot" ] && [ -z "$killed_pid" ] &&
     awk -v now="$(date +%s%N)" -v t0="$start_ns" -v s="$kill_after" \
       'BEGIN { exit !((now - t0) / 1e9 >= s) }'; then
    killed_pid="${robot_pid[$kill_robot]}"
    kill -KILL "$killed_pid" 2> /dev/null
    echo "run_robots.sh: killed robot $kill_robot (pid $killed_pid) as asked"
  fi
  # The coordinator's ticks in lockstep, robot 1's trial time in real time.
  progress=$(grep -h "tick\|robot 1: t = " "$output_dir/logs/coordinator.log" \
    "$output_dir/logs/robot_1.log" 2> /dev/null | tail -n 1)
  if [ -n "$progress" ] && [ "$progress" != "$shown" ]; then
    echo "run_robots.sh: $(( $(date +%s) - start )) s: $alive processes running; $progress"
    shown="$progress"
  fi
  sleep 0.2
done

for ((k = 1; k <= num_robots; ++k)); do
  if [ -f "$output_dir/robot_$k.estimates" ]; then
    echo "$output_dir/robot_$k.estimates" >> "$output_dir/estimates.list"
  fi
done
echo "run_robots.sh: every process done in $(( $(date +%s) - start )) s; estimates listed in" \
     "$output_dir/estimates.list"
if ! "$data" "${data_args[@]}" --output_dir="$output_dir" \
    --robot_estimates="$output_dir/estimates.list" "${data_extra[@]}" "${extra[@]}" \
    > "$output_dir/logs/gather.log" 2>&1; then
  echo "run_robots.sh: gathering the estimates failed:" >&2
  tail -5 "$output_dir/logs/gather.log" >&2; exit 1
fi
echo "run_robots.sh: the robots' estimates scored in $output_dir/summary.json"
