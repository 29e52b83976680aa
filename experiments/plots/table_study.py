#!/usr/bin/env python3
"""The study's cost from run_study.sh's runs: how long the paper's whole
simulation study took, how busy the cores were, and each estimator's wall
time per trial against the team size N with its growth.

Usage: table_study.py OUT.md RUNS.tsv

RUNS.tsv has a header and one row per dclipse_sim run: run, part (`study`:
part of the paper's study; `cost`: only for the cost table), cores, wall_s,
user_s, sys_s (bash's `time`) and the path of its summary.json. CPU
utilization is (user + sys) / (wall * cores). The cost table has a column per
S1 team size; an estimator's cost is its summed wall time over the trials
(summary.json, wall_time_s, measured on the worker thread that ran it)
divided by the trials. Its growth between two team sizes N1 < N2 is the
exponent p of cost ~ N^p, log(c2 / c1) / log(N2 / N1); the last column is the
least-squares slope of log cost on log N over every size from 5 up (N = 3 is
dominated by fixed costs). For scale: in S1 every pair of robots ranges, and
one range update of a filter over N poses is O(N^2) (its covariance), so
one robot's updates with its N - 1 neighbours grow as N^3 and a centralized
filter's as N^4 once the covariance dominates. Exit status 2 with one error
line naming the file on bad input.
"""
import csv
import json
import math
import sys

FIELDS = ["run", "part", "cores", "wall_s", "user_s", "sys_s", "summary"]


def fail(message):
    print(f"table_study.py: error: {message}", file=sys.stderr)
    sys.exit(2)


def read_runs(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f, delimiter="\t"))
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    if not rows:
        fail(f"{path}: no runs")
    runs = []
    for line, row in enumerate(rows, start=2):
        missing = [k for k in FIELDS if not row.get(k)]
        if missing:
            fail(f"{path}:{line}: missing field {missing[0]}")
        try:
            run = {k: row[k] for k in ("run", "part", "summary")}
            run["cores"] = int(row["cores"])
            for k in ("wall_s", "user_s", "sys_s"):
                run[k] = float(row[k])
        except ValueError:
            fail(f"{path}:{line}: cores, wall_s, user_s and sys_s must be numbers")
        if run["part"] not in ("study", "cost"):
            fail(f"{path}:{line}: part must be study or cost, got {run['part']!r}")
        if run["cores"] < 1 or run["wall_s"] <= 0:
            fail(f"{path}:{line}: cores and wall_s must be positive")
        run["data"] = read_summary(run["summary"])
        runs.append(run)
    return runs


def read_summary(path):
    try:
        with open(path) as f:
            summary = json.load(f)
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    except json.JSONDecodeError as e:
        fail(f"{path}: not JSON: {e}")
    for key in ("scenario", "num_robots", "trials", "estimators"):
        if key not in summary:
            fail(f"{path}: no field {key}")
    for estimator in summary["estimators"]:
        if "name" not in estimator or "wall_time_s" not in estimator:
            fail(f"{path}: an estimator without name or wall_time_s")
    return summary


def utilization(run):
    return (run["user_s"] + run["sys_s"]) / (run["wall_s"] * run["cores"])


def study_table(runs):
    lines = ["| run | trials | wall [s] | CPU [s] | CPU utilization |", "|---|---|---|---|---|"]
    total_wall = total_cpu = 0.0
    capacity = 0.0
    for run in runs:
        cpu = run["user_s"] + run["sys_s"]
        label = run["run"] + ("" if run["part"] == "study" else " (cost table only)")
        lines.append(f"| {label} | {run['data']['trials']} | {run['wall_s']:.0f} | {cpu:.0f} "
                     f"| {100 * utilization(run):.0f}% |")
        if run["part"] == "study":
            total_wall += run["wall_s"]
            total_cpu += cpu
            capacity += run["wall_s"] * run["cores"]
    lines.append(f"| **the paper's study** | | **{total_wall:.0f}** | {total_cpu:.0f} "
                 f"| {100 * total_cpu / capacity:.0f}% |")
    return lines, total_wall


def slope(points):
    xs = [math.log(n) for n, _ in points]
    ys = [math.log(c) for _, c in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx


def seconds(value):
    """Three significant digits, without an exponent."""
    return f"{value:.3g}" if value < 100 else f"{value:.0f}"


def cost_table(runs):
    costs = {}  # estimator -> {N: seconds per trial}
    for run in runs:
        data = run["data"]
        if data["scenario"] != "S1":
            continue
        for estimator in data["estimators"]:
            costs.setdefault(estimator["name"], {})[data["num_robots"]] = (
                estimator["wall_time_s"] / data["trials"])
    if not costs:
        fail("no S1 run in the runs")
    sizes = sorted({n for by_n in costs.values() for n in by_n})
    header = "| estimator | " + " | ".join(f"N = {n} [s]" for n in sizes)
    header += " | " + " | ".join(f"p({a}->{b})" for a, b in zip(sizes, sizes[1:]))
    header += " | p (N >= 5) |"
    lines = [header, "|" + "---|" * (2 * len(sizes) + 1)]
    for name, by_n in costs.items():
        cells = [seconds(by_n[n]) if n in by_n else "" for n in sizes]
        growth = []
        for a, b in zip(sizes, sizes[1:]):
            ok = a in by_n and b in by_n and by_n[a] > 0 and by_n[b] > 0
            growth.append(f"{math.log(by_n[b] / by_n[a]) / math.log(b / a):.2f}" if ok else "")
        fit = [(n, by_n[n]) for n in sizes if n >= 5 and n in by_n and by_n[n] > 0]
        overall = f"{slope(fit):.2f}" if len(fit) >= 2 else ""
        lines.append(f"| {name} | " + " | ".join(cells + growth) + f" | {overall} |")
    return lines


def main(argv):
    if len(argv) != 3:
        fail("usage: table_study.py OUT.md RUNS.tsv")
    runs = read_runs(argv[2])
    study, total = study_table(runs)
    text = [f"The paper's study took {total:.0f} s ({total / 60:.1f} min).", "", *study, "",
            "Wall time per trial of each estimator in S1, and its growth exponent p "
            "(cost ~ N^p):", "", *cost_table(runs), ""]
    try:
        with open(argv[1], "w") as f:
            f.write("\n".join(text))
    except OSError as e:
        fail(f"{argv[1]}: {e.strerror}")


if __name__ == "__main__":
    main(sys.argv)
