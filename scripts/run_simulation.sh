#!/usr/bin/env bash
# The main command of the README: installs missing Debian packages, configures
# and builds the release preset's experiment binary, and runs the paper's
# simulation S1 with N = 3 robots (a small default number of trials), writing
# summary.json, time series and figures into results/S1_N3 (printed at the
# end). Extra arguments go to dclipse_sim, e.g. --trials=200 or
# --output_dir=elsewhere; `dclipse_sim --help` lists every flag.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh
cmake --preset release
cmake --build --preset release -j"$(nproc)" --target dclipse_sim
start=$(date +%s)
build/release/experiments/dclipse_sim --scenario=S1 --num_robots=3 --trials=20 \
  --output_dir=results/S1_N3 "$@"
echo "run_simulation.sh: done in $(( $(date +%s) - start )) s"
