#!/usr/bin/env bash
# Compiles every translation unit of the project (all targets: libraries,
# binaries, tests, benchmarks) with warnings as errors for instruction sets
# other than the tested baseline build: AVX-512 code generation
# (-march=x86-64-v4) and this machine's CPU (-march=native). Compile only:
# the x86-64-v4 preset lists the tests at ctest time (gtest discovery mode
# PRE_TEST) rather than by running them after the build, so it builds on a
# machine without AVX-512 (where its binaries stop on an illegal
# instruction). CI runs it after `scripts/test.sh --preset=ci`, so that a
# warning that only another CPU's code generation triggers fails here first.
#   scripts/compile_check.sh [PRESET...]   (default: ci-x86-64-v4 ci-native)
set -euo pipefail
cd "$(dirname "$0")/.."
presets=("$@")
[[ ${#presets[@]} -gt 0 ]] || presets=(ci-x86-64-v4 ci-native)
scripts/install_deps.sh
for preset in "${presets[@]}"; do
  start=$(date +%s)
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" -j"$(nproc)"
  echo "compile_check.sh: $preset compiled without warnings in $(( $(date +%s) - start )) s"
done
