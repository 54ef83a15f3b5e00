"""The published numbers the reports set our runs against, from the
repository's data/: the OPAC paper's Table 1 (data/opac_paper_table1.csv,
read at import: PAPER_TABLE1) and run lengths (PAPER_BUDGET), and the TD3
paper's curves (data/td3_paper_curves/<task>.csv: load_td3_curves, and the
curve at a step: td3_value_at). Needs only numpy."""
import csv
import os

import numpy as np

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA_DIR = os.path.join(REPO_ROOT, "data")
TD3_CURVES_DIR = os.path.join(DATA_DIR, "td3_paper_curves")


def load_paper_table1(path=os.path.join(DATA_DIR, "opac_paper_table1.csv")):
    """The OPAC paper's Table 1 ("maximum average return over 5 trials"):
    {task: {preset: (mean, std)}}, std None where the paper gives none."""
    table = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            table.setdefault(row["task"], {})[row["preset"]] = (
                float(row["mean"]), float(row["std"]) if row["std"] else None)
    return table


PAPER_TABLE1 = load_paper_table1()
# The paper's run lengths.
PAPER_BUDGET = {"ant": 3000000, "half_cheetah": 3000000, "hopper": 1000000, "humanoid": 10000000,
                "inverted_pendulum": 1000000, "walker2d": 3000000}

# The TD3 paper's published curves: one evaluation every 5000 steps from step 0.
TD3_EVAL_INTERVAL = 5000


def load_td3_curves(directory, task):
    """The TD3 paper's curves of one task: (steps, returns[seed, point]) from
    <directory>/<task>.csv (data/td3_paper_curves: a step column, then one
    column per seed), or None if there is none."""
    path = os.path.join(directory, "%s.csv" % task)
    if not os.path.exists(path):
        return None
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return table[:, 0].astype(np.int64), np.ascontiguousarray(table[:, 1:].T)


def td3_value_at(steps, returns, step):
    """The TD3 paper curve at `step`: the last curve point at or before it.

    `steps` (n,) and `returns` (seeds, n) as load_td3_curves gives them.
    Returns a dict: requested_step; step (the curve point used); exact (step
    == requested_step); beyond_end (requested_step after the curve's last
    point, which is then used); mean, std (population, across seeds) there;
    n_seeds; max_mean, max_mean_step (the maximum of the mean curve over the
    points up to `step`, the Table 1 statistic for a run of that length).
    None if `step` is before the curve's first point."""
    steps = np.asarray(steps)
    returns = np.atleast_2d(np.asarray(returns, dtype=np.float64))
    idx = int(np.searchsorted(steps, step, side="right")) - 1
    if idx < 0:
        return None
    mean = returns.mean(axis=0)
    std = returns.std(axis=0)
    best = int(np.argmax(mean[: idx + 1]))
    return {
        "requested_step": int(step), "step": int(steps[idx]), "exact": int(steps[idx]) == int(step),
        "beyond_end": int(step) > int(steps[-1]),
        "mean": float(mean[idx]), "std": float(std[idx]), "n_seeds": int(returns.shape[0]),
        "max_mean": float(mean[best]), "max_mean_step": int(steps[best]),
    }
