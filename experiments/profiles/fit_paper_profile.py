#!/usr/bin/env python3
"""Calibrates the simulation parameters the paper does not state to its Table I.

Usage: fit_paper_profile.py --sim BUILD/experiments/dclipse_sim --out DIR
           [--trials 20] [--seed 1] [--patterns all_pairs,tag_pair_in_turn,initiator_in_turn]
           [--max-evals 40] [--tolerance 1e-4] [--threads 0]

Table I (tab:sim_rmse_comparison_1) gives robot 1's position aRMSE-bar in S1 as
estimated by itself and by its neighbours, with and without passive listening,
for N = 3, 5, 9, 17. The paper states the sensor rates but not the noise levels
nor what a ranging epoch holds. This script

1. fits gyro_std, speed_std, gps_std and range_std, for each range pattern, to
   the rows N = 3 and N = 17 without passive listening (self and neighbours:
   four numbers, four parameters) by Nelder-Mead on the logarithms of the
   parameters, minimising the sum of squared log-ratios to the paper's values;
   every evaluation runs `dclipse_sim --estimators=proposed_no_passive` on the
   same seeded trials (common random numbers: the objective is a smooth
   function of the parameters), and every parameter is held inside the box of
   physically plausible values below;
2. keeps the pattern with the smallest misfit, writes its flags to
   DIR/paper.flags (a gflags flagfile for `dclipse_sim --flagfile=`);
3. predicts, without refitting, the rows N = 5 and N = 9 and the "with
   passive" columns of every row, and writes the table of fitted and predicted
   values against the paper's, with the relative errors, to DIR/fit.md.

Exit status 2 with one line naming the argument or the file on bad input.
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "plots"))
from table_passive import PAPER, robot1_armse  # noqa: E402

FIT_TEAMS = (3, 17)
PREDICT_TEAMS = (3, 5, 9, 17)

# name, start (a first guess by hand, issue 12), lower, upper: the plausible
# box (README, "The paper profile").
#   gyro_std, rad/s per 100 Hz sample: MEMS gyroscopes to a worn one;
#   speed_std, m/s per sample: 0.2% to 20% of the 1 m/s mean speed;
#   gps_std, m per axis: RTK (5 mm) to a good single-frequency fix;
#   range_std, m: the best UWB ranging to twice the real MILUV sample's 0.18 m.
PARAMETERS = (
    ("gyro_std", 0.1, 1e-3, 0.2),
    ("speed_std", 0.1, 2e-3, 0.2),
    ("gps_std", 0.01, 5e-3, 0.5),
    ("range_std", 0.1, 0.02, 0.36),
)
PATTERNS = ("all_pairs", "tag_pair_in_turn", "initiator_in_turn")


def fail(message):
    print(f"fit_paper_profile.py: error: {message}", file=sys.stderr)
    sys.exit(2)


def flags_of(values, pattern):
    flags = [f"--{name}={value:.6g}" for (name, *_), value in zip(PARAMETERS, values)]
    return flags + [f"--range_pattern={pattern}"]


class Simulator:
    """Runs dclipse_sim on S1 and reads robot 1's row of the table."""

    def __init__(self, args):
        self.args = args
        self.runs = 0

    def row(self, flags, num_robots, estimators):
        out = os.path.join(self.args.out, "runs", f"run{self.runs}")
        self.runs += 1
        command = [self.args.sim, "--scenario=S1", f"--num_robots={num_robots}",
                   f"--trials={self.args.trials}", f"--seed={self.args.seed}",
                   f"--threads={self.args.threads}", f"--estimators={','.join(estimators)}",
                   f"--output_dir={out}", "--plot=false", "--progress=false"] + flags
        done = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              text=True)
        if done.returncode != 0:
            fail(f"{' '.join(command)} exited {done.returncode}: {done.stderr.strip()}")
        path = os.path.join(out, "summary.json")
        with open(path) as f:
            summary = json.load(f)
        row = {name: robot1_armse(path, summary, name) for name in estimators}
        shutil.rmtree(out)  # the time series of every evaluation would fill the disk
        return row


def misfit(simulator, values, pattern):
    total, rows = 0.0, {}
    for n in FIT_TEAMS:
        self_wo, neighbours_wo = simulator.row(flags_of(values, pattern), n,
                                               ["proposed_no_passive"])["proposed_no_passive"]
        paper = PAPER[n - 1]
        total += math.log(self_wo / paper[0]) ** 2 + math.log(neighbours_wo / paper[2]) ** 2
        rows[n] = (self_wo, neighbours_wo)
    return total, rows


def clamp(x):
    return [min(max(v, math.log(lo)), math.log(hi)) for v, (_, _, lo, hi) in zip(x, PARAMETERS)]


