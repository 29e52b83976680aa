#!/usr/bin/env bash
# The paper's whole simulation study, timed, and the per-trial cost of every
# estimator for N = 3, 5, 9, 17 and 33. Installs and builds like
# run_simulation.sh.
#
#   scripts/run_study.sh [TRIALS] [COST_TRIALS]
#
# The study: S1 with N = 3, 5, 9, 17 and S2, TRIALS trials of 30 s each
# (default 200, the paper's M) with every estimator (the centralized EKF and
# batch, proposed, proposed_no_passive, sota, sota_no_passive), on all cores.
# Then S1 with N = 33, COST_TRIALS trials (default 2), for the cost table
# only. Writes results/study/<run>/summary.json, results/study/runs.tsv (each
# run's wall and CPU time) and results/study/study.md: the study's time and
# CPU utilization, and each estimator's wall time per trial against N with
# its growth (table_study.py).
set -euo pipefail
cd "$(dirname "$0")/.."
trials="${1:-200}"
cost_trials="${2:-2}"
for value in "$trials" "$cost_trials"; do
  if ! [[ "$value" =~ ^[1-9][0-9]*$ ]]; then
    echo "run_study.sh: trial counts must be positive integers, got '$value'" >&2
    exit 2
  fi
done
scripts/install_deps.sh
cmake --preset release
cmake --build --preset release -j"$(nproc)" --target dclipse_sim
out_root="results/study"
mkdir -p "$out_root"
runs="$out_root/runs.tsv"
printf 'run\tpart\tcores\twall_s\tuser_s\tsys_s\tsummary\n' >"$runs"
# One dclipse_sim run, timed by bash's `time` (wall, user and system CPU).
run() {
  local name="$1" part="$2" timing
  shift 2
  local out="$out_root/$name"
  timing=$(mktemp)
  {
    TIMEFORMAT='%R %U %S'
    time build/release/experiments/dclipse_sim "$@" --output_dir="$out" --plot=false 2>&3
  } 3>&2 2>"$timing"
  read -r wall user sys <"$timing"
  rm -f "$timing"
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$name" "$part" "$(nproc)" "$wall" "$user" "$sys" \
    "$out/summary.json" >>"$runs"
}
for n in 3 5 9 17; do
  run "S1_N$n" study --scenario=S1 --num_robots="$n" --trials="$trials"
done
run S2 study --scenario=S2 --num_robots=4 --trials="$trials"
run S1_N33 cost --scenario=S1 --num_robots=33 --trials="$cost_trials"
python=$(sed -n 's/^DCLIPSE_PYTHON:FILEPATH=//p' build/release/CMakeCache.txt)
"${python:-/usr/bin/python3}" experiments/plots/table_study.py "$out_root/study.md" "$runs"
cat "$out_root/study.md"
