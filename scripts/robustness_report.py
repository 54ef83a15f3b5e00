#!/usr/bin/env python3
"""How robust trained policies are: ./opac robustness.

    ./opac robustness [--out DIR] [--episodes N] [--threads N] [--axes a,b]
                      [--threshold R] [LABEL=]CHECKPOINT ...
    ./opac robustness --replot DIR [--threshold R]

Runs opac_robustness on the checkpoints (the paper's evaluation protocol,
nominal and under each perturbation of the grid: mass and friction scale
0.5 to 1.5, action latency 0 to 3 control periods, observation noise,
pushes), then writes DIR/robustness.csv, DIR/robustness.png (return
against each perturbation, one line per label: the mean over its
checkpoints and one standard deviation) and DIR/robustness.md (the share
of the nominal return kept over each axis's inner half and at its edges,
then each checkpoint's run from the eval.csv beside it: the checkpoint's
nominal return, the run's final evaluation and, with --threshold, its
first step at that return: what randomisation cost in training).
--replot redraws the figure and the table from DIR/robustness.csv.
"""
import argparse
import csv
import os
import subprocess
import sys
from collections import OrderedDict, defaultdict

AXES = ["mass", "friction", "latency", "noise", "push"]
TITLES = {"mass": "mass scale", "friction": "friction scale", "latency": "action latency (control periods)",
          "noise": "observation noise (std)", "push": "push (m/s per axis, every 2 s)"}
NOMINAL = {"mass": 1.0, "friction": 1.0, "latency": 0.0, "noise": 0.0, "push": 0.0}
# The grid's inner half: the half of each axis's range nearest its nominal value.
INNER = {"mass": (0.75, 1.25), "friction": (0.75, 1.25), "latency": (0, 1.5), "noise": (0, 0.05), "push": (0, 1.0)}


def read_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in ("value", "mean", "std", "nominal_mean", "fraction"):
            r[k] = float(r[k])
    return rows


def groups(rows):
    """label -> axis -> value -> [fraction, return] per checkpoint."""
    out = OrderedDict()
    for r in rows:
        out.setdefault(r["label"], defaultdict(lambda: defaultdict(list)))
        out[r["label"]][r["axis"]][r["value"]].append((r["fraction"], r["mean"]))
    return out


def mean_std(xs):
    m = sum(xs) / len(xs)
    return m, (sum((x - m) ** 2 for x in xs) / len(xs)) ** 0.5


def summary_table(rows):
    """Markdown: per label and axis, the smallest share of the nominal return over the inner half and at the edges."""
    lines = ["| policies | checkpoints | nominal return | axis | least kept over the inner half | kept at the low edge | kept at the high edge |",
             "|---|---|---|---|---|---|---|"]
    for label, axes in groups(rows).items():
        checkpoints = len({r["checkpoint"] for r in rows if r["label"] == label})
        nominal = mean_std([r["nominal_mean"] for r in rows if r["label"] == label and r["axis"] == AXES[0]
                            and r["value"] == NOMINAL[AXES[0]]] or [0.0])[0]
        for axis in AXES:
            if axis not in axes:
                continue
            values = sorted(axes[axis])
            kept = {v: mean_std([f for f, _ in axes[axis][v]])[0] for v in values}
            lo, hi = INNER[axis]
            inner = [kept[v] for v in values if lo - 1e-9 <= v <= hi + 1e-9]
            low_edge = kept[values[0]] if values[0] < NOMINAL[axis] else None
            lines.append("| %s | %d | %.0f | %s | %.0f%% | %s | %.0f%% (%g) |" % (
                label, checkpoints, nominal, axis, 100 * min(inner),
                "%.0f%% (%g)" % (100 * low_edge, values[0]) if low_edge is not None else "—",
                100 * kept[values[-1]], values[-1]))
    return "\n".join(lines) + "\n"


def read_evaluations(run_dir):
    """[(step, mean)] of the eval.csv beside a checkpoint, or []."""
    try:
        with open(os.path.join(run_dir, "eval.csv"), newline="") as f:
            return [(int(float(r["step"])), float(r["mean"])) for r in csv.DictReader(f)]
    except (OSError, KeyError, ValueError):
        return []


