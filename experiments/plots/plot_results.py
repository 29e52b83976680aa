#!/usr/bin/env python3
"""Draws the D-CLIPSE paper's figures from a dclipse_sim result directory.

Usage: plot_results.py RESULT_DIR [--out DIR] [--trial-window T0 T1]

Input (RESULT_DIR, see ARCHITECTURE.md "Result files"):
  summary.json   {"schema": "dclipse.summary.v1", "scenario", "num_robots", "trials" (M),
                  "seed", "duration_s", "flags", "wall_time_s",
                  "pose_group" (SE2 | SE3 | SE23, the group of every target's pose block),
                  "estimators": [{"name", "kind" (centralized|batch|distributed), "wall_time_s",
                                  "messages", "bytes", "bytes_per_exchange",
                                  "estimates": [{"observer" (0 for centralized/batch), "target",
                                                 "position_armse_m", "attitude_armse_rad",
                                                 "nees", "nees_trials" (M values),
                                                 "w2_mean", "w2_cov" (null for centralized),
                                                 "timeseries", "armse_timeseries"}]}],
                  "batch_vs_filter": [{"robot", "centralized": {...}, "batch": {...}}] (optional)}
  timeseries/<name>_obs<o>_tgt<t>.csv (trial 0), header (SE2)
      time_s,err_heading_rad,err_x_m,err_y_m,sigma3_heading_rad,sigma3_x_m,sigma3_y_m,nees,w2_mean,w2_cov
      or (SE23) time_s, err_ and sigma3_ of phi_x/y/z [rad], v_x/y/z [mps], x/y/z [m], nees, w2_*
      (only the w2_* fields may be empty)
  timeseries/<name>_obs<o>_tgt<t>_armse.csv, header time_s,position_armse_m,attitude_armse_rad
      (SE23: and velocity_armse_mps)
  Paths in summary.json are relative to RESULT_DIR.  "timeseries" is required for estimators of
  kind centralized and distributed (error figures), "armse_timeseries" for every estimate.

Output (--out, default RESULT_DIR/figures):
  errors_<estimator>.png   per centralized/distributed estimator: targets x (heading or yaw, x, y) error
                           of trial 0 and shaded +-3 sigma band per observer; the centralized
                           estimate (observer 0) is overlaid in black on the distributed figures;
                           y-limits per row shared by all error figures.
  nees_boxplot.png         per-trial NEES per (estimator, observer, target), mean = white dot,
                           median = black line, dashed 99% chi-square bounds of the M-trial mean.
  w2.png                   time-averaged W2 mean part and covariance (Bures) part, grouped bars.
  armse_target<t>.png      aRMSE (position, attitude) vs time of every estimate of target t.
  batch_vs_filter.md       centralized filter vs batch table, when batch_vs_filter is present.
  passive_target<t>.png    with and without passive listening side by side (proposed and
                           proposed_no_passive, when both ran): every observer's (heading or yaw,
                           x, y) error of target t (--focus-target, default 1) with +-3 sigma,
                           over --trial-window (default the first 20 s), as the paper's Fig. 6.
  w2_observer<o>.png       the W2 mean and covariance parts over time (trial 0) of every estimate
                           of observer o (--focus-observer, default 3), every distributed
                           estimator, over the same window, as the paper's Fig. 7.

Bad input prints one line "plot_results.py: error: <file>: <what>" to stderr and exits 2.
"""

import argparse
import json
import math
import os
import sys

SCHEMA = "dclipse.summary.v1"
KINDS = ("centralized", "batch", "distributed")
TS_OPTIONAL = {"w2_mean", "w2_cov"}  # empty where not defined (centralized)


