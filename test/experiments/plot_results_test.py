#!/usr/bin/env python3
"""Tests of experiments/plots/plot_results.py on a synthetic result directory.

Run from anywhere: python3 test/experiments/plot_results_test.py
The script is run with the interpreter running this test (sys.executable), which needs
matplotlib (Debian's python3-matplotlib, i.e. /usr/bin/python3)."""

import importlib.util
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "..", "..", "experiments", "plots", "plot_results.py")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

TS_HEADER = ("time_s,err_heading_rad,err_x_m,err_y_m,sigma3_heading_rad,sigma3_x_m,sigma3_y_m,"
             "nees,w2_mean,w2_cov")
ARMSE_HEADER = "time_s,position_armse_m,attitude_armse_rad"
TRIALS = 5
STEPS = 40


def load_module():
    spec = importlib.util.spec_from_file_location("plot_results", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def write_series(result_dir, name, observer, target, scale, centralized):
    ts = f"timeseries/{name}_obs{observer}_tgt{target}.csv"
    armse = f"timeseries/{name}_obs{observer}_tgt{target}_armse.csv"
    with open(os.path.join(result_dir, ts), "w") as f:
        f.write(TS_HEADER + "\n")
        for k in range(STEPS):
            t = 0.1 * k
            e = [scale * math.sin(t + p) for p in (0.0, 1.0, 2.0)]
            s = [3.0 * scale * (1.0 + 0.5 * math.exp(-t))] * 3
            w2 = "," if centralized else f"{0.01 * scale:.6f},{0.005 * scale:.6f}"
            f.write(f"{t:.3f},{e[0]:.6f},{e[1]:.6f},{e[2]:.6f},{s[0]:.6f},{s[1]:.6f},{s[2]:.6f},"
                    f"1.0,{w2}\n")
    with open(os.path.join(result_dir, armse), "w") as f:
        f.write(ARMSE_HEADER + "\n")
        for k in range(STEPS):
            t = 0.1 * k
            f.write(f"{t:.3f},{scale * (1.0 + 0.1 * math.sin(t)):.6f},{0.5 * scale:.6f}\n")
    return ts, armse


def estimate(result_dir, name, observer, target, scale, centralized=False):
    ts, armse = write_series(result_dir, name, observer, target, scale, centralized)
    return {"observer": observer, "target": target,
            "position_armse_m": scale, "attitude_armse_rad": 0.5 * scale, "nees": 1.0,
            "nees_trials": [0.8 + 0.1 * m for m in range(TRIALS)],
            "w2_mean": None if centralized else 0.01 * scale,
            "w2_cov": None if centralized else 0.005 * scale,
            "timeseries": ts, "armse_timeseries": armse}


def make_result_dir(root):
    os.makedirs(os.path.join(root, "timeseries"))
    estimators = [
        {"name": "centralized", "kind": "centralized", "wall_time_s": 0.1,
         "messages": None, "bytes": None, "bytes_per_exchange": None,
         "estimates": [estimate(root, "centralized", 0, t, 0.01, centralized=True) for t in (1, 2)]},
        {"name": "batch", "kind": "batch", "wall_time_s": 0.5,
         "messages": None, "bytes": None, "bytes_per_exchange": None,
         "estimates": [estimate(root, "batch", 0, t, 0.008, centralized=True) for t in (1, 2)]},
        {"name": "proposed", "kind": "distributed", "wall_time_s": 0.2,
         "messages": 100, "bytes": 12000, "bytes_per_exchange": 120,
         "estimates": [estimate(root, "proposed", o, t, 0.012 * o) for o in (1, 2) for t in (1, 2)]},
        {"name": "proposed_no_passive", "kind": "distributed", "wall_time_s": 0.2,
         "messages": 90, "bytes": 11000, "bytes_per_exchange": 120,
         "estimates": [estimate(root, "proposed_no_passive", o, t, 0.015 * o)
                       for o in (1, 2) for t in (1, 2)]},
    ]
    summary = {"schema": "dclipse.summary.v1", "scenario": "S1", "num_robots": 2,
               "pose_group": "SE2",
               "trials": TRIALS, "seed": 1, "duration_s": 3.9, "flags": {"num_robots": "2"},
               "wall_time_s": 1.0, "estimators": estimators,
               "batch_vs_filter": [
                   {"robot": 1, "centralized": {"position_armse_m": 0.0123, "attitude_armse_rad": 0.00456,
                                                "nees": 1.02},
                    "batch": {"position_armse_m": 0.0111, "attitude_armse_rad": 0.00321, "nees": 0.97}},
                   {"robot": 2, "centralized": {"position_armse_m": 0.0234, "attitude_armse_rad": 0.00567,
                                                "nees": 1.05},
                    "batch": {"position_armse_m": 0.0222, "attitude_armse_rad": 0.00432, "nees": 0.99}}]}
    write_summary(root, summary)
    return summary


def write_summary(root, summary):
    with open(os.path.join(root, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)


def run(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True,
                          timeout=300)


class ChiSquareQuantileTest(unittest.TestCase):
    def test_known_values(self):
        chi2_quantile = load_module().chi2_quantile
        # Reference values of scipy.stats.chi2.ppf / standard tables.
        for q, dof, expected in [(0.995, 300, 366.844), (0.005, 300, 240.663),
                                 (0.995, 600, 692.982), (0.005, 600, 514.529),
                                 (0.995, 100, 140.169), (0.005, 100, 67.328),
                                 (0.995, 3, 12.838), (0.005, 3, 0.07172),
                                 (0.95, 10, 18.307), (0.5, 1, 0.45494)]:
            with self.subTest(q=q, dof=dof):
                self.assertAlmostEqual(chi2_quantile(q, dof) / expected, 1.0, delta=0.005)

    def test_nees_bounds(self):
        lo, hi = load_module().nees_bounds(100, 3)  # 3 dof x 100 trials
        self.assertAlmostEqual(lo, 240.663 / 300, delta=0.002)
        self.assertAlmostEqual(hi, 366.844 / 300, delta=0.002)


class PlotResultsTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="plot_results_test_")
        self.summary = make_result_dir(self.dir)

    def tearDown(self):
        shutil.rmtree(self.dir)

    def assert_png(self, path):
        self.assertTrue(os.path.isfile(path), path)
        with open(path, "rb") as f:
            data = f.read()
        self.assertGreater(len(data), 1000, path)
        self.assertEqual(data[:8], PNG_SIGNATURE, path)

    def assert_error(self, proc, *needles):
        self.assertEqual(proc.returncode, 2, proc.stderr)
        lines = proc.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, proc.stderr)
        for needle in needles:
            self.assertIn(needle, lines[0])

    def test_all_figures(self):
        proc = run(self.dir)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        figures = os.path.join(self.dir, "figures")
        for name in ("errors_centralized.png", "errors_proposed.png", "nees_boxplot.png",
                     "w2.png", "armse_target1.png", "armse_target2.png", "passive_target1.png"):
            self.assert_png(os.path.join(figures, name))
        self.assertFalse(os.path.exists(os.path.join(figures, "errors_batch.png")))
        with open(os.path.join(figures, "batch_vs_filter.md")) as f:
            rows = [line for line in f.read().splitlines() if line.startswith("| ")][1:]
        self.assertEqual(len(rows), 2)
        for row, numbers in zip(rows, [("1", "0.0123", "0.0111", "0.00456", "0.00321", "1.02", "0.97"),
                                       ("2", "0.0234", "0.0222", "0.00567", "0.00432", "1.05", "0.99")]):
            self.assertEqual([c.strip() for c in row.strip("|").split("|")], list(numbers))

    def test_focus_figures(self):
        proc = run(self.dir, "--focus-target", "2", "--focus-observer", "2")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        figures = os.path.join(self.dir, "figures")
        self.assert_png(os.path.join(figures, "passive_target2.png"))
        self.assert_png(os.path.join(figures, "w2_observer2.png"))
        # No robot 3 in this run: no W2 figure of observer 3 by default.
        self.assertFalse(os.path.exists(os.path.join(figures, "w2_observer3.png")))

    def test_out_dir_and_window(self):
        out = os.path.join(self.dir, "zoom")
        proc = run(self.dir, "--out", out, "--trial-window", "0.5", "2.0")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assert_png(os.path.join(out, "armse_target1.png"))
        self.assert_png(os.path.join(out, "errors_proposed.png"))

    def test_missing_summary(self):
        os.remove(os.path.join(self.dir, "summary.json"))
        self.assert_error(run(self.dir), "summary.json")

    def test_wrong_schema(self):
        self.summary["schema"] = "dclipse.summary.v0"
        write_summary(self.dir, self.summary)
        self.assert_error(run(self.dir), "summary.json", "schema")

    def test_unknown_pose_group(self):
        self.summary["pose_group"] = "SE5"
        write_summary(self.dir, self.summary)
        self.assert_error(run(self.dir), "summary.json", "pose_group", "SE5")

    def test_missing_csv(self):
        os.remove(os.path.join(self.dir, "timeseries", "proposed_obs2_tgt1.csv"))
        self.assert_error(run(self.dir), "proposed_obs2_tgt1.csv")

    def test_missing_armse_csv(self):
        os.remove(os.path.join(self.dir, "timeseries", "batch_obs0_tgt2_armse.csv"))
        self.assert_error(run(self.dir), "batch_obs0_tgt2_armse.csv")

    def test_malformed_header(self):
        path = os.path.join(self.dir, "timeseries", "proposed_obs1_tgt2.csv")
        with open(path) as f:
            lines = f.read().splitlines()
        lines[0] = lines[0].replace("err_x_m", "err_x")
        with open(path, "w") as f:
            f.write("\n".join(lines) + "\n")
        self.assert_error(run(self.dir), "proposed_obs1_tgt2.csv", "line 1")

    def test_bad_row(self):
        path = os.path.join(self.dir, "timeseries", "centralized_obs0_tgt1_armse.csv")
        with open(path, "a") as f:
            f.write("9.0,abc,0.1\n")
        self.assert_error(run(self.dir), "centralized_obs0_tgt1_armse.csv",
                          f"line {STEPS + 2}", "position_armse_m")


if __name__ == "__main__":
    unittest.main()
