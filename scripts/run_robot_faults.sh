#!/bin/bash
# Robot processes under faults (issue 15; README, "Robots in processes of
# their own"): each case runs scripts/run_robots.sh on trial 0 of seeds
# 1..K, then prints one table row: the position aRMSE [m] and the NEES of
# the (observer, target) pairs averaged over the K runs (the "none" row is
# the reference without faults, on the same trials), beside the in-process
# run of the same trials with the same link faults (the launcher's
# sim/summary.json; its losses are LossyTransport's draws, not the robots'),
# with the deliveries lost per run and the 99% bounds of a K-run average
# NEES of 3 degrees of freedom. In the killed case robot 3 is killed
# half-way; its pairs (as a target: its belief carried by zero RMIs only)
# are shown apart.
#
#   scripts/run_robot_faults.sh [--seeds=K] [--num_robots=N] [--duration_s=D]
#                               [--real_time_factor=F] [--build_dir=DIR]
#                               [--output_dir=DIR] [--cases=a,b,..]
# Cases: none, consensus_10, consensus_30, rmi_10, rmi_30, late_13 (a mean
# delay of 50 ms, deadline 100 ms: exp(-2) late), real_time, killed.
set -u
repo="$(cd "$(dirname "$0")/.." && pwd)"
seeds=10
num_robots=3
duration_s=30
factor=3
build_dir="$repo/build/release"
output_dir="results/robot_faults"
cases="none,consensus_10,consensus_30,rmi_10,rmi_30,late_13,real_time,killed"
for arg in "$@"; do
  case "$arg" in
    --seeds=*) seeds="${arg#*=}" ;;
    --num_robots=*) num_robots="${arg#*=}" ;;
    --duration_s=*) duration_s="${arg#*=}" ;;
    --real_time_factor=*) factor="${arg#*=}" ;;
    --build_dir=*) build_dir="${arg#*=}" ;;
    --output_dir=*) output_dir="${arg#*=}" ;;
    --cases=*) cases="${arg#*=}" ;;
    *) echo "run_robot_faults.sh: unknown option '$arg' (see the script's header)" >&2; exit 2 ;;
  esac
done
kill_after=$(awk -v d="$duration_s" -v f="$factor" 'BEGIN { printf "%.2f", d / f / 2 }')

# The launcher's flags of a case.
flags_of() {
  case "$1" in
    none) echo "" ;;
    consensus_10) echo "-- --consensus_loss_probability=0.1" ;;
    consensus_30) echo "-- --consensus_loss_probability=0.3" ;;
    rmi_10) echo "-- --rmi_loss_probability=0.1" ;;
    rmi_30) echo "-- --rmi_loss_probability=0.3" ;;
    late_13) echo "-- --message_delay_s=0.05 --message_deadline_s=0.1" ;;
    real_time) echo "--clock=real_time --real_time_factor=$factor" ;;
    killed) echo "--clock=real_time --real_time_factor=$factor --kill=3@$kill_after" ;;
    *) return 1 ;;
  esac
}

IFS=, read -r -a case_list <<< "$cases"
for name in "${case_list[@]}"; do
  if ! flags_of "$name" > /dev/null; then
    echo "run_robot_faults.sh: unknown case '$name'" >&2; exit 2
  fi
done
mkdir -p "$output_dir" || exit 1
for name in "${case_list[@]}"; do
  read -r -a flags <<< "$(flags_of "$name")"
  for ((seed = 1; seed <= seeds; ++seed)); do
    dir="$output_dir/$name/seed_$seed"
    echo "run_robot_faults.sh: $name, seed $seed" >&2
    mkdir -p "$dir" || exit 1
    # --seed after "--" reaches dclipse_sim and every robot.
    extra=("${flags[@]}")
    if [[ " ${flags[*]} " != *" -- "* ]]; then extra+=(--); fi
    if ! "$repo/scripts/run_robots.sh" --build_dir="$build_dir" --output_dir="$dir" \
        --num_robots="$num_robots" --duration_s="$duration_s" "${extra[@]}" --seed="$seed" \
        > "$dir.log" 2>&1; then
      echo "run_robot_faults.sh: $name, seed $seed failed; see $dir.log" >&2; exit 1
    fi
  done
done

python3 - "$output_dir" "$seeds" "${case_list[@]}" <<'EOF'
import json
import sys

output_dir, seeds, cases = sys.argv[1], int(sys.argv[2]), sys.argv[3:]


def bounds(runs, dof=3, z=2.5758):
    """99% bounds of a mean over `runs` of NEES / dof (Wilson-Hilferty)."""
    k = runs * dof
    return [(1 - 2 / (9 * k) + s * z * (2 / (9 * k)) ** 0.5) ** 3 for s in (-1, 1)]


def pairs(summary):
    with open(summary) as f:
        estimator = json.load(f)["estimators"][0]
    return estimator, {(e["observer"], e["target"]): e for e in estimator["estimates"]}


def cell(runs, keep):
    """aRMSE [m] / NEES averaged over the runs, over the kept pairs (their range)."""
    nees, armse = {}, []
    for run in runs:
        for pair, e in run.items():
            if keep(pair):
                nees.setdefault(pair, []).append(e["nees"])
                armse.append(e["position_armse_m"])
    per_pair = [sum(v) / len(v) for v in nees.values()]
    return (f"{sum(armse) / len(armse):.4f} / {sum(per_pair) / len(per_pair):.2f} "
            f"({min(per_pair):.2f}-{max(per_pair):.2f})")


lower, upper = bounds(seeds)
print(f"{seeds} runs per case; the 99% bounds of a NEES averaged over them: "
      f"[{lower:.2f}, {upper:.2f}]")
print("| case | robot processes: aRMSE [m] / NEES (pairs' range) "
      "| in process, the same link faults | deliveries lost per run |")
print("|---|---|---|---|")
for name in cases:
    faulty, clean, lost = [], [], []
    for seed in range(1, seeds + 1):
        estimator, run = pairs(f"{output_dir}/{name}/seed_{seed}/summary.json")
        faulty.append(run)
        clean.append(pairs(f"{output_dir}/{name}/seed_{seed}/sim/summary.json")[1])
        lost.append(estimator["deliveries_lost"])
    if name == "killed":
        alive = lambda pair: 3 not in pair
        print(f"| killed: pairs without robot 3 | {cell(faulty, alive)} | {cell(clean, alive)} "
              f"| {sum(lost) / len(lost):.0f} |")
        target = lambda pair: pair[1] == 3
        print(f"| killed: robot 3 as a target | {cell(faulty, target)} | "
              f"{cell(clean, target)} | |")
    else:
        every = lambda pair: True
        print(f"| {name} | {cell(faulty, every)} | {cell(clean, every)} "
              f"| {sum(lost) / len(lost):.0f} |")
EOF