class PoseGroup:
    """The result files' columns for one pose group (the tangent ordering of ARCHITECTURE.md)."""

    def __init__(self, names, units, plotted, velocity):
        self.dof = len(names)
        cells = [f"{n}_{u}" for n, u in zip(names, units)]
        self.ts_header = (["time_s"] + [f"err_{c}" for c in cells] + [f"sigma3_{c}" for c in cells]
                          + ["nees", "w2_mean", "w2_cov"])
        self.armse_header = ["time_s", "position_armse_m", "attitude_armse_rad"] + (
            ["velocity_armse_mps"] if velocity else [])
        # (label, error column, 3-sigma column, unit) of the error figures' rows.
        self.components = [(label, f"err_{name}_{unit}", f"sigma3_{name}_{unit}", unit)
                           for label, name, unit in plotted]


POSE_GROUPS = {
    "SE2": PoseGroup(["heading", "x", "y"], ["rad", "m", "m"],
                     [("heading", "heading", "rad"), ("x", "x", "m"), ("y", "y", "m")], False),
    "SE3": PoseGroup(["phi_x", "phi_y", "phi_z", "x", "y", "z"], ["rad"] * 3 + ["m"] * 3,
                     [("yaw", "phi_z", "rad"), ("x", "x", "m"), ("y", "y", "m")], False),
    "SE23": PoseGroup(["phi_x", "phi_y", "phi_z", "v_x", "v_y", "v_z", "x", "y", "z"],
                      ["rad"] * 3 + ["mps"] * 3 + ["m"] * 3,
                      [("yaw", "phi_z", "rad"), ("x", "x", "m"), ("y", "y", "m")], True),
}
DPI = 150


class InputError(Exception):
    """Bad input; the message starts with the offending file."""


# ---------------------------------------------------------------- chi-square quantile

def _gamma_p(a, x):
    """Regularized lower incomplete gamma P(a, x): series for x < a+1, else continued
    fraction (Numerical Recipes 6.2), relative accuracy ~1e-14."""
    if x <= 0.0:
        return 0.0
    log_prefactor = -x + a * math.log(x) - math.lgamma(a)
    if x < a + 1.0:
        term = total = 1.0 / a
        n = a
        while abs(term) > abs(total) * 1e-15:
            n += 1.0
            term *= x / n
            total += term
        return total * math.exp(log_prefactor)
    tiny = 1e-300
    b = x + 1.0 - a
    c, d = 1.0 / tiny, 1.0 / b
    h = d
    i = 1
    while True:
        an = -i * (i - a)
        b += 2.0
        d = an * d + b
        d = d if abs(d) > tiny else tiny
        c = b + an / c
        c = c if abs(c) > tiny else tiny
        d = 1.0 / d
        delta = d * c
        h *= delta
        i += 1
        if abs(delta - 1.0) < 1e-15 or i > 10000:
            break
    return 1.0 - math.exp(log_prefactor) * h


def chi2_quantile(q, dof):
    """Quantile of the chi-square distribution with dof degrees of freedom (no scipy).

    Inverts the CDF P(dof/2, x/2) by bisection; exact to ~1e-9 relative for any dof >= 1
    (the Wilson-Hilferty approximation is off by ~50% in the lower tail at dof = 3, which a
    single-trial experiment would hit)."""
    if not 0.0 < q < 1.0 or dof <= 0:
        raise ValueError("chi2_quantile needs 0 < q < 1 and dof > 0")
    lo, hi = 0.0, dof + 20.0 * math.sqrt(2.0 * dof) + 50.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if _gamma_p(0.5 * dof, 0.5 * mid) < q:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-12 * hi:
            break
    return 0.5 * (lo + hi)


def nees_bounds(trials, dof, confidence=0.99):
    """Two-sided bounds for the NEES averaged over `trials` runs of a dof-dimensional block."""
    n = dof * trials
    tail = 0.5 * (1.0 - confidence)
    return chi2_quantile(tail, n) / n, chi2_quantile(1.0 - tail, n) / n


# ---------------------------------------------------------------- loading

