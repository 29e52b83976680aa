#!/usr/bin/env bash
# The test command of the README: installs missing Debian packages, configures
# and builds a preset (default `release`: baseline x86-64, warnings shown but
# not errors), and runs the default ctest suite (everything but the long Monte
# Carlo checks, which have the label `montecarlo`).
#   scripts/test.sh [--preset=NAME] [ctest arguments]
# --preset=ci is the same build with warnings as errors (what CI runs);
# --preset=release-native builds for this machine's CPU.
set -euo pipefail
cd "$(dirname "$0")/.."
preset=release
if [[ "${1:-}" == --preset=* ]]; then
  preset="${1#--preset=}"
  shift
fi
scripts/install_deps.sh
cmake --preset "$preset"
cmake --build --preset "$preset" -j"$(nproc)"
ctest --preset "$preset" -j"$(nproc)" "$@"