def training_table(rows, threshold):
    """Markdown: per label, what training its checkpoints' runs cost (their eval.csv beside each checkpoint): the
    nominal return of each checkpoint, the run's final evaluation, and the first step at `threshold`."""
    lines = ["| policies | run | checkpoint's step | its nominal return | final evaluation | first step at %s |" % (
        "the threshold" if threshold is None else "%g" % threshold), "|---|---|---|---|---|---|"]
    seen = set()
    for r in rows:
        key = (r["label"], r["checkpoint"])
        if key in seen:
            continue
        seen.add(key)
        run_dir = os.path.dirname(r["checkpoint"])
        evals = read_evaluations(run_dir)
        final = "%.0f (step %d)" % (evals[-1][1], evals[-1][0]) if evals else "—"
        reach = next((s for s, m in evals if threshold is not None and m >= threshold), None)
        lines.append("| %s | %s | %s | %.0f | %s | %s |" % (
            r["label"], run_dir, r["step"], r["nominal_mean"], final,
            "—" if threshold is None else ("not reached" if reach is None else "%d" % reach)))
    return "\n".join(lines) + "\n"


def plot(rows, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    present = [a for a in AXES if any(r["axis"] == a for r in rows)]
    fig, axs = plt.subplots(1, len(present), figsize=(3.6 * len(present), 3.4), squeeze=False)
    for ax, axis in zip(axs[0], present):
        for label, axes in groups(rows).items():
            values = sorted(axes[axis])
            stats = [mean_std([ret for _, ret in axes[axis][v]]) for v in values]
            means = [m for m, _ in stats]
            ax.plot(values, means, marker="o", markersize=3, label=label)
            if any(len(axes[axis][v]) > 1 for v in values):
                ax.fill_between(values, [m - s for m, s in stats], [m + s for m, s in stats], alpha=0.2)
        lo, hi = INNER[axis]
        ax.axvspan(lo, hi, color="0.9", zorder=0)
        ax.set_xlabel(TITLES[axis])
        ax.grid(alpha=0.3)
    axs[0][0].set_ylabel("return (paper's protocol)")
    axs[0][-1].legend(fontsize=8)
    fig.suptitle("Return under perturbations (grey: the grid's inner half; shading: one std over checkpoints)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(png, dpi=110)


def write_report(out_dir, threshold=None):
    rows = read_rows(os.path.join(out_dir, "robustness.csv"))
    plot(rows, os.path.join(out_dir, "robustness.png"))
    with open(os.path.join(out_dir, "robustness.md"), "w") as f:
        f.write("<!-- Generated by ./opac robustness (scripts/robustness_report.py) from robustness.csv. -->\n")
        f.write("# Robustness\n\n![return under perturbations](robustness.png)\n\n")
        f.write("The share of each group's nominal return its policies keep (the mean over its checkpoints "
                "of each one's return under the perturbation over its own nominal return).\n\n")
        f.write(summary_table(rows))
        f.write("\nThe runs behind the checkpoints (each run's eval.csv beside its checkpoint, the paper's protocol "
                "on the nominal task): what the randomisation cost in nominal return and in steps.\n\n")
        f.write(training_table(rows, threshold))


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="robustness", help="folder of robustness.csv, .png and .md (default ./robustness)")
    p.add_argument("--episodes", type=int, help="episodes per condition (default: the run's evaluation count)")
    p.add_argument("--threads", type=int, default=2, help="conditions evaluated at once (default 2)")
    p.add_argument("--axes", help="a comma-separated subset of " + ",".join(AXES))
    p.add_argument("--replot", metavar="DIR", help="redraw DIR/robustness.png and .md from DIR/robustness.csv")
    p.add_argument("--threshold", type=float, help="the return whose first step each run's table row gives")
    p.add_argument("checkpoints", nargs="*", help="[LABEL=]CHECKPOINT; one label, one line (default: the folder)")
    a = p.parse_args(argv)
    if a.replot:
        write_report(a.replot, a.threshold)
        return 0
    if not a.checkpoints:
        p.error("give at least one checkpoint (or --replot DIR)")
    tool = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".ws", "devel", "lib", "opac", "opac_robustness")
    os.makedirs(a.out, exist_ok=True)
    cmd = [tool, "--out", os.path.join(a.out, "robustness.csv"), "--threads", str(a.threads)]
    if a.episodes:
        cmd += ["--episodes", str(a.episodes)]
    if a.axes:
        cmd += ["--axes", a.axes]
    code = subprocess.call(cmd + a.checkpoints)
    if code != 0:
        return code
    write_report(a.out, a.threshold)
    print("robustness: wrote %s/robustness.csv, robustness.png and robustness.md" % a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