def read_csv(path, header, optional=()):
    """Columns of a numeric CSV with an exact header, as {column: [float or None]}."""
    if not os.path.isfile(path):
        raise InputError(f"{path}: file not found")
    with open(path, newline="") as f:
        lines = f.read().splitlines()
    got = lines[0].strip().split(",") if lines else []
    if got != header:
        raise InputError(f"{path}: line 1: malformed header: expected '{','.join(header)}', "
                         f"got '{','.join(got)}'")
    columns = {name: [] for name in header}
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = line.split(",")
        if len(fields) != len(header):
            raise InputError(f"{path}: line {number}: {len(fields)} fields, expected {len(header)}")
        for name, text in zip(header, fields):
            text = text.strip()
            if text == "" and name in optional:
                columns[name].append(None)
                continue
            try:
                columns[name].append(float(text))
            except ValueError:
                raise InputError(f"{path}: line {number}: field {name}: not a number: '{text}'")
    if not columns["time_s"]:
        raise InputError(f"{path}: no data rows")
    return columns


def _number(value, where, nullable=False):
    if value is None and nullable:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(where + (": expected a number or null" if nullable
                                  else ": expected a number"))
    return float(value)


def _require(obj, key, where):
    if not isinstance(obj, dict) or key not in obj:
        raise InputError(f"{where}: missing field '{key}'")
    return obj[key]


def _read_referenced(result_dir, relative, field, header, optional=()):
    path = os.path.join(result_dir, str(relative))
    if not os.path.isfile(path):
        raise InputError(f"{path}: file not found (referenced by summary.json {field.split(': ', 1)[1]})")
    return read_csv(path, header, optional)


def load_results(result_dir):
    """Validated contents of a result directory as plain dicts and lists.

    Returns {"scenario", "num_robots", "trials", "estimators": [{"name", "kind",
    "estimates": [{"observer", "target", "nees_trials", "w2_mean", "w2_cov", ...,
    "series": {column: list} or None, "armse": {column: list}}]}], "batch_vs_filter": list
    or None}.  Raises InputError."""
    path = os.path.join(result_dir, "summary.json")
    if not os.path.isfile(path):
        raise InputError(f"{path}: file not found")
    try:
        with open(path) as f:
            summary = json.load(f)
    except (OSError, ValueError) as e:
        raise InputError(f"{path}: not valid JSON: {e}")
    if not isinstance(summary, dict) or summary.get("schema") != SCHEMA:
        got = summary.get("schema") if isinstance(summary, dict) else None
        raise InputError(f"{path}: field schema: expected '{SCHEMA}', got {json.dumps(got)}")
    trials = _require(summary, "trials", path)
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise InputError(f"{path}: field trials: expected a positive integer")
    estimators = _require(summary, "estimators", path)
    if not isinstance(estimators, list) or not estimators:
        raise InputError(f"{path}: field estimators: expected a non-empty list")
    group_name = _require(summary, "pose_group", path)
    if group_name not in POSE_GROUPS:
        raise InputError(f"{path}: field pose_group: expected one of {'|'.join(POSE_GROUPS)}, "
                         f"got {json.dumps(group_name)}")
    group = POSE_GROUPS[group_name]

    result = {"scenario": str(summary.get("scenario", "")),
              "num_robots": summary.get("num_robots"), "trials": trials,
              "pose_group": group, "estimators": [], "batch_vs_filter": None}
    names = set()
    for i, est in enumerate(estimators):
        where = f"{path}: estimators[{i}]"
        name = _require(est, "name", where)
        kind = _require(est, "kind", where)
        if not isinstance(name, str) or not name or name in names:
            raise InputError(f"{where}.name: expected a unique non-empty string")
        if kind not in KINDS:
            raise InputError(f"{where}.kind: expected one of {'|'.join(KINDS)}, got {json.dumps(kind)}")
        names.add(name)
        estimates = _require(est, "estimates", where)
        if not isinstance(estimates, list) or not estimates:
            raise InputError(f"{where}.estimates: expected a non-empty list")
        out = {"name": name, "kind": kind, "estimates": []}
        for j, e in enumerate(estimates):
            ew = f"{where}.estimates[{j}]"
            item = {}
            for key in ("observer", "target"):
                v = _require(e, key, ew)
                if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                    raise InputError(f"{ew}.{key}: expected a non-negative integer")
                item[key] = v
            for key in ("position_armse_m", "attitude_armse_rad", "nees"):
                item[key] = _number(_require(e, key, ew), f"{ew}.{key}", nullable=True)
            for key in ("w2_mean", "w2_cov"):
                item[key] = _number(e.get(key), f"{ew}.{key}", nullable=True)
            nees_trials = _require(e, "nees_trials", ew)
            if not isinstance(nees_trials, list) or len(nees_trials) != trials:
                raise InputError(f"{ew}.nees_trials: expected a list of trials={trials} numbers")
            item["nees_trials"] = [_number(v, f"{ew}.nees_trials") for v in nees_trials]
            item["series"] = None
            ts = e.get("timeseries")
            if ts is None and kind != "batch":
                raise InputError(f"{ew}: missing field 'timeseries'")
            if ts is not None:
                item["series"] = _read_referenced(result_dir, ts, f"{ew}.timeseries",
                                                  group.ts_header, TS_OPTIONAL)
            armse = _require(e, "armse_timeseries", ew)
            item["armse"] = _read_referenced(result_dir, armse, f"{ew}.armse_timeseries",
                                             group.armse_header)
            out["estimates"].append(item)
        result["estimators"].append(out)

    table = summary.get("batch_vs_filter")
    if table is not None:
        if not isinstance(table, list):
            raise InputError(f"{path}: field batch_vs_filter: expected a list")
        rows = []
        for i, row in enumerate(table):
            rw = f"{path}: batch_vs_filter[{i}]"
            robot = _require(row, "robot", rw)
            entry = {"robot": robot}
            for side in ("centralized", "batch"):
                part = _require(row, side, rw)
                entry[side] = {k: _number(part.get(k) if isinstance(part, dict) else None,
                                          f"{rw}.{side}.{k}", nullable=True)
                               for k in ("position_armse_m", "attitude_armse_rad", "nees")}
            rows.append(entry)
        result["batch_vs_filter"] = rows
    return result


