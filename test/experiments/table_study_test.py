"""table_study.py on synthetic runs: the study's time and CPU utilization, the
cost per trial and its growth exponents, and clear errors on bad input."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "experiments",
                      "plots", "table_study.py")
HEADER = "run\tpart\tcores\twall_s\tuser_s\tsys_s\tsummary\n"


def summary(scenario, num_robots, trials, costs):
    return {"scenario": scenario, "num_robots": num_robots, "trials": trials,
            "estimators": [{"name": name, "wall_time_s": cost * trials}
                           for name, cost in costs.items()]}


class TableStudyTest(unittest.TestCase):
    def run_script(self, rows, summaries):
        with tempfile.TemporaryDirectory() as tmp:
            lines = [HEADER]
            for k, (row, data) in enumerate(zip(rows, summaries)):
                path = os.path.join(tmp, f"s{k}.json")
                if data is not None:
                    with open(path, "w") as f:
                        json.dump(data, f)
                lines.append("\t".join(list(row) + [path]) + "\n")
            runs = os.path.join(tmp, "runs.tsv")
            with open(runs, "w") as f:
                f.writelines(lines)
            out = os.path.join(tmp, "study.md")
            result = subprocess.run([sys.executable, SCRIPT, out, runs], capture_output=True,
                                    text=True)
            text = ""
            if os.path.exists(out):
                with open(out) as f:
                    text = f.read()
            return result, text

    def test_totals_utilization_costs_and_growth(self):
        # Costs c = N^2 for `quadratic`, 0.5 N^3 for `cubic`; the N = 20 run is
        # for the cost table only and does not count in the study's time.
        sizes = [5, 10, 20]
        rows, summaries = [], []
        for n in sizes:
            part = "cost" if n == 20 else "study"
            rows.append((f"S1_N{n}", part, "2", "100", "150", "10"))
            summaries.append(summary("S1", n, 10, {"quadratic": n ** 2, "cubic": 0.5 * n ** 3}))
        rows.append(("S2", "study", "2", "50", "90", "10"))
        summaries.append(summary("S2", 4, 10, {"quadratic": 99.0}))
        result, text = self.run_script(rows, summaries)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("The paper's study took 250 s (4.2 min).", text)
        self.assertIn("| S1_N5 | 10 | 100 | 160 | 80% |", text)
        self.assertIn("| S1_N20 (cost table only) | 10 | 100 | 160 | 80% |", text)
        # (160 + 160 + 100) / ((100 + 100 + 50) * 2) = 84%
        self.assertIn("| **the paper's study** | | **250** | 420 | 84% |", text)
        self.assertIn("| quadratic | 25 | 100 | 400 | 2.00 | 2.00 | 2.00 |", text)
        self.assertIn("| cubic | 62.5 | 500 | 4000 | 3.00 | 3.00 | 3.00 |", text)

    def test_bad_input_is_an_error_naming_the_file(self):
        good = summary("S1", 3, 1, {"a": 1.0})
        cases = [
            ([("S1_N3", "study", "2", "x", "1", "1")], [good], "must be numbers"),
            ([("S1_N3", "other", "2", "1", "1", "1")], [good], "part must be study or cost"),
            ([("S1_N3", "study", "2", "0", "1", "1")], [good], "must be positive"),
            ([("S1_N3", "study", "2", "1", "1", "1")], [None], "No such file"),
            ([("S1_N3", "study", "2", "1", "1", "1")], [{"scenario": "S1"}], "no field"),
            ([("S2", "study", "2", "1", "1", "1")], [summary("S2", 4, 1, {"a": 1.0})],
             "no S1 run"),
        ]
        for rows, summaries, expected in cases:
            result, _ = self.run_script(rows, summaries)
            self.assertEqual(result.returncode, 2, expected)
            self.assertIn("table_study.py: error:", result.stderr)
            self.assertIn(expected, result.stderr)


if __name__ == "__main__":
    unittest.main()
