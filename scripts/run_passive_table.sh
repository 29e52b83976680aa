#!/usr/bin/env bash
# The paper's passive-listening table: S1 with N = 3, 5, 9, 17 and the
# proposed method with and without passive listening (plus the centralized
# EKF), M trials each (default 200, the paper's setting; first argument to
# change it), then results/passive/table_passive.md. Installs and builds like
# run_simulation.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
trials="${1:-200}"
scripts/install_deps.sh
cmake --preset release
cmake --build --preset release -j"$(nproc)" --target dclipse_sim
start=$(date +%s)
summaries=()
for n in 3 5 9 17; do
  out="results/passive/S1_N${n}"
  build/release/experiments/dclipse_sim --scenario=S1 --num_robots="$n" --trials="$trials" \
    --estimators=centralized,proposed,proposed_no_passive,sota,sota_no_passive \
    --output_dir="$out" --plot=false
  summaries+=("$out/summary.json")
done
python=$(sed -n 's/^DCLIPSE_PYTHON:FILEPATH=//p' build/release/CMakeCache.txt)
"${python:-/usr/bin/python3}" experiments/plots/table_passive.py results/passive/table_passive.md \
  "${summaries[@]}"
echo "run_passive_table.sh: results/passive/table_passive.md, done in $(( $(date +%s) - start )) s"