# ---------------------------------------------------------------- figures

def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def observer_color(observer):
    """Black for the centralized estimate (observer 0), tab10 colors for robots 1, 2, ..."""
    return "black" if observer == 0 else f"C{(observer - 1) % 10}"


def observer_label(observer):
    return "centralized" if observer == 0 else f"robot {observer}"


def estimator_color(name, kind, index):
    if kind == "centralized":
        return "black"
    if kind == "batch":
        return "0.55"
    fixed = {"proposed": "C0", "proposed_no_passive": "C9", "sota": "C3", "sota_no_passive": "C1"}
    return fixed.get(name, f"C{(index + 4) % 10}")


def _in_window(t, window):
    return window is None or window[0] <= t <= window[1]


def _title(results):
    return f"{results['scenario']}, N={results['num_robots']}, M={results['trials']}"


def _save(plt, fig, out_dir, name):
    """Lays the figure out, writes it as out_dir/name and returns the path."""
    fig.tight_layout()
    path = os.path.join(out_dir, name)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _error_band(ax, series, err_col, sig_col, color, label, zorder=False):
    """One estimate's error over time with its shaded +-3 sigma band."""
    t = series["time_s"]
    ax.fill_between(t, [-v for v in series[sig_col]], series[sig_col], color=color, alpha=0.2,
                    linewidth=0, **({"zorder": 1} if zorder else {}))
    ax.plot(t, series[err_col], color=color, linewidth=1.0, label=label,
            **({"zorder": 3} if zorder else {}))