def nelder_mead(f, x0, step, max_evals, tolerance):
    """Minimises f from x0 (standard coefficients) until the simplex's values
    differ by less than `tolerance`; returns (x, f(x), evaluations)."""
    simplex = [list(x0)] + [[v + (step if i == j else 0.0) for j, v in enumerate(x0)]
                            for i in range(len(x0))]
    simplex = [clamp(x) for x in simplex]
    values = [f(x) for x in simplex]
    evals = len(simplex)
    while evals < max_evals:
        order = sorted(range(len(simplex)), key=lambda i: values[i])
        simplex, values = [simplex[i] for i in order], [values[i] for i in order]
        if values[-1] - values[0] < tolerance:
            break
        centroid = [sum(x[j] for x in simplex[:-1]) / (len(simplex) - 1)
                    for j in range(len(x0))]

        def towards(t):
            return clamp([c + t * (w - c) for c, w in zip(centroid, simplex[-1])])

        reflected = towards(-1.0)
        f_reflected = f(reflected)
        evals += 1
        if f_reflected < values[0]:
            expanded = towards(-2.0)
            f_expanded = f(expanded)
            evals += 1
            simplex[-1], values[-1] = ((expanded, f_expanded) if f_expanded < f_reflected
                                       else (reflected, f_reflected))
        elif f_reflected < values[-2]:
            simplex[-1], values[-1] = reflected, f_reflected
        else:
            contracted = towards(-0.5 if f_reflected < values[-1] else 0.5)
            f_contracted = f(contracted)
            evals += 1
            if f_contracted < min(f_reflected, values[-1]):
                simplex[-1], values[-1] = contracted, f_contracted
            else:  # shrink towards the best vertex
                for i in range(1, len(simplex)):
                    simplex[i] = [b + 0.5 * (v - b) for b, v in zip(simplex[0], simplex[i])]
                    values[i] = f(simplex[i])
                    evals += 1
    best = min(range(len(simplex)), key=lambda i: values[i])
    return simplex[best], values[best], evals


def fit(simulator, pattern, args, log):
    def objective(x):
        values = [math.exp(v) for v in x]
        total, rows = misfit(simulator, values, pattern)
        log.write(f"{pattern} {' '.join(flags_of(values, pattern)[:-1])}: misfit {total:.5f}; "
                  + "; ".join(f"N={n} self {s:.5f} neighbours {nb:.5f}"
                              for n, (s, nb) in rows.items()) + "\n")
        log.flush()
        return total

    x0 = [math.log(start) for _, start, _, _ in PARAMETERS]
    x, value, evals = nelder_mead(objective, x0, 0.4, args.max_evals, args.tolerance)
    return [math.exp(v) for v in x], value, evals


def percent(value, reference):
    return 100.0 * (value / reference - 1.0)


def report(simulator, values, pattern, fits, args):
    flags = flags_of(values, pattern)
    lines = ["# The paper profile: Table I fitted on N = 3 and 17, predicted elsewhere", "",
             f"{args.trials} trials of 30 s per team size, seed {args.seed}. Misfit (sum of "
             "squared log-ratios over the four fitted numbers) by range pattern:", ""]
    lines += [f"- `{p}`: {m:.5f} after {e} evaluations, "
              + ", ".join(flags_of(v, p)[:-1]) for p, (v, m, e) in fits.items()]
    lines += ["", f"Chosen: `{' '.join(flags)}`.", "",
              "| neighbours | column | paper | ours | error | fitted or predicted |",
              "|---|---|---|---|---|---|"]
    columns = ("self w/o psv.", "self w/ psv.", "neighbours w/o psv.", "neighbours w/ psv.")
    for n in PREDICT_TEAMS:
        row = simulator.row(flags, n, ["proposed_no_passive", "proposed"])
        ours = (row["proposed_no_passive"][0], row["proposed"][0],
                row["proposed_no_passive"][1], row["proposed"][1])
        for k, (column, paper, value) in enumerate(zip(columns, PAPER[n - 1], ours)):
            fitted = n in FIT_TEAMS and k in (0, 2)
            gap = "" if k < 2 else f" ({percent(value, ours[k - 2]):.1f}% over self)"
            lines.append(f"| {n - 1} | {column} | {paper:.4f} | {value:.4f}{gap} | "
                         f"{percent(value, paper):+.1f}% | {'fitted' if fitted else 'predicted'} |")
    with open(os.path.join(args.out, "fit.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(args.out, "paper.flags"), "w") as f:
        f.write("# Table I calibration (experiments/profiles/fit_paper_profile.py; README,\n"
                "# \"The paper profile\"): S1's unstated noise levels and ranging pattern.\n")
        f.write("\n".join(flags) + "\n")
    print("\n".join(lines))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim", required=True, help="the dclipse_sim binary")
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--max-evals", type=int, default=40)
    parser.add_argument("--tolerance", type=float, default=1e-4,
                        help="stop when the simplex's misfits differ by less (Monte Carlo "
                             "noise makes a tighter one meaningless at 20 trials)")
    parser.add_argument("--patterns", default=",".join(PATTERNS))
    args = parser.parse_args()
    if not os.access(args.sim, os.X_OK):
        fail(f"--sim={args.sim}: not an executable")
    if args.trials < 1 or args.max_evals < len(PARAMETERS) + 1:
        fail(f"--trials={args.trials} --max-evals={args.max_evals}: need >= 1 and >= "
             f"{len(PARAMETERS) + 1}")
    patterns = args.patterns.split(",")
    for pattern in patterns:
        if pattern not in PATTERNS:
            fail(f"--patterns={args.patterns}: unknown '{pattern}' "
                 f"(expected {', '.join(PATTERNS)})")
    os.makedirs(args.out, exist_ok=True)
    simulator = Simulator(args)
    fits = {}
    with open(os.path.join(args.out, "fit.log"), "w") as log:
        for pattern in patterns:
            fits[pattern] = fit(simulator, pattern, args, log)
    pattern = min(fits, key=lambda p: fits[p][1])
    report(simulator, fits[pattern][0], pattern, fits, args)


if __name__ == "__main__":
    main()
