#!/bin/sh
# dclipse_sim and dclipse_miluv under `mpirun -n 2` on this machine: the same
# summary.json (every result, exactly; timing fields left out) and time
# series as one process, for a trial count that 2 does not divide (with lost
# messages), for fewer trials than ranks, over DDS and for dclipse_miluv's
# one trial; rank 0's progress line counts the other rank's trials; a
# failure on any rank ends the job with a non-zero status and the rank in
# the message, and nothing hangs.
#   mpi_study_test.sh <mpiexec> <python3> <dclipse_sim> <dclipse_miluv>
set -u
mpiexec="$1"
python="$2"
sim="$3"
miluv="$4"
same_summary="$(dirname "$0")/same_summary.py"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
failures=0

# --oversubscribe: two ranks even where Open MPI counts one slot (a 1-core
#   machine, or a hostfile's slots).
# --bind-to none: by default mpirun pins each rank to a core; the ranks must
#   not share the cores of the other tests running alongside as pinned ones.
# btl self,vader with no single-copy mechanism: shared memory on this host
#   only, copied through its buffers; containers often forbid the
#   process_vm_readv (ptrace) that vader's default, CMA, uses for large
#   messages.
# --allow-run-as-root: Open MPI refuses root without it (this container).
mpirun_options="--oversubscribe --bind-to none --mca btl self,vader \
  --mca btl_vader_single_copy_mechanism none"
if [ "$(id -u)" -eq 0 ]; then mpirun_options="$mpirun_options --allow-run-as-root"; fi

# run <log> <what> <command...>: runs it with a time limit (a hang fails).
run() {
  log="$1"
  what="$2"
  shift 2
  timeout 120 "$@" > "$log" 2>&1
  status=$?
  if [ "$status" -eq 124 ]; then
    echo "FAIL: $what did not end within 120 s:"
    cat "$log"
    failures=$((failures + 1))
  fi
  return "$status"
}

# Unquoted where used: word splitting gives the options. In a sanitizer
# build (debug-sanitize) LeakSanitizer reports Open MPI's own allocations,
# which MPI_Finalize does not free (about 120 KB per rank), as leaks: off for
# the ranks only.
mpirun2="env ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0 $mpiexec $mpirun_options -n 2"

# expect_same <name> <program> <flags...>: one process, then two ranks.
expect_same() {
  name="$1"
  program="$2"
  shift 2
  if ! run "$dir/$name.one.log" "$name, one process" "$program" "$@" --plot=false \
      --progress=false --threads=1 --output_dir="$dir/$name.one"; then
    echo "FAIL: $name, one process:"
    cat "$dir/$name.one.log"
    failures=$((failures + 1))
    return
  fi
  if ! run "$dir/$name.two.log" "$name, two ranks" $mpirun2 "$program" "$@" --plot=false \
      --progress=false --threads=1 --output_dir="$dir/$name.two"; then
    echo "FAIL: $name, two ranks:"
    cat "$dir/$name.two.log"
    failures=$((failures + 1))
    return
  fi
  if ! "$python" "$same_summary" "$dir/$name.one/summary.json" "$dir/$name.two/summary.json"; then
    echo "FAIL: $name: summary.json differs between one process and two ranks"
    failures=$((failures + 1))
  elif ! diff -r "$dir/$name.one/timeseries" "$dir/$name.two/timeseries" > /dev/null; then
    echo "FAIL: $name: the time series differ between one process and two ranks"
    failures=$((failures + 1))
  elif ! grep -q '"ranks": 2' "$dir/$name.two/summary.json"; then
    echo "FAIL: $name: the two-rank summary does not record its 2 ranks"
    failures=$((failures + 1))
  elif [ "$(grep -c '^estimator  ' "$dir/$name.two.log")" -ne 1 ]; then
    echo "FAIL: $name: the table is not printed once (by rank 0):"
    cat "$dir/$name.two.log"
    failures=$((failures + 1))
  else
    echo "ok: $name: the same results from one process and from two ranks"
  fi
}

# S1, N = 3, every estimator: 3 trials over 2 ranks (with a tenth of the
# consensus messages lost: deliveries_lost counts), and 1 trial over 2.
expect_same s1_3_trials "$sim" --scenario=S1 --num_robots=3 --trials=3 --duration_s=2 \
  --consensus_loss_probability=0.1
expect_same s1_1_trial "$sim" --scenario=S1 --num_robots=3 --trials=1 --duration_s=1
# The distributed estimators over DDS: every rank's trials in their own
# partitions, on the loopback configuration (CYCLONEDDS_URI, set by ctest).
case "${CYCLONEDDS_URI:-}" in
  *loopback.xml)
    expect_same s1_dds "$sim" --scenario=S1 --num_robots=3 --trials=3 --duration_s=1 \
      --estimators=centralized,proposed,sota --transport=dds ;;
  *)
    echo "FAIL: CYCLONEDDS_URI is '${CYCLONEDDS_URI:-}', not comm/loopback.xml"
    failures=$((failures + 1)) ;;
esac
# dclipse_miluv's synthetic experiment (written by rank 0 alone), its one
# trial on rank 0.
expect_same miluv "$miluv" --duration_s=4 --consensus_rate_hz=2

# Rank 0's progress line counts rank 1's trials too.
run "$dir/progress.log" "the progress run" $mpirun2 "$sim" --trials=4 --duration_s=0.5 \
  --estimators=centralized --plot=false --threads=1 --output_dir="$dir/progress"
if ! tr '\r' '\n' < "$dir/progress.log" | grep -q "^trials 4/4 "; then
  echo "FAIL: the progress line does not reach 4/4 trials:"
  cat "$dir/progress.log"
  failures=$((failures + 1))
fi

# expect_failure <status> <message fragment> <what> <flags...>: under two
# ranks the job ends with <status> and the rank in the message.
expect_failure() {
  expected_status="$1"
  expected="$2"
  what="$3"
  shift 3
  run "$dir/failure.log" "$what" $mpirun2 "$sim" --plot=false --progress=false --threads=1 "$@"
  status=$?
  if [ "$status" -eq 124 ]; then
    return
  elif [ "$status" -ne "$expected_status" ]; then
    echo "FAIL: $what: exit status $status, expected $expected_status:"
    cat "$dir/failure.log"
    failures=$((failures + 1))
  elif ! grep -qE -- "$expected" "$dir/failure.log"; then
    echo "FAIL: $what: no '$expected' in:"
    cat "$dir/failure.log"
    failures=$((failures + 1))
  else
    echo "ok: $what -> status $status"
  fi
}
expect_failure 2 "dclipse_sim: rank [01] of 2: --trials=0: must be >= 1" "a bad flag on every rank" \
  --trials=0
# Every trial of a distributed estimator evaluated between ranging epochs
# throws, on both ranks.
expect_failure 1 "dclipse_sim: rank [01] of 2: error: proposed: at evaluation time" \
  "a failing trial" --trials=3 --duration_s=0.2 --eval_rate_hz=100 --estimators=proposed \
  --output_dir="$dir/failing"
# Only rank 0 writes: it fails after rank 1 has finished its trials.
touch "$dir/not_a_directory"
expect_failure 1 "dclipse_sim: rank 0 of 2: error: .*Not a directory" \
  "rank 0 failing to write while rank 1 waits" --trials=3 --duration_s=0.5 \
  --estimators=centralized --output_dir="$dir/not_a_directory/out"

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
