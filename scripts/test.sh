#!/usr/bin/env bash
# The test command of the README: installs missing Debian packages, configures
# and builds the release preset, and runs the default ctest suite (everything
# but the long Monte Carlo checks, which have the label `montecarlo`).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh
cmake --preset release
cmake --build --preset release -j"$(nproc)"
ctest --preset release -j"$(nproc)" "$@"