def error_row_limits(results, window):
    """Symmetric y-limit per component row over every error figure's errors and 3-sigma."""
    limits = []
    for _, err_col, sig_col, _ in results["pose_group"].components:
        peak = 0.0
        for est in results["estimators"]:
            for e in est["estimates"]:
                s = e["series"]
                if s is None:
                    continue
                for t, err, sig in zip(s["time_s"], s[err_col], s[sig_col]):
                    if _in_window(t, window) and math.isfinite(err) and math.isfinite(sig):
                        peak = max(peak, abs(err), abs(sig))
        limits.append(1.05 * peak if peak > 0 else 1.0)
    return limits


def plot_errors(results, est, limits, window, out_dir):
    plt = _pyplot()
    curves = list(est["estimates"])
    if est["kind"] == "distributed":  # overlay the centralized reference in every panel
        for other in results["estimators"]:
            if other["kind"] == "centralized":
                curves += [e for e in other["estimates"] if e["observer"] == 0]
    targets = sorted({e["target"] for e in est["estimates"]})
    fig, axes = plt.subplots(3, len(targets), figsize=(4.2 * len(targets) + 0.8, 7.5),
                             sharex=True, squeeze=False)
    for col, target in enumerate(targets):
        mine = sorted((e for e in curves if e["target"] == target), key=lambda e: e["observer"])
        for row, (comp, err_col, sig_col, unit) in enumerate(results["pose_group"].components):
            ax = axes[row][col]
            for e in mine:
                _error_band(ax, e["series"], err_col, sig_col, observer_color(e["observer"]),
                            observer_label(e["observer"]), zorder=True)
            ax.set_ylim(-limits[row], limits[row])
            if window:
                ax.set_xlim(*window)
            ax.grid(True, alpha=0.3)
            if row == 0:
                ax.set_title(f"target robot {target}")
            if col == 0:
                ax.set_ylabel(f"{comp} error [{unit}]")
            if row == 2:
                ax.set_xlabel("time [s]")
        axes[0][col].legend(fontsize=8, loc="upper right")
    fig.suptitle(f"{est['name']}: errors and ±3σ bounds (trial 0), {_title(results)}")
    return _save(plt, fig, out_dir, f"errors_{est['name']}.png")


def plot_nees(results, out_dir):
    plt = _pyplot()
    data, positions, colors, ticks, groups = [], [], [], [], []
    x = 0.0
    for est in results["estimators"]:
        start = x
        for e in sorted(est["estimates"], key=lambda e: (e["observer"], e["target"])):
            x += 1.0
            data.append(e["nees_trials"])
            positions.append(x)
            colors.append(observer_color(e["observer"]))
            ticks.append(f"{'C' if e['observer'] == 0 else e['observer']}→{e['target']}")
        groups.append((est["name"], start + 0.5, x + 0.5))
        x += 1.0  # gap between estimators
    fig, ax = plt.subplots(figsize=(min(18.0, max(6.0, 0.4 * len(data) + 2.0)), 4.8))
    boxes = ax.boxplot(data, positions=positions, widths=0.6, patch_artist=True, showmeans=True,
                       showfliers=True,
                       medianprops={"color": "black", "linewidth": 1.5},
                       meanprops={"marker": "o", "markerfacecolor": "white",
                                  "markeredgecolor": "black", "markersize": 5},
                       flierprops={"marker": "+", "markersize": 4})
    for patch, color in zip(boxes["boxes"], colors):
        patch.set_facecolor(color)
        patch.set_alpha(0.5)
    lo, hi = nees_bounds(results["trials"], results["pose_group"].dof)
    for bound in (lo, hi):
        ax.axhline(bound, color="0.3", linestyle="--", linewidth=1.0)
    ax.plot([], [], color="0.3", linestyle="--",
            label=f"99% bounds of the {results['trials']}-trial mean ({lo:.3g}, {hi:.3g})")
    ax.axhline(1.0, color="0.6", linewidth=0.8)
    ax.set_xticks(positions)
    ax.set_xticklabels(ticks, fontsize=8)
    for k, (name, a, b) in enumerate(groups):
        if k:
            ax.axvline(a - 0.5, color="0.8", linewidth=0.8)
        ax.text(0.5 * (a + b), 1.01, name, ha="center", va="bottom", fontsize=9,
                transform=ax.get_xaxis_transform())
    ax.set_xlim(0.0, x)
    ax.set_xlabel("observer → target (C = centralized)")
    ax.set_ylabel("NEES per trial [-]")
    ax.set_title(f"NEES, {_title(results)}", pad=18)
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(True, axis="y", alpha=0.3)
    return _save(plt, fig, out_dir, "nees_boxplot.png")


