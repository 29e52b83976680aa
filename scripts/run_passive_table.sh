#!/usr/bin/env bash
# The paper's passive-listening table: S1 with N = 3, 5, 9, 17 and the
# proposed method with and without passive listening (plus the centralized
# EKF and the SoTA), M trials each (default 200, the paper's setting), next to
# the paper's Table I. Installs and builds like run_simulation.sh.
#
#   scripts/run_passive_table.sh [TRIALS] [PROFILE]
#
# PROFILE: `defaults` (the simulator's default sensors; results/passive/) or
# a flagfile of sensor flags, such as experiments/profiles/paper.flags
# (results/passive_<its name>/).
set -euo pipefail
cd "$(dirname "$0")/.."
trials="${1:-200}"
profile="${2:-defaults}"
profile_flags=()
out_root="results/passive"
if [[ "$profile" != defaults ]]; then
  if [[ ! -r "$profile" ]]; then
    echo "run_passive_table.sh: profile '$profile' is not a readable flagfile (or 'defaults')" >&2
    exit 2
  fi
  profile_flags=(--flagfile="$profile")
  out_root="results/passive_$(basename "$profile" .flags)"
fi
scripts/install_deps.sh
cmake --preset release
cmake --build --preset release -j"$(nproc)" --target dclipse_sim
start=$(date +%s)
summaries=()
for n in 3 5 9 17; do
  out="$out_root/S1_N${n}"
  build/release/experiments/dclipse_sim "${profile_flags[@]}" --scenario=S1 --num_robots="$n" \
    --trials="$trials" --estimators=centralized,proposed,proposed_no_passive,sota,sota_no_passive \
    --output_dir="$out" --plot=false
  summaries+=("$out/summary.json")
done
python=$(sed -n 's/^DCLIPSE_PYTHON:FILEPATH=//p' build/release/CMakeCache.txt)
"${python:-/usr/bin/python3}" experiments/plots/table_passive.py "$out_root/table_passive.md" \
  "${summaries[@]}"
echo "run_passive_table.sh: $out_root/table_passive.md, done in $(( $(date +%s) - start )) s"
