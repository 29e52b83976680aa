#!/usr/bin/env python3
"""The paper's table "Position aRMSE of Robot 1 as estimated by itself, and its
neighbours, with and without passive listening" from dclipse_sim results.

Usage: table_passive.py OUT.md SUMMARY.json [SUMMARY.json ...]

Each row of ours is followed by the paper's row for the same team size (its
Table I, tab:sim_rmse_comparison_1). Each summary.json (one per team size,
S1) must contain the estimators `proposed` and `proposed_no_passive`. For
each, the self value is robot 1's time-averaged position aRMSE as estimated
by robot 1 (observer 1, target 1),
the neighbour value the mean over observers j != 1 of their estimate of
robot 1; percentages are relative to the self value. Exit status 2 with one
error line naming the file on bad input.
"""
import json
import sys

# The paper's Table I: neighbours -> (self w/o psv., self w/ psv., neighbours
# w/o psv., neighbours w/ psv.), m.
PAPER = {
    2: (0.0054, 0.0054, 0.0061, 0.0054),
    4: (0.0053, 0.0053, 0.0070, 0.0054),
    8: (0.0051, 0.0051, 0.0085, 0.0053),
    16: (0.0049, 0.0049, 0.0108, 0.0051),
}


def fail(message):
    print(f"table_passive.py: error: {message}", file=sys.stderr)
    sys.exit(2)


def robot1_armse(path, summary, name):
    for estimator in summary.get("estimators", []):
        if estimator.get("name") != name:
            continue
        self_value, neighbours = None, []
        for estimate in estimator.get("estimates", []):
            if estimate.get("target") != 1:
                continue
            value = estimate.get("position_armse_m")
            if value is None:
                fail(f"{path}: {name}: observer {estimate.get('observer')} has no position_armse_m")
            if estimate.get("observer") == 1:
                self_value = value
            else:
                neighbours.append(value)
        if self_value is None or not neighbours:
            fail(f"{path}: {name}: needs robot 1's self-estimate and at least one neighbour's")
        return self_value, sum(neighbours) / len(neighbours)
    fail(f"{path}: estimator '{name}' not found")


def row(neighbours, trials, self_wo, self_w, nb_wo, nb_w):
    return (f"| {neighbours} | {trials} | {self_wo:.4f} | {self_w:.4f} | "
            f"{nb_wo:.4f} ({100 * (nb_wo / self_wo - 1):.1f}%) | "
            f"{nb_w:.4f} ({100 * (nb_w / self_w - 1):.1f}%) |")


def main(argv):
    if len(argv) < 3:
        fail("usage: table_passive.py OUT.md SUMMARY.json [SUMMARY.json ...]")
    rows = []
    for path in argv[2:]:
        try:
            with open(path) as f:
                summary = json.load(f)
        except (OSError, json.JSONDecodeError) as e:
            fail(f"{path}: {e}")
        if summary.get("schema") != "dclipse.summary.v1":
            fail(f"{path}: field schema: expected 'dclipse.summary.v1', got {summary.get('schema')!r}")
        if summary.get("scenario") != "S1":
            fail(f"{path}: field scenario: the table is for S1, got {summary.get('scenario')!r}")
        without = robot1_armse(path, summary, "proposed_no_passive")
        with_passive = robot1_armse(path, summary, "proposed")
        rows.append((summary["num_robots"] - 1, summary["trials"], without, with_passive))
    rows.sort()
    lines = [
        "Position aRMSE-bar [m] of Robot 1 as estimated by itself, and its neighbours, "
        "with and without passive listening (S1, proposed method). Percentages show the "
        "relative difference from the self-estimate.",
        "",
        "| Number of neighbours | Trials | Self w/o psv. | Self w/ psv. | Neighbours w/o psv. | Neighbours w/ psv. |",
        "|---|---|---|---|---|---|",
    ]
    for neighbours, trials, (self_wo, nb_wo), (self_w, nb_w) in rows:
        lines.append(row(neighbours, trials, self_wo, self_w, nb_wo, nb_w))
        if neighbours in PAPER:
            lines.append(row(neighbours, "paper", *PAPER[neighbours]))
    with open(argv[1], "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main(sys.argv)