def plot_w2(results, out_dir):
    plt = _pyplot()
    pairs = sorted({(e["observer"], e["target"]) for est in results["estimators"]
                    for e in est["estimates"] if e["w2_mean"] is not None or e["w2_cov"] is not None})
    with_w2 = [(i, est) for i, est in enumerate(results["estimators"])
               if any(e["w2_mean"] is not None or e["w2_cov"] is not None for e in est["estimates"])]
    bars = len(pairs) * max(1, len(with_w2))
    fig, axes = plt.subplots(2, 1, figsize=(min(18.0, max(7.0, 0.25 * bars + 2.5)), 7.0), sharex=True)
    parts = [("w2_mean", "mean part\n|μ ⊖ μ_c| [tangent units]"),
             ("w2_cov", "covariance part\nBures(Σ, Σ_c) [tangent units]")]
    width = 0.8 / max(1, len(with_w2))
    for ax, (key, label) in zip(axes, parts):
        if not pairs:
            ax.text(0.5, 0.5, "no W2 values in this run", ha="center", va="center",
                    transform=ax.transAxes)
        for k, (index, est) in enumerate(with_w2):
            by_pair = {(e["observer"], e["target"]): e[key] for e in est["estimates"]}
            xs, ys = [], []
            for p, pair in enumerate(pairs):
                if by_pair.get(pair) is not None:
                    xs.append(p - 0.4 + width * (k + 0.5))
                    ys.append(by_pair[pair])
            ax.bar(xs, ys, width=width, label=est["name"],
                   color=estimator_color(est["name"], est["kind"], index))
        ax.set_xticks(range(len(pairs)))
        ax.set_xticklabels([f"{'C' if o == 0 else o}→{t}" for o, t in pairs])
        ax.set_ylabel(label)
        ax.grid(True, axis="y", alpha=0.3)
        if with_w2:
            ax.legend(fontsize=8)
    axes[-1].set_xlabel("observer → target")
    fig.suptitle(f"time-averaged 2-Wasserstein parts vs centralized, {_title(results)}")
    return _save(plt, fig, out_dir, "w2.png")


def armse_style(name, kind, observer, index):
    """(color, linestyle, alpha): black centralized, gray batch, solid proposed*, dashed sota*."""
    if kind == "centralized":
        return "black", "-", 1.0
    if kind == "batch":
        return "0.55", "-", 1.0
    alpha = 0.55 if name.endswith("_no_passive") else 1.0
    if name.startswith("proposed"):
        return observer_color(observer), "-", alpha
    if name.startswith("sota"):
        return observer_color(observer), "--", alpha
    return observer_color(observer), ":", alpha


def _fit_y_to_window(ax, window):
    """Rescales the y axis to the lines' values inside the x window, so that
    curves close together there (the paper's zoomed S2 figure) can be told
    apart."""
    values = [y for line in ax.get_lines() for x, y in zip(line.get_xdata(), line.get_ydata())
              if window[0] <= x <= window[1] and y == y]
    if values:
        low, high = min(values), max(values)
        pad = 0.05 * (high - low) if high > low else 0.05 * abs(high) + 1e-12
        ax.set_ylim(low - pad, high + pad)


