"""fit_paper_profile.py with a stand-in for dclipse_sim whose Table I is a
known function of the flags: the fit must find the pattern that can match the
paper and parameters that do, write the profile and the report, and reject bad
arguments and a failing simulator with exit status 2."""
import contextlib
import os
import stat
import subprocess
import sys
import tempfile
import unittest

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "experiments",
                      "profiles", "fit_paper_profile.py")

sys.path.insert(0, os.path.dirname(SCRIPT))
import fit_paper_profile  # noqa: E402


def fake_table(flags, num_robots, estimators):
    """Robot 1's (self, neighbours) aRMSE per estimator as a known function of
    the flags, in place of a dclipse_sim run. Only all_pairs can reproduce the
    paper's four fitted numbers exactly (gps 0.01, range 0.132, speed 0.127,
    gyro 0.0073): tag_pair_in_turn has no self trend in N, initiator_in_turn
    a gap that grows as sqrt(N - 1)."""
    values = dict(flag[2:].split("=", 1) for flag in flags)
    n, pattern = num_robots, values["range_pattern"]
    gyro, speed = float(values["gyro_std"]), float(values["speed_std"])
    gps, range_std = float(values["gps_std"]), float(values["range_std"])
    slope = 0.0 if pattern == "tag_pair_in_turn" else 0.05 * range_std
    self_value = 0.54 * gps * (1 - slope * (n - 3))
    if pattern == "initiator_in_turn":
        gap = 0.5 * speed * (n - 1) ** 0.5
    else:
        gap = 0.5 * speed * (n - 1) + 0.1 * gyro * (n - 1) ** 2
    return {name: (self_value,
                   self_value * (1 + (gap if name == "proposed_no_passive" else 0.01)))
            for name in estimators}


class FitPaperProfileTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.sim = os.path.join(self.tmp.name, "failing_sim")
        with open(self.sim, "w") as f:
            f.write("#!/bin/sh\necho 'fake: broken' >&2\nexit 3\n")
        os.chmod(self.sim, os.stat(self.sim).st_mode | stat.S_IEXEC)
        self.out = os.path.join(self.tmp.name, "out")

    def tearDown(self):
        self.tmp.cleanup()

    def fit(self, *args):
        return subprocess.run([sys.executable, SCRIPT, "--out", self.out] + list(args),
                              capture_output=True, text=True)

    def test_finds_the_pattern_and_parameters_that_match_the_paper(self):
        original = fit_paper_profile.Simulator.row
        fit_paper_profile.Simulator.row = lambda _, flags, n, names: fake_table(flags, n, names)
        argv = sys.argv
        sys.argv = [SCRIPT, "--sim", sys.executable, "--out", self.out, "--max-evals", "300",
                    "--tolerance", "1e-14"]
        try:
            with open(os.devnull, "w") as devnull, contextlib.redirect_stdout(devnull):
                fit_paper_profile.main()
        finally:
            fit_paper_profile.Simulator.row = original
            sys.argv = argv
        with open(os.path.join(self.out, "paper.flags")) as f:
            flags = dict(line.strip()[2:].split("=", 1) for line in f
                         if line.startswith("--"))
        self.assertEqual(flags["range_pattern"], "all_pairs")
        self.assertAlmostEqual(float(flags["gps_std"]), 0.01, delta=2e-4)
        with open(os.path.join(self.out, "fit.md")) as f:
            report = f.read()
        misfits = {line.split("`")[1]: float(line.split(": ")[1].split()[0])
                   for line in report.splitlines() if line.startswith("- `")}
        self.assertLess(misfits["all_pairs"], 1e-5)
        self.assertGreater(misfits["tag_pair_in_turn"], 1e-3)
        self.assertGreater(misfits["initiator_in_turn"], 1e-3)
        rows = [line for line in report.splitlines() if line.startswith("| ") and
                line[2].isdigit()]
        self.assertEqual(len(rows), 16)  # 4 team sizes x 4 columns
        self.assertEqual(sum(row.endswith("| fitted |") for row in rows), 4)
        # The fitted cells match the paper to the fit's tolerance.
        for row in rows:
            if row.endswith("| fitted |"):
                error = float(row.split("|")[5].strip().rstrip("%"))
                self.assertLess(abs(error), 0.5, row)

    def test_bad_arguments_are_errors(self):
        result = self.fit("--sim", os.path.join(self.tmp.name, "missing"))
        self.assertEqual(result.returncode, 2)
        self.assertIn("not an executable", result.stderr)
        result = self.fit("--sim", self.sim, "--patterns", "all_pairs,round_robin")
        self.assertEqual(result.returncode, 2)
        self.assertIn("unknown 'round_robin'", result.stderr)
        result = self.fit("--sim", self.sim, "--max-evals", "3")
        self.assertEqual(result.returncode, 2)
        self.assertIn("--max-evals=3", result.stderr)

    def test_a_failing_simulator_is_reported(self):
        result = self.fit("--sim", self.sim, "--max-evals", "5")
        self.assertEqual(result.returncode, 2)
        self.assertIn("exited 3: fake: broken", result.stderr)


if __name__ == "__main__":
    unittest.main()
