"""table_passive.py on synthetic summaries: the numbers and percentages of the
paper's passive-listening table, and clear errors on bad input."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "experiments",
                      "plots", "table_passive.py")


def estimate(observer, target, armse):
    return {"observer": observer, "target": target, "position_armse_m": armse}


def summary(num_robots, self_value, without, with_passive):
    def estimator(name, neighbours):
        estimates = [estimate(1, 1, self_value)]
        estimates += [estimate(j, 1, v) for j, v in zip(range(2, num_robots + 1), neighbours)]
        estimates += [estimate(1, 2, 1.0)]  # not robot 1: ignored
        return {"name": name, "estimates": estimates}
    return {"schema": "dclipse.summary.v1", "scenario": "S1", "num_robots": num_robots,
            "trials": 200, "estimators": [estimator("proposed_no_passive", without),
                                          estimator("proposed", with_passive)]}


class TablePassiveTest(unittest.TestCase):
    def run_script(self, summaries):
        with tempfile.TemporaryDirectory() as tmp:
            paths = []
            for k, s in enumerate(summaries):
                paths.append(os.path.join(tmp, f"s{k}.json"))
                with open(paths[-1], "w") as f:
                    json.dump(s, f)
            out = os.path.join(tmp, "table.md")
            result = subprocess.run([sys.executable, SCRIPT, out] + paths, capture_output=True,
                                    text=True)
            table = open(out).read() if os.path.exists(out) else ""
            return result, table

    def test_rows_and_percentages(self):
        result, table = self.run_script([summary(5, 0.005, [0.006, 0.007, 0.005, 0.006],
                                                 [0.005, 0.005, 0.0051, 0.0049]),
                                         summary(3, 0.004, [0.0044, 0.0044], [0.004, 0.004])])
        self.assertEqual(result.returncode, 0, result.stderr)
        rows = [line for line in table.splitlines() if line.startswith("| ") and
                line[2].isdigit()]
        self.assertEqual(len(rows), 4)
        # Sorted by the number of neighbours: N = 3 first.
        self.assertIn("| 2 | 200 | 0.0040 | 0.0040 | 0.0044 (10.0%) | 0.0040 (0.0%) |", rows[0])
        self.assertIn("| 4 | 200 | 0.0050 | 0.0050 | 0.0060 (20.0%) | 0.0050 (0.0%) |", rows[2])
        # Each followed by the paper's Table I row.
        self.assertIn("| 2 | paper | 0.0054 | 0.0054 | 0.0061 (13.0%) | 0.0054 (0.0%) |", rows[1])
        self.assertIn("| 4 | paper | 0.0053 | 0.0053 | 0.0070 (32.1%) | 0.0054 (1.9%) |", rows[3])

    def test_missing_estimator_is_an_error(self):
        bad = summary(3, 0.004, [0.0044, 0.0044], [0.004, 0.004])
        bad["estimators"].pop()
        result, _ = self.run_script([bad])
        self.assertEqual(result.returncode, 2)
        self.assertIn("estimator 'proposed' not found", result.stderr)

    def test_wrong_schema_is_an_error(self):
        bad = summary(3, 0.004, [0.0044, 0.0044], [0.004, 0.004])
        bad["schema"] = "other"
        result, _ = self.run_script([bad])
        self.assertEqual(result.returncode, 2)
        self.assertIn("s0.json: field schema", result.stderr)


if __name__ == "__main__":
    unittest.main()