def plot_armse(results, target, window, out_dir):
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(10.5, 6.5), sharex=True)
    rows = [("position_armse_m", "position aRMSE [m]"), ("attitude_armse_rad", "heading aRMSE [rad]")]
    for index, est in enumerate(results["estimators"]):
        for e in sorted(est["estimates"], key=lambda e: e["observer"]):
            if e["target"] != target:
                continue
            color, style, alpha = armse_style(est["name"], est["kind"], e["observer"], index)
            label = est["name"] if e["observer"] == 0 else f"{est['name']}, robot {e['observer']}"
            for ax, (col, _) in zip(axes, rows):
                ax.plot(e["armse"]["time_s"], e["armse"][col], color=color, linestyle=style,
                        alpha=alpha, linewidth=1.2, label=label)
    for ax, (_, ylabel) in zip(axes, rows):
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if window:
            ax.set_xlim(*window)
            _fit_y_to_window(ax, window)
    axes[0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"aRMSE of robot {target} over {results['trials']} trials, {_title(results)}")
    return _save(plt, fig, out_dir, f"armse_target{target}.png")


def plot_passive(results, target, window, out_dir):
    """Every observer's error of `target` with and without passive listening, side by side."""
    by_name = {est["name"]: est for est in results["estimators"]}
    pair = [by_name.get("proposed"), by_name.get("proposed_no_passive")]
    if None in pair:
        return None
    plt = _pyplot()
    components = results["pose_group"].components
    fig, axes = plt.subplots(len(components), 2, figsize=(11.0, 7.5), sharex=True, sharey="row",
                             squeeze=False)
    for col, est in enumerate(pair):
        for row, (comp, err_col, sig_col, unit) in enumerate(components):
            ax = axes[row][col]
            for e in sorted(est["estimates"], key=lambda e: e["observer"]):
                if e["target"] == target:
                    _error_band(ax, e["series"], err_col, sig_col, observer_color(e["observer"]),
                                observer_label(e["observer"]))
            ax.set_xlim(*window)
            _fit_y_to_window(ax, window)
            ax.grid(True, alpha=0.3)
            if row == 0:
                ax.set_title(est["name"])
            if col == 0:
                ax.set_ylabel(f"{comp} error [{unit}]")
        axes[-1][col].set_xlabel("time [s]")
    axes[0][0].legend(fontsize=8, loc="upper right")
    fig.suptitle(f"robot {target} as estimated by every robot, ±3σ (trial 0), {_title(results)}")
    return _save(plt, fig, out_dir, f"passive_target{target}.png")


def plot_w2_series(results, observer, window, out_dir):
    """The W2 parts over time of every estimate of `observer`, every distributed estimator."""
    curves = [(index, est, e) for index, est in enumerate(results["estimators"])
              if est["kind"] == "distributed"
              for e in est["estimates"] if e["observer"] == observer and e["series"] is not None]
    if not curves:
        return None
    plt = _pyplot()
    targets = sorted({e["target"] for _, _, e in curves})
    fig, axes = plt.subplots(2, len(targets), figsize=(5.5 * len(targets) + 1.0, 6.5),
                             sharex=True, squeeze=False)
    for col, target in enumerate(targets):
        for index, est, e in curves:
            if e["target"] != target:
                continue
            _, style, alpha = armse_style(est["name"], est["kind"], observer, index)
            color = estimator_color(est["name"], est["kind"], index)
            for row, key in enumerate(("w2_mean", "w2_cov")):
                points = [(t, v) for t, v in zip(e["series"]["time_s"], e["series"][key])
                          if v is not None]
                axes[row][col].plot([p[0] for p in points], [p[1] for p in points], color=color,
                                    linestyle=style, alpha=alpha, linewidth=1.2, label=est["name"])
        for row, label in enumerate(("W2 mean part [-]", "W2 covariance part [-]")):
            ax = axes[row][col]
            ax.set_xlim(*window)
            _fit_y_to_window(ax, window)
            ax.grid(True, alpha=0.3)
            if col == 0:
                ax.set_ylabel(label)
        axes[0][col].set_title(f"robot {observer}'s estimate of robot {target}")
        axes[-1][col].set_xlabel("time [s]")
    axes[0][0].legend(fontsize=8, loc="upper right")
    fig.suptitle(f"2-Wasserstein parts vs centralized (trial 0), {_title(results)}")
    return _save(plt, fig, out_dir, f"w2_observer{observer}.png")


