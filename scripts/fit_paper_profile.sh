#!/usr/bin/env bash
# The Table I calibration (README, "The paper profile"): fits S1's unstated
# noise levels and ranging pattern to the paper's rows N = 3 and 17 and
# predicts the others (experiments/profiles/fit_paper_profile.py), writing
# results/paper_profile/{paper.flags,fit.md,fit.log}. The shipped
# experiments/profiles/paper.flags is this command's paper.flags. Extra
# arguments go to the fit script (--trials, --max-evals, --patterns, ...).
# Installs and builds like run_simulation.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh
cmake --preset release
cmake --build --preset release -j"$(nproc)" --target dclipse_sim
python=$(sed -n 's/^DCLIPSE_PYTHON:FILEPATH=//p' build/release/CMakeCache.txt)
start=$(date +%s)
"${python:-/usr/bin/python3}" experiments/profiles/fit_paper_profile.py \
  --sim build/release/experiments/dclipse_sim --out results/paper_profile "$@"
echo "fit_paper_profile.sh: results/paper_profile/, done in $(( $(date +%s) - start )) s"
