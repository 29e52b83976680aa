#!/usr/bin/env bash
# What the instruction set costs: builds lie_benchmark and ekf_benchmark for
# each -march given (default: x86-64 x86-64-v2 x86-64-v3 native) in
# build/march-<name>, runs them in rounds (every build once per round, so that
# the machine's state is shared by all), and prints each benchmark's median
# time per build and its ratio to the first build.
#   scripts/compare_march.sh [--rounds=N] [MARCH...]
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=5
if [[ "${1:-}" == --rounds=* ]]; then
  rounds="${1#--rounds=}"
  shift
fi
marches=("$@")
[[ ${#marches[@]} -gt 0 ]] || marches=(x86-64 x86-64-v2 x86-64-v3 native)
scripts/install_deps.sh
for march in "${marches[@]}"; do
  cmake --preset release -B "build/march-$march" -DDCLIPSE_MARCH="$march" >/dev/null
  cmake --build "build/march-$march" -j"$(nproc)" --target lie_benchmark ekf_benchmark
done
out=$(mktemp -d)
for ((round = 1; round <= rounds; ++round)); do
  for march in "${marches[@]}"; do
    for bench in lie_benchmark ekf_benchmark; do
      echo "compare_march.sh: round $round/$rounds, $march $bench" >&2
      "build/march-$march/benchmarks/$bench" --benchmark_format=json \
        --benchmark_out="$out/$march.$bench.$round.json" >/dev/null
    done
  done
done
python=$(sed -n 's/^DCLIPSE_PYTHON:FILEPATH=//p' "build/march-${marches[0]}/CMakeCache.txt")
"${python:-/usr/bin/python3}" - "$out" "${marches[@]}" <<'PY'
import glob, json, statistics, sys
out, marches = sys.argv[1], sys.argv[2:]
times = {}  # (benchmark, march) -> [ns]
order = []
for march in marches:
    for path in sorted(glob.glob(f"{out}/{march}.*.json")):
        for b in json.load(open(path))["benchmarks"]:
            scale = {"ns": 1, "us": 1e3, "ms": 1e6}[b["time_unit"]]
            times.setdefault((b["name"], march), []).append(b["real_time"] * scale)
            if b["name"] not in order:
                order.append(b["name"])
print("| benchmark | " + " | ".join(f"{m} [ns]" for m in marches) + " | " +
      " | ".join(f"{m} / {marches[0]}" for m in marches[1:]) + " |")
print("|---" * (2 * len(marches)) + "|")
for name in order:
    med = [statistics.median(times[(name, m)]) for m in marches]
    print(f"| `{name}` | " + " | ".join(f"{t:.0f}" for t in med) + " | " +
          " | ".join(f"{t / med[0]:.2f}" for t in med[1:]) + " |")
PY
rm -rf "$out"