def _fmt(value):
    return "n/a" if value is None else f"{value:.4g}"


def write_batch_table(rows, out_dir):
    lines = ["| robot | position aRMSE centralized [m] | position aRMSE batch [m] "
             "| attitude aRMSE centralized [rad] | attitude aRMSE batch [rad] "
             "| NEES centralized | NEES batch |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        c, b = r["centralized"], r["batch"]
        lines.append(f"| {r['robot']} | {_fmt(c['position_armse_m'])} | {_fmt(b['position_armse_m'])} "
                     f"| {_fmt(c['attitude_armse_rad'])} | {_fmt(b['attitude_armse_rad'])} "
                     f"| {_fmt(c['nees'])} | {_fmt(b['nees'])} |")
    path = os.path.join(out_dir, "batch_vs_filter.md")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return path


def make_figures(results, out_dir, window=None, focus_target=1, focus_observer=3):
    """Writes every figure; returns the paths written."""
    os.makedirs(out_dir, exist_ok=True)
    written = []
    limits = error_row_limits(results, window)
    for est in results["estimators"]:
        if est["kind"] in ("centralized", "distributed"):
            written.append(plot_errors(results, est, limits, window, out_dir))
    written.append(plot_nees(results, out_dir))
    written.append(plot_w2(results, out_dir))
    targets = sorted({e["target"] for est in results["estimators"] for e in est["estimates"]})
    for target in targets:
        written.append(plot_armse(results, target, window, out_dir))
    if results["batch_vs_filter"] is not None:
        written.append(write_batch_table(results["batch_vs_filter"], out_dir))
    focus_window = window or (0.0, 20.0)  # the paper's 20 s windows
    for path in (plot_passive(results, focus_target, focus_window, out_dir),
                 plot_w2_series(results, focus_observer, focus_window, out_dir)):
        if path is not None:
            written.append(path)
    return written


def main(argv=None):
    parser = argparse.ArgumentParser(description="Draw the D-CLIPSE figures from a result directory.")
    parser.add_argument("result_dir")
    parser.add_argument("--out", help="output directory (default RESULT_DIR/figures)")
    parser.add_argument("--trial-window", nargs=2, type=float, metavar=("T0", "T1"),
                        help="limit the time axes of the error and aRMSE figures to [T0, T1] s "
                             "(the passive and W2-over-time figures: default [0, 20] s)")
    parser.add_argument("--focus-target", type=int, default=1,
                        help="the robot of the passive-listening figure (default 1)")
    parser.add_argument("--focus-observer", type=int, default=3,
                        help="the robot whose W2 parts over time are drawn (default 3)")
    args = parser.parse_args(argv)
    prog = os.path.basename(sys.argv[0]) or "plot_results.py"
    if args.trial_window and not args.trial_window[0] < args.trial_window[1]:
        print(f"{prog}: error: --trial-window: T0 must be less than T1", file=sys.stderr)
        return 2
    try:
        results = load_results(args.result_dir)
    except InputError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        return 2
    try:
        _pyplot()
    except ImportError as e:
        print(f"{prog}: error: {sys.executable} cannot import matplotlib ({e}); "
              "run with an interpreter that has python3-matplotlib", file=sys.stderr)
        return 1
    out_dir = args.out or os.path.join(args.result_dir, "figures")
    for path in make_figures(results, out_dir, args.trial_window, args.focus_target,
                             args.focus_observer):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
