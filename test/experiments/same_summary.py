"""Exits 0 if two summary.json files hold the same results, 1 (listing the
differences) if not. Results are compared exactly, as parsed doubles (JSON
numbers are written to round-trip); what measures the run rather than its
results is left out: wall times, thread and process counts, and the flags
that differ by design (--output_dir, --threads).

    same_summary.py a/summary.json b/summary.json
"""
import json
import sys

MEASUREMENTS = {"wall_time_s", "exchange_time_s", "threads", "ranks"}
RUN_FLAGS = {"output_dir", "threads"}


def results(summary):
    summary = {k: v for k, v in summary.items() if k not in MEASUREMENTS}
    summary["flags"] = {k: v for k, v in summary["flags"].items() if k not in RUN_FLAGS}
    summary["estimators"] = [{k: v for k, v in e.items() if k not in MEASUREMENTS}
                             for e in summary["estimators"]]
    return summary


def differences(a, b, path=""):
    if type(a) is not type(b):
        return [f"{path}: {a!r} vs {b!r}"]
    if isinstance(a, dict):
        out = [f"{path}/{k}: only in one" for k in sorted(set(a) ^ set(b))]
        for k in sorted(set(a) & set(b)):
            out += differences(a[k], b[k], f"{path}/{k}")
        return out
    if isinstance(a, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} vs {len(b)} entries"]
        out = []
        for i, (x, y) in enumerate(zip(a, b)):
            out += differences(x, y, f"{path}[{i}]")
        return out
    return [] if a == b else [f"{path}: {a!r} vs {b!r}"]


def main(argv):
    with open(argv[1]) as f:
        a = json.load(f)
    with open(argv[2]) as f:
        b = json.load(f)
    found = differences(results(a), results(b))
    for line in found[:20]:
        print(line)
    if len(found) > 20:
        print(f"... and {len(found) - 20} more")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
