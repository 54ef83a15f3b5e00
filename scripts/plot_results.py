#!/usr/bin/python3
"""Learning curves and the paper's Table 1 from a tree of opac_train runs.

usage: plot_results.py [--runs results/runs] [--out results] [--td3-curves DIR]
                       [--tasks T ...] [--presets P ...] [--finished-only]
                       [--compare-precision BF16_RUNS] [--compare-ablations ABLATIONS]

Reads <runs>/<task>/<preset>/seed<seed>/eval.csv (the files opac_train
writes: step,mean,std,min,max,wall_s; "mean" is the mean return of one
evaluation of one seed) and, where there is one, values.csv next to it
(step,estimate,return,bias,critic_std,alpha,entropy, a row per evaluation:
the critics' mean estimate at states of value-rollout episodes, the mean
discounted return collected from them, bias = estimate - return, the spread
across the critics, the entropy temperature and the policy's entropy; nan
where no state qualified) and writes

  <out>/<task>.png   every preset's across-seed mean evaluation curve with a
                     shaded band of one across-seed standard deviation (as the
                     paper's Figure 1); with --td3-curves, the TD3 paper's mean
                     curve as a dashed line;
  <out>/summary.md   (also printed) the paper's Table 1 layout: rows = tasks,
                     columns = presets, cell = the maximum over evaluation
                     points of the across-seed mean, +- the across-seed std at
                     that point; a table of the final mean +- std with the
                     number of seeds and the last step; per task, the paper's
                     Table 1 values and the TD3 paper curve at our last step;
                     per task with values.csv rows, the value bias table:
                     bias, estimate and return at the last step common to the
                     seeds and the mean bias over the last 10 evaluations,
                     mean +- std over seeds;
  <out>/<task>_bias.png  (tasks with values.csv rows) every preset's
                     across-seed mean bias (estimate - return) with a band of
                     one std, and below it the mean estimate (solid) and
                     return (dashed).

With --compare-precision BF16_RUNS (a second tree, of bf16 runs), it also
writes <out>/precision.md: per task and preset with runs in both trees (the
fp32 runs of the bf16 runs' seeds), each precision's Table 1 statistic,
final return and wall time, and at how many common evaluation steps the
bf16 across-seed mean lies within the fp32 seeds' range; and
<out>/<task>_precision.png, both curves and that range.

With --compare-ablations ABLATIONS (a folder of ablation trees,
ABLATIONS/<name>/<task>/<preset>/seed<N>, each the runs of one variant of
a preset made with opac_train --set), it also writes <out>/ablations.md: per
task and preset, the paper's default (the --runs cells, only the seeds the
ablations ran) and each variant, with the learner settings in which the
variant's config.yaml differs from the default's (of the settings both list), each seed's final return,
the Table 1 statistic, the final return, the mean bias over the last 10
evaluations and that bias as a share of the return, and the wall time; and
<out>/<task>_<preset>_ablations.png, each variant's return curve and its bias curve.

Statistics follow the paper's definition (its Table 1; docs/trainer.md): for every
evaluation point the mean over the seeds, then the maximum over the run; the
std is the population std (numpy's default, ddof=0) across the seeds at that
point. Only evaluation points present in every seed of a cell count: seeds of
different lengths are truncated to their common steps, and the summary says
so. A step logged twice (a run resumed from a checkpoint older than its last
evaluations re-evaluates those steps) counts once, with its last value.
The value statistics are the same over the evaluations where bias, estimate
and return are all numbers (a seed's nan rows are left out).

The summarising functions (read_eval_csv, read_values_csv, summarize,
summarize_values, td3_value_at, summary_markdown) need only numpy and are
importable without matplotlib.
"""
import argparse
import csv
import io
import math
import os
import re
import sys

import numpy as np

import run_statistics as rs

# The six tasks in the paper's Table 1 order, and their Gym names.
PAPER_NAMES = {
    "ant": "Ant",
    "half_cheetah": "HalfCheetah",
    "hopper": "Hopper",
    "humanoid": "Humanoid",
    "inverted_pendulum": "InvertedPendulum",
    "walker2d": "Walker2d",
}
TASK_ORDER = list(PAPER_NAMES)
PRESET_ORDER = ["opac_mean", "opac_median", "sac", "td3"]
PRESET_LABELS = {
    "opac_mean": "OPAC mean of smaller 2",
    "opac_median": "OPAC median of 3",
    "sac": "SAC",
    "td3": "TD3",
}
PRESET_COLORS = {"opac_mean": "tab:red", "opac_median": "tab:purple", "sac": "tab:blue", "td3": "tab:green"}

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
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

MISSING = "—"
SEED_DIR = re.compile(r"^seed(\d+)$")

# values.csv's columns (opac_train's header) and the number of last
# evaluations whose bias the value-bias table averages.
VALUE_COLUMNS = ("step", "estimate", "return", "bias", "critic_std", "alpha", "entropy")
BIAS_WINDOW = 10


# ---------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------
# A run's wall times mean something only from a quiet machine: one whose
# 1-minute load per core (eval.csv's load_per_core, recorded at each
# evaluation since 2026-12-22) had a median over the run of at most this,
# that is, about one runnable thread per core. Every other run's tables show
# steps only.
QUIET_LOAD_PER_CORE = 1.25
WALL_RULE = ("Wall times come only from runs made on a quiet machine: a run records the machine's 1-minute load per "
             "core at each evaluation (eval.csv's load_per_core), and one whose median is at most %.2f (about one "
             "runnable thread per core) gives its wall time; every other run, and every run made before the load was "
             "recorded, shows steps only, since its wall time measures the machine's other load as much as the run."
             % QUIET_LOAD_PER_CORE)


def no_rows_info():
    """read_eval_csv's info for a file without rows."""
    return {"duplicates": 0, "bad_rows": 0, "wall_s": {}, "load_per_core": None, "quiet": False}


def read_csv_log(path, required):
    """The rows of one of opac_train's CSV logs (eval.csv, values.csv).
    Returns (header, rows, cut): header = the column names (stripped), None
    for an empty file; rows = [(line number, cells)] of the lines after the
    header that are not blank; cut = the file's last line is one of those
    rows and has no newline (opac_train ends every row with one: that row was
    being written when the run stopped). Raises ValueError, naming the file,
    if the header lacks one of the `required` columns."""
    with open(path, newline="") as f:
        text = f.read()
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None:
        return None, [], False
    header = [h.strip() for h in header]
    missing = [c for c in required if c not in header]
    if missing:
        raise ValueError("%s: no %s column%s in header %r" % (path, " and ".join(missing),
                                                               "s" if len(missing) > 1 else "", header))
    rows = [(reader.line_num, row) for row in reader if row and any(c.strip() for c in row)]
    cut = bool(rows) and not text.endswith(("\n", "\r")) and bool(text.splitlines()[-1].strip())
    return header, rows, cut


def float_cell(row, i):
    """The float in row[i], NaN where it does not read as one."""
    try:
        return float(row[i])
    except ValueError:
        return float("nan")


def read_eval_csv(path):
    """Reads one run's eval.csv. Returns (steps, means, info): steps ascending
    ints, means floats, one value per step (the last one logged for a step);
    info = {"duplicates": steps logged more than once, "bad_rows": rows that
    could not be parsed (e.g. a line cut short by a crash), "wall_s": {step:
    wall seconds of the run at that evaluation} (empty without a wall_s
    column, and unless the run was quiet), "load_per_core": the median load
    per core over its evaluations (None without the column), "quiet": that
    median is at most QUIET_LOAD_PER_CORE}."""
    by_step = {}
    wall_by_step = {}
    loads = []
    duplicates = 0
    bad_rows = 0
    header, rows, _ = read_csv_log(path, ("step", "mean"))
    if header is None:
        return [], [], no_rows_info()
    i_step, i_mean = header.index("step"), header.index("mean")
    i_wall = header.index("wall_s") if "wall_s" in header else None
    i_load = header.index("load_per_core") if "load_per_core" in header else None
    for _, row in rows:
        try:
            step = int(float(row[i_step]))
            value = float(row[i_mean])
        except (IndexError, ValueError):
            bad_rows += 1
            continue
        if len(row) < len(header) or not math.isfinite(value):
            bad_rows += 1
            continue
        if step in by_step:
            duplicates += 1
        by_step[step] = value
        if i_wall is not None:
            wall = float_cell(row, i_wall)
            if math.isfinite(wall):
                wall_by_step[step] = wall
            else:
                wall_by_step.pop(step, None)
        if i_load is not None and math.isfinite(float_cell(row, i_load)):
            loads.append(float_cell(row, i_load))
    steps = sorted(by_step)
    load = None
    if loads:
        ordered = sorted(loads)
        half = len(ordered) // 2
        load = ordered[half] if len(ordered) % 2 else 0.5 * (ordered[half - 1] + ordered[half])
    quiet = load is not None and load <= QUIET_LOAD_PER_CORE
    return steps, [by_step[s] for s in steps], {"duplicates": duplicates, "bad_rows": bad_rows,
                                                 "wall_s": wall_by_step if quiet else {},
                                                 "load_per_core": load, "quiet": quiet}


def read_values_csv(path):
    """Reads one run's values.csv. Returns (steps, columns): steps an
    ascending int array, one entry per step (the last row logged for a step
    counts, as in read_eval_csv); columns = {name: float array aligned with
    steps} for every column but step (estimate, return, bias, critic_std,
    alpha, entropy), nan where the file says nan. A missing, empty or
    header-only file gives no steps and empty columns. The last line is
    dropped when it has no newline (a run stopped while writing it; its last
    number may be cut short). Raises ValueError, with the path and line
    number, for any other row that is not a whole row of numbers with a whole
    step, and for a header without values.csv's columns."""
    header, rows, cut = (None, [], False) if not os.path.exists(path) else read_csv_log(path, VALUE_COLUMNS)
    names = [c for c in (header or VALUE_COLUMNS) if c != "step"]
    if cut:
        rows = rows[:-1]
    by_step = {}
    for line, row in rows:
        try:
            if len(row) != len(header):
                raise ValueError("%d fields, the header has %d" % (len(row), len(header)))
            cells = dict(zip(header, row))
            step = float(cells["step"])
            if not step.is_integer():
                raise ValueError("step %r is not a whole number" % cells["step"])
            by_step[int(step)] = [float(cells[n]) for n in names]
        except ValueError as e:
            raise ValueError("%s:%d: malformed row %r: %s" % (path, line, ",".join(row), e))
    steps = sorted(by_step)
    table = np.array([by_step[s] for s in steps], dtype=np.float64).reshape(len(steps), len(names))
    return np.array(steps, dtype=np.int64), {n: table[:, i] for i, n in enumerate(names)}


def find_runs(root):
    """{task: {preset: {seed: run_dir}}} for every <root>/<task>/<preset>/seed<N>
    folder (with or without an eval.csv)."""
    runs = {}
    if not os.path.isdir(root):
        return runs
    for task in sorted(os.listdir(root)):
        task_dir = os.path.join(root, task)
        if not os.path.isdir(task_dir):
            continue
        for preset in sorted(os.listdir(task_dir)):
            preset_dir = os.path.join(task_dir, preset)
            if not os.path.isdir(preset_dir):
                continue
            for name in os.listdir(preset_dir):
                m = SEED_DIR.match(name)
                if m and os.path.isdir(os.path.join(preset_dir, name)):
                    runs.setdefault(task, {}).setdefault(preset, {})[int(m.group(1))] = os.path.join(preset_dir, name)
    return runs


def ablation_names(root):
    """The ablation trees (sub-folders) of an ablations folder, sorted; []
    when `root` is empty or no folder."""
    if not root or not os.path.isdir(root):
        return []
    return sorted(n for n in os.listdir(root) if os.path.isdir(os.path.join(root, n)))


def ablation_trees(root):
    """{name: find_runs(root/name)} of the ablation trees under `root` that
    hold runs: every reader of the ablations takes them from one reading."""
    trees = {name: find_runs(os.path.join(root, name)) for name in ablation_names(root)}
    return {name: tree for name, tree in trees.items() if tree}


def cell_seeds(seed_dirs, finished_only, notes):
    """[(seed, run_dir, done)] of the seeds of a cell to read, in seed order,
    done = the run has a DONE file; with finished_only, the unfinished seeds
    are left out and a line saying so appended to `notes`."""
    chosen = []
    for seed in sorted(seed_dirs):
        done = os.path.exists(os.path.join(seed_dirs[seed], "DONE"))
        if finished_only and not done:
            notes.append("seed %d left out: not finished (no DONE)" % seed)
            continue
        chosen.append((seed, seed_dirs[seed], done))
    return chosen


def load_cell(seed_dirs, finished_only=False):
    """Reads the seeds of one (task, preset) cell. Returns (curves, walls,
    notes): curves = {seed: (steps, means)}, walls = {seed: wall seconds of the
    run at its last evaluation} (seeds without a wall time left out), notes =
    list of strings."""
    curves, walls, notes = {}, {}, []
    for seed, run_dir, done in cell_seeds(seed_dirs, finished_only, notes):
        path = os.path.join(run_dir, "eval.csv")
        if not os.path.exists(path):
            steps, means, info = [], [], no_rows_info()
        else:
            steps, means, info = read_eval_csv(path)
        if not steps:
            notes.append("seed %d has no evaluations yet" % seed)
        elif not done:
            notes.append("seed %d not finished (no DONE), last evaluation at step %d" % (seed, steps[-1]))
        if info["duplicates"]:
            notes.append("seed %d: %d step(s) logged twice (resumed run), the last value kept" % (seed, info["duplicates"]))
        if info["bad_rows"]:
            notes.append("seed %d: %d unreadable row(s) skipped" % (seed, info["bad_rows"]))
        curves[seed] = (steps, means)
        if steps and steps[-1] in info["wall_s"]:
            walls[seed] = info["wall_s"][steps[-1]]
    return curves, walls, notes


def load_values_cell(seed_dirs, finished_only=False):
    """Reads the values.csv of the seeds of one (task, preset) cell (the
    seeds load_cell reads). Returns (values, notes): values = {seed: (steps,
    columns)} (read_values_csv) for the seeds with a row whose bias,
    estimate and return are numbers, only those rows; notes = list of
    strings about the seeds left out or with rows left out."""
    values, notes = {}, []
    for seed, run_dir, _ in cell_seeds(seed_dirs, finished_only, []):
        steps, columns = read_values_csv(os.path.join(run_dir, "values.csv"))
        ok = np.ones(len(steps), dtype=bool)
        for name in ("estimate", "return", "bias"):
            ok &= np.isfinite(columns[name])
        if not len(steps):
            notes.append("seed %d has no values.csv rows, left out" % seed)
        elif not ok.any():
            notes.append("seed %d: no values.csv row with a number for the bias, left out" % seed)
        else:
            if not ok.all():
                notes.append("seed %d: %d values.csv row(s) with nan left out" % (seed, int((~ok).sum())))
            values[seed] = (steps[ok], {n: c[ok] for n, c in columns.items()})
    return values, notes


def load_td3_curves(directory, task):
    """The TD3 paper's curves of one task: (steps, returns[seed, point]) from
    <directory>/<task>.csv (data/td3_paper_curves: a step column, then one
    column per seed), or None if there is none."""
    path = os.path.join(directory, "%s.csv" % task)
    if not os.path.exists(path):
        return None
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return table[:, 0].astype(np.int64), np.ascontiguousarray(table[:, 1:].T)


# ---------------------------------------------------------------------------
# Summarising (pure)
# ---------------------------------------------------------------------------
def summarize(curves):
    """Summary of one cell. `curves` = {seed: (steps, means)}, one evaluation
    curve per seed. Only the steps present in every seed count.

    Returns a dict:
      seeds, n_seeds          the seeds (sorted) and their number
      steps, mean, std        the common steps and, at each, the across-seed
                              mean and population std (numpy arrays)
      best_step, best_mean, best_std     the maximum of the mean curve (first
                              one if tied) and the std there (the paper's Table 1)
      final_step, final_mean, final_std  the last common step
      seed_last_steps         {seed: last step of that seed}
      values                  the values at the common steps, [seed, step] in
                              the order of seeds (numpy array)
      truncated               True if some seed has points outside the common steps
      dropped                 {seed: number of its points left out}
    best_* and final_* are None when there are no seeds or no common step."""
    seeds = sorted(curves)
    result = {
        "seeds": seeds, "n_seeds": len(seeds),
        "steps": np.zeros(0, dtype=np.int64), "mean": np.zeros(0), "std": np.zeros(0),
        "values": np.zeros((len(seeds), 0)), "best_step": None, "best_mean": None, "best_std": None,
        "final_step": None, "final_mean": None, "final_std": None,
        "seed_last_steps": {}, "truncated": False, "dropped": {},
    }
    if not seeds:
        return result
    tables = {}
    for seed in seeds:
        steps, means = curves[seed]
        if len(steps) != len(means):
            raise ValueError("seed %s: %d steps but %d values" % (seed, len(steps), len(means)))
        tables[seed] = dict(zip((int(s) for s in steps), (float(v) for v in means)))
        result["seed_last_steps"][seed] = max(tables[seed]) if tables[seed] else None
    common = set(tables[seeds[0]])
    for seed in seeds[1:]:
        common &= set(tables[seed])
    common = sorted(common)
    result["dropped"] = {seed: len(tables[seed]) - len(common) for seed in seeds}
    result["truncated"] = any(result["dropped"].values())
    if not common:
        return result
    values = np.array([[tables[seed][s] for s in common] for seed in seeds], dtype=np.float64)
    mean = values.mean(axis=0)
    std = values.std(axis=0)  # population std, ddof=0, as the paper and numpy
    best = int(np.argmax(mean))
    result.update({
        "steps": np.array(common, dtype=np.int64), "mean": mean, "std": std, "values": values,
        "best_step": common[best], "best_mean": float(mean[best]), "best_std": float(std[best]),
        "final_step": common[-1], "final_mean": float(mean[-1]), "final_std": float(std[-1]),
    })
    return result


def summarize_values(values, window=BIAS_WINDOW):
    """Value-bias summary of one cell. `values` = {seed: (steps, columns)}
    (load_values_cell's). Only the steps present in every seed count, as in
    summarize.

    Returns a dict:
      seeds, n_seeds, steps   as summarize's (steps: the common steps)
      bias, estimate, return  summarize() of each column (mean, std over seeds
                              at each common step; final_mean, final_std at
                              the last one)
      final_step              the last common step (None: no common step)
      recent_n                the number of last common evaluations averaged
                              (window, or fewer when there are fewer)
      recent_mean, recent_std each seed's mean bias over those evaluations,
                              mean and population std over seeds (None
                              without a common step)
      truncated, seed_last_steps  as summarize's"""
    result = {name: summarize({seed: (steps, columns[name]) for seed, (steps, columns) in values.items()})
              for name in ("bias", "estimate", "return")}
    bias = result["bias"]
    result.update({"seeds": bias["seeds"], "n_seeds": bias["n_seeds"], "steps": bias["steps"],
                   "final_step": bias["final_step"], "truncated": bias["truncated"],
                   "seed_last_steps": bias["seed_last_steps"], "recent_n": 0, "recent_mean": None,
                   "recent_std": None})
    if bias["final_step"] is not None:
        per_seed = bias["values"][:, -window:].mean(axis=1)
        result.update({"recent_n": int(min(window, len(bias["steps"]))), "recent_mean": float(per_seed.mean()),
                       "recent_std": float(per_seed.std())})
    return result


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


def ordered(names, order):
    """`names` with the ones in `order` first, in that order, then the rest sorted."""
    names = list(dict.fromkeys(names))
    return [n for n in order if n in names] + sorted(n for n in names if n not in order)


def fmt_pm(mean, std, digits=2):
    if mean is None:
        return MISSING
    if std is None:
        return "%.*f" % (digits, mean)
    return "%.*f +- %.*f" % (digits, mean, digits, std)


def fmt_duration(seconds):
    """Wall time as minutes below two hours, else hours: '5.6 min', '2.5 h'."""
    if seconds < 7200:
        return "%.1f min" % (seconds / 60.0)
    return "%.1f h" % (seconds / 3600.0)


def fmt_walls(walls):
    """The wall times of a cell's seeds: 'mean per run (min-max, n runs)'."""
    if not walls:
        return MISSING
    values = sorted(walls.values())
    if len(values) == 1:
        return fmt_duration(values[0])
    return "%s (%s to %s, %d runs)" % (fmt_duration(sum(values) / len(values)), fmt_duration(values[0]),
                                       fmt_duration(values[-1]), len(values))


def task_title(task):
    return PAPER_NAMES.get(task, task)


def preset_title(preset):
    label = PRESET_LABELS.get(preset)
    return "%s (`%s`)" % (label, preset) if label else "`%s`" % preset


def summary_markdown(summaries, tasks, presets, td3=None, notes=None, source="", walls=None, values=None,
                     bias_figures=False):
    """The Markdown report. summaries = {(task, preset): summarize(...)},
    absent for a cell without runs; td3 = {task: (steps, returns)} or None
    (no TD3 curves given); notes = {(task, preset): [str]}; walls =
    {(task, preset): {seed: wall seconds}} (load_cell's walls) or None;
    values = {(task, preset): (summarize_values(...), [note])} for the cells
    with values.csv rows (none: no value-bias section); bias_figures: name
    the <task>_bias.png figures there."""
    notes = notes or {}
    lines = ["# Results", ""]
    if source:
        lines += ["Runs: `%s`." % source, ""]
    lines += [
        "Cell: the maximum over evaluation points of the mean over seeds, +- the std over seeds "
        "(population std) at that point, as the paper's Table 1; (at S) is the step of the maximum. "
        "Only evaluation points present in every seed of a cell count. %s = no runs or no common "
        "evaluation point." % MISSING,
        "",
        "## Maximum average return (the paper's Table 1)",
        "",
    ]
    header = "| task | " + " | ".join(preset_title(p) for p in presets) + " |"
    rule = "|---" * (len(presets) + 1) + "|"
    lines += [header, rule]
    for task in tasks:
        cells = []
        for preset in presets:
            s = summaries.get((task, preset))
            if s is None or s["best_mean"] is None:
                cells.append(MISSING)
            else:
                cells.append("%s (at %d)" % (fmt_pm(s["best_mean"], s["best_std"]), s["best_step"]))
        lines.append("| %s | %s |" % (task_title(task), " | ".join(cells)))
    lines += ["", "## Final average return", "",
              "Cell: mean +- std over seeds at the last evaluation step common to all seeds; "
              "n = seeds, step = that last step.", "", header, rule]
    for task in tasks:
        cells = []
        for preset in presets:
            s = summaries.get((task, preset))
            if s is None or s["final_mean"] is None:
                cells.append(MISSING if s is None else "%s (n=%d)" % (MISSING, s["n_seeds"]))
            else:
                cells.append("%s (n=%d, step %d)" % (fmt_pm(s["final_mean"], s["final_std"]), s["n_seeds"],
                                                     s["final_step"]))
        lines.append("| %s | %s |" % (task_title(task), " | ".join(cells)))

    lines += ["", "## Against the published numbers", "",
              "Paper Table 1: the OPAC paper, maximum average return over 5 seeds after the paper's "
              "budget (below). TD3 paper curve: the TD3 paper's published curves (Gym -v1 tasks, "
              "10 seeds, evaluated every %d steps up to 1M), mean +- std over its seeds at its last "
              "evaluation at or before our last step (the step used is given), and the maximum of its "
              "mean curve up to there (the Table 1 statistic for a run as long as ours)."
              % TD3_EVAL_INTERVAL, ""]
    if walls is not None:
        lines += ["Wall time: each run's wall clock at its last evaluation (eval.csv's wall_s, "
                  "summed over the sessions of a resumed run), the mean over seeds with the "
                  "shortest and longest. " + WALL_RULE, ""]
    for task in tasks:
        budget = PAPER_BUDGET.get(task)
        lines += ["### %s" % task_title(task), ""]
        if budget:
            lines += ["Paper budget: %s steps." % format(budget, ","), ""]
        cols = ["preset", "ours: max of mean", "ours: final", "seeds", "last step", "paper Table 1"]
        if td3 is not None:
            cols += ["TD3 paper curve at our last step", "TD3 paper curve: max of mean up to there"]
        if walls is not None:
            cols += ["wall time per run"]
        lines += ["| " + " | ".join(cols) + " |", "|---" * len(cols) + "|"]
        curve = td3.get(task) if td3 is not None else None
        for preset in presets:
            s = summaries.get((task, preset))
            paper = PAPER_TABLE1.get(task, {}).get(preset)
            row = [preset_title(preset)]
            if s is None or s["final_mean"] is None:
                row += [MISSING, MISSING, str(s["n_seeds"]) if s else "0", MISSING]
            else:
                row += ["%s (at %d)" % (fmt_pm(s["best_mean"], s["best_std"]), s["best_step"]),
                        fmt_pm(s["final_mean"], s["final_std"]), str(s["n_seeds"]), str(s["final_step"])]
            row.append(fmt_pm(*paper) if paper else MISSING)
            if td3 is not None:
                if curve is None:
                    row += ["no TD3 curve for this task", MISSING]
                elif s is None or s["final_step"] is None:
                    row += [MISSING, MISSING]
                else:
                    v = td3_value_at(curve[0], curve[1], s["final_step"])
                    if v is None:
                        row += [MISSING, MISSING]
                    else:
                        where = "step %d" % v["step"]
                        if v["beyond_end"]:
                            where += ", the curve's last point (it ends before step %d)" % v["requested_step"]
                        elif not v["exact"]:
                            where += ", last curve point <= %d" % v["requested_step"]
                        row += ["%s at %s" % (fmt_pm(v["mean"], v["std"]), where),
                                "%.2f (at %d)" % (v["max_mean"], v["max_mean_step"])]
            if walls is not None:
                row.append(fmt_walls(walls.get((task, preset), {})))
            lines.append("| " + " | ".join(row) + " |")
        lines.append("")

    note_lines = []
    for task in tasks:
        for preset in presets:
            s = summaries.get((task, preset))
            cell = "%s/%s" % (task, preset)
            if s is None:
                note_lines.append("- %s: no runs" % cell)
                continue
            if s["truncated"]:
                note_lines.append("- %s: %s" % (cell, truncation_note(s)))
            for n in notes.get((task, preset), []):
                note_lines.append("- %s: %s" % (cell, n))
    if values:
        lines += value_bias_markdown(values, tasks, presets, bias_figures)
    lines += ["## Notes", ""] + (note_lines or ["- none"])
    return "\n".join(lines) + "\n"


def truncation_note(s):
    """What summarize's (or summarize_values') truncation of a cell did, for
    a cell whose seeds differ in their steps."""
    ends = ", ".join("seed %d: %s" % (seed, "no evaluations" if last is None else "step %d" % last)
                     for seed, last in sorted(s["seed_last_steps"].items()))
    if s["final_step"] is None:
        return "the seeds have no evaluation step in common (%s)" % ends
    return ("seeds of different lengths (%s): truncated to the %d evaluation steps common to all seeds, "
            "up to step %d" % (ends, len(s["steps"]), s["final_step"]))


def value_bias_markdown(values, tasks, presets, bias_figures=False):
    """The "Value bias" section's lines: per task with values, a table of
    its presets' summarize_values(). values = {(task, preset):
    (summarize_values(...), [note])}; bias_figures: the <task>_bias.png
    figures are written (and named)."""
    lines = ["## Value bias", "",
             "From each run's values.csv: at every evaluation, the critics' mean estimate at states of "
             "value-rollout episodes (the preset's target rule over the critics) and the mean discounted "
             "(soft) return collected from those states; bias = estimate - return (> 0: overestimation). "
             "Cell: mean +- std over seeds (population std) at the last evaluation step common to all "
             "seeds (step); last %d: each seed's mean bias over the last %d common evaluations, mean +- std "
             "over seeds. Evaluations where a seed's bias is nan (no state qualified) are left out of that "
             "seed." % (BIAS_WINDOW, BIAS_WINDOW), ""]
    for task in tasks:
        cells = [(p, values[(task, p)]) for p in presets if (task, p) in values]
        if not cells:
            continue
        lines += ["### %s" % task_title(task), ""]
        if bias_figures and any(v["final_step"] is not None for _, (v, _) in cells):
            lines += ["Figure: `%s_bias.png` (the bias over training, and below it the estimate, solid, "
                      "and the return, dashed)." % task, ""]
        cols = ["preset", "seeds", "step", "bias", "estimate", "return", "bias, last %d" % BIAS_WINDOW]
        lines += ["| " + " | ".join(cols) + " |", "|---" * len(cols) + "|"]
        cell_notes = []
        for preset, (v, notes) in cells:
            row = [preset_title(preset), str(v["n_seeds"])]
            if v["final_step"] is None:
                row += [MISSING] * 5
            else:
                recent = fmt_pm(v["recent_mean"], v["recent_std"])
                if v["recent_n"] < BIAS_WINDOW:
                    recent += " (last %d)" % v["recent_n"]
                row += [str(v["final_step"])] + [fmt_pm(v[n]["final_mean"], v[n]["final_std"])
                                                 for n in ("bias", "estimate", "return")] + [recent]
            lines.append("| " + " | ".join(row) + " |")
            if v["truncated"]:
                cell_notes.append("- %s: %s" % (preset, truncation_note(v)))
            cell_notes += ["- %s: %s" % (preset, n) for n in notes]
        lines += [""] + (cell_notes + [""] if cell_notes else [])
    return lines


def compare_precisions(fp32, bf16):
    """How a bf16 cell's across-seed mean compares with the spread of the
    fp32 seeds of the same task and preset. fp32, bf16 = summarize(...).
    At every evaluation step common to both (and so to every seed of both),
    the fp32 seeds' range [min, max] and whether the bf16 mean lies in it.

    Returns a dict: steps (the common steps), low, high (the fp32 range at
    each), inside (bool array), n_inside, n_steps, within (True when the
    bf16 mean is inside at every common step; None without a common step or
    with fewer than two fp32 seeds, when there is no spread)."""
    common = sorted(set(int(x) for x in fp32["steps"]) & set(int(x) for x in bf16["steps"]))
    result = {"steps": np.array(common, dtype=np.int64), "low": np.zeros(0), "high": np.zeros(0),
              "inside": np.zeros(0, dtype=bool), "n_inside": 0, "n_steps": len(common), "within": None}
    if not common or fp32["n_seeds"] < 2:
        return result
    at32 = {int(x): i for i, x in enumerate(fp32["steps"])}
    at16 = {int(x): i for i, x in enumerate(bf16["steps"])}
    columns = [at32[x] for x in common]
    low = fp32["values"][:, columns].min(axis=0)
    high = fp32["values"][:, columns].max(axis=0)
    mean16 = np.array([bf16["mean"][at16[x]] for x in common])
    inside = (mean16 >= low) & (mean16 <= high)
    result.update({"low": low, "high": high, "inside": inside, "n_inside": int(inside.sum()),
                   "within": bool(inside.all())})
    return result


def precision_markdown(pairs, tasks, presets, walls, figures=False):
    """The precision comparison's lines: per task and preset with runs in
    both precisions, the Table 1 statistic, the final return, the wall time
    per run, and where the bf16 mean lies against the fp32 seeds' range.
    pairs = {(task, preset): (summary fp32, summary bf16, compare_precisions())},
    walls = {(task, preset, precision): {seed: seconds}}."""
    lines = ["# fp32 and bf16", "",
             "Each row: one precision's runs of a task and preset. Table 1: the maximum over evaluation "
             "points of the across-seed mean, +- the across-seed std there; final: the same at the last "
             "common step. Inside: at how many of the evaluation steps common to both precisions the bf16 "
             "across-seed mean lies within the fp32 seeds' range (min to max); bf16 stays within the fp32 "
             "spread when it does at every one.", ""]
    cols = ["task", "preset", "precision", "seeds", "last step", "Table 1", "final", "wall time per run",
            "bf16 mean inside the fp32 range"]
    lines += ["| " + " | ".join(cols) + " |", "|---" * len(cols) + "|"]
    verdicts = []
    for task in tasks:
        for preset in presets:
            if (task, preset) not in pairs:
                continue
            s32, s16, c = pairs[(task, preset)]
            for name, s in (("fp32", s32), ("bf16", s16)):
                best = MISSING if s["best_mean"] is None else "%s (at %d)" % (
                    fmt_pm(s["best_mean"], s["best_std"]), s["best_step"])
                final = MISSING if s["final_mean"] is None else fmt_pm(s["final_mean"], s["final_std"])
                inside = MISSING
                if name == "bf16" and c["n_steps"]:
                    inside = ("%d of %d steps" % (c["n_inside"], c["n_steps"])) if c["within"] is not None else (
                        "no spread (one fp32 seed)")
                row = [task_title(task), preset_title(preset), name, str(s["n_seeds"]),
                       str(s["final_step"]) if s["final_step"] is not None else MISSING, best, final,
                       fmt_walls(walls.get((task, preset, name), {})), inside]
                lines.append("| " + " | ".join(row) + " |")
            if c["within"] is not None:
                verdicts.append("- %s, %s: bf16 %s the fp32 seeds' spread (%d of %d common steps)." % (
                    task_title(task), preset, "stays within" if c["within"] else "leaves", c["n_inside"],
                    c["n_steps"]))
    lines += [""] + verdicts + ([""] if verdicts else [])
    if figures:
        lines += ["Figures: `<task>_precision.png` (fp32 solid, bf16 dashed and blue, each with a band of one "
                  "std; the fp32 seeds' range dotted).", ""]
    return lines


def read_learner_settings(run_dir):
    """{key: value text} of the learner section of a run's config.yaml (the
    "learner:" block opac_train writes, keys indented by two spaces); {}
    without the file or the section."""
    settings = {}
    try:
        with open(os.path.join(run_dir, "config.yaml")) as f:
            lines = f.read().splitlines()
    except OSError:
        return settings
    inside = False
    for line in lines:
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        if not line.startswith(" "):
            inside = line.strip() == "learner:"
            continue
        if inside and ":" in line:
            key, _, value = line.strip().partition(":")
            settings[key.strip()] = value.strip()
    # One word names a precision variant now (precision: bf16_fp32_edges);
    # runs before wrote bf16 and the layers kept in fp32 as fields: read
    # both as the latter, which the comparisons below are written for.
    variant = settings.get("precision", "")
    if variant.startswith("bf16_fp32_"):
        first = variant in ("bf16_fp32_edges", "bf16_fp32_first_layer")
        output = variant in ("bf16_fp32_edges", "bf16_fp32_critic_output")
        settings["precision"] = "bf16"
        settings["bf16_fp32_first_layer"] = "true" if first else "false"
        settings["bf16_fp32_critic_output"] = "true" if output else "false"
    return settings


# Learner settings that differ between runs of one variant and say nothing of it.
PER_RUN_SETTINGS = ("seed", "threads")


def setting_changes(default, variant):
    """["key=value"] of the variant's learner settings that differ from the
    default's, in key order, leaving out PER_RUN_SETTINGS. Only keys that
    both configs have are compared: a key that one lacks was added by a later
    version of opac_train (which writes every setting), not set by a run."""
    return ["%s=%s" % (key, variant[key]) for key in sorted(set(default) & set(variant))
            if key not in PER_RUN_SETTINGS and default[key] != variant[key]]


def bias_shares(values, window=BIAS_WINDOW):
    """Each seed's mean bias over the last `window` common evaluations divided
    by its mean return there, as summarize_values' seeds; [] without a common
    step. values = summarize_values(...)."""
    if values["final_step"] is None:
        return []
    bias = values["bias"]["values"][:, -window:].mean(axis=1)
    ret = values["return"]["values"][:, -window:].mean(axis=1)
    return [float(b / r) if r != 0 else float("nan") for b, r in zip(bias, ret)]


def seed_finals(curves):
    """"seed: final return" of each seed with evaluations, in seed order."""
    return ", ".join("%d: %.0f" % (seed, means[-1]) for seed, (steps, means) in sorted(curves.items()) if len(steps))


def ablation_markdown(groups, tasks, presets, figures=False, notes=None):
    """The ablation comparison's lines. groups = {(task, preset): [variant]},
    the default first, variant = dict(name, changes, curves, summary,
    values (summarize_values() or None), walls); notes = {(task, preset):
    [line]}, listed under that table (e.g. the unfinished seeds)."""
    lines = ["# Ablations", "",
             "Each table: one task and preset; the paper's default (the main results' runs of the seeds the "
             "ablations ran) and each variant (opac_train --set). Changed: the learner settings in which the "
             "variant's config.yaml differs from its baseline's (of the settings both list). The baseline is the "
             "default, except where a variant's runs changed a preset as it was on an earlier day: then it is the "
             "variant that holds that day's setting (its settings differ from this one's only in what the runs "
             "set with --set), named in brackets. Table 1: the maximum over evaluation points "
             "of the across-seed mean, +- the across-seed std there; final: the same at the last common step. "
             "Bias, last %d: each seed's mean (estimate - return) over its last %d common evaluations, mean "
             "+- std over seeds; share: that bias over the mean return there." % (BIAS_WINDOW, BIAS_WINDOW), ""]
    cols = ["variant", "changed", "seeds", "final per seed", "Table 1", "final", "bias, last %d" % BIAS_WINDOW,
            "bias / return", "wall time per run"]
    for task in tasks:
        for preset in presets:
            if (task, preset) not in groups:
                continue
            lines += ["## %s, %s" % (task_title(task), preset_title(preset)), ""]
            if figures:
                lines += ["Figure: `%s_%s_ablations.png` (return above, bias below; one colour per variant)." % (task, preset),
                          ""]
            lines += ["| " + " | ".join(cols) + " |", "|---" * len(cols) + "|"]
            for v in groups[(task, preset)]:
                s, values = v["summary"], v["values"]
                best = MISSING if s["best_mean"] is None else "%s (at %d)" % (
                    fmt_pm(s["best_mean"], s["best_std"]), s["best_step"])
                final = MISSING if s["final_mean"] is None else "%s (at %d)" % (
                    fmt_pm(s["final_mean"], s["final_std"]), s["final_step"])
                bias = share = MISSING
                if values is not None and values["final_step"] is not None:
                    bias = fmt_pm(values["recent_mean"], values["recent_std"])
                    shares = np.array(bias_shares(values))
                    share = "%+.0f%% +- %.0f%%" % (100 * shares.mean(), 100 * shares.std())
                changed = ", ".join("`%s`" % c for c in v["changes"]) or MISSING
                if v.get("baseline", "default") != "default":
                    changed += " (against %s)" % v["baseline"]
                row = [v["name"], changed,
                       ", ".join(str(x) for x in s["seeds"]), seed_finals(v["curves"]) or MISSING, best, final,
                       bias, share, fmt_walls(v["walls"])]
                lines.append("| " + " | ".join(row) + " |")
            lines.append("")
            group_notes = (notes or {}).get((task, preset), [])
            if group_notes:
                lines += ["Notes:", ""] + ["- " + note for note in group_notes] + [""]
    return lines


# ---------------------------------------------------------------------------
# Plotting
# ---------------------------------------------------------------------------
def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def drawn_cells(plt, cells, presets):
    """[(preset, summary, colour)] of the presets of `cells` ({preset:
    summarize() or summarize_values()}) with a common step, in the order of
    `presets`; colours from PRESET_COLORS, the others from matplotlib's
    cycle."""
    cycle = iter(plt.rcParams["axes.prop_cycle"].by_key()["color"])
    colors = {p: PRESET_COLORS.get(p) or next(cycle) for p in presets}
    return [(p, cells[p], colors[p]) for p in presets if p in cells and len(cells[p]["steps"])]


def save_figure(plt, fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_band(ax, s, color, label, linestyle="-"):
    """Draws summarize()'s across-seed mean curve `s` with a band of one
    std (none for one seed). Returns the last step drawn."""
    x = s["steps"]
    ax.plot(x, s["mean"], color=color, linewidth=1.6, label=label, linestyle=linestyle,
            marker="o" if len(x) < 20 else None, markersize=3)
    if s["n_seeds"] > 1:
        ax.fill_between(x, s["mean"] - s["std"], s["mean"] + s["std"], color=color, alpha=0.2, linewidth=0)
    return int(x[-1])


def curve_label(preset, n_seeds):
    return "%s (%d seed%s)" % (PRESET_LABELS.get(preset, preset), n_seeds, "" if n_seeds == 1 else "s")


def finish_axes(ax, ylabel, last):
    if last > 0:
        ax.set_xlim(0, last)
    ax.set_ylabel(ylabel)
    ax.ticklabel_format(axis="x", style="sci", scilimits=(0, 4))
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")


def plot_task(task, summaries, presets, path, td3_curve=None):
    """One task's figure: each preset's mean curve over seeds with a band of
    one std, and the TD3 paper's mean curve dashed. summaries = {preset:
    summarize(...)}. Writes a PNG to `path`."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    last = 0
    for preset, s, color in drawn_cells(plt, summaries, presets):
        last = max(last, plot_band(ax, s, color, curve_label(preset, s["n_seeds"])))
    if td3_curve is not None:
        steps, returns = td3_curve
        mean = returns.mean(axis=0)
        if last > 0:
            # only the part over our steps (up to the first point at or past
            # our last step), so that the y range fits what is shown
            n = min(len(steps), int(np.searchsorted(steps, last, side="left")) + 1)
            steps, mean = steps[:n], mean[:n]
        else:
            last = int(steps[-1])
        ax.plot(steps, mean, linestyle="--", color="black", linewidth=1.2,
                label="TD3 paper (Gym -v1, %d seeds)" % returns.shape[0])
    ax.set_title(task_title(task))
    ax.set_xlabel("time steps")
    finish_axes(ax, "average return", last)
    save_figure(plt, fig, path)


def plot_bias(task, values, presets, path):
    """One task's value-bias figure: above, each preset's mean bias
    (estimate - return) over seeds with a band of one std and a zero line;
    below, each preset's mean estimate (solid) and mean return (dashed).
    values = {preset: summarize_values(...)}. Writes a PNG to `path`."""
    plt = pyplot()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 7.0), sharex=True,
                                      gridspec_kw={"height_ratios": [3, 2]})
    last = 0
    for preset, v, color in drawn_cells(plt, values, presets):
        last = max(last, plot_band(top, v["bias"], color, curve_label(preset, v["n_seeds"])))
        bottom.plot(v["steps"], v["estimate"]["mean"], color=color, linewidth=1.4)
        bottom.plot(v["steps"], v["return"]["mean"], color=color, linewidth=1.4, linestyle="--")
    top.axhline(0.0, color="black", linewidth=0.8)
    top.set_title("%s: value bias (critic estimate - discounted return)" % task_title(task))
    finish_axes(top, "bias", last)
    # the colours are the presets' of the panel above: the key gives the line styles
    bottom.plot([], [], color="gray", linewidth=1.4, label="critic estimate (mean over seeds)")
    bottom.plot([], [], color="gray", linewidth=1.4, linestyle="--", label="discounted return (mean over seeds)")
    bottom.set_xlabel("time steps")
    finish_axes(bottom, "estimate, return", last)
    save_figure(plt, fig, path)


def plot_precision(task, preset, fp32, bf16, comparison, path):
    """One task's precision figure: the fp32 and bf16 across-seed means of
    `preset` with a band of one std, and the fp32 seeds' range dotted."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    color = PRESET_COLORS.get(preset, "tab:red")
    last = 0
    if len(fp32["steps"]):
        last = max(last, plot_band(ax, fp32, color, "fp32, " + curve_label(preset, fp32["n_seeds"])))
    if len(comparison["steps"]) and comparison["within"] is not None:
        # The range as thin dotted bounds: with two seeds it is the band itself.
        ax.plot(comparison["steps"], comparison["low"], color=color, linewidth=0.8, linestyle=":",
                label="fp32 seeds' range (min, max)")
        ax.plot(comparison["steps"], comparison["high"], color=color, linewidth=0.8, linestyle=":")
    if len(bf16["steps"]):
        last = max(last, plot_band(ax, bf16, "tab:blue", "bf16, " + curve_label(preset, bf16["n_seeds"]),
                                   linestyle="--"))
    ax.set_title("%s: fp32 and bf16" % task_title(task))
    ax.set_xlabel("time steps")
    finish_axes(ax, "average return", last)
    save_figure(plt, fig, path)


def plot_ablations(task, preset, variants, path):
    """One task's ablation figure: above, each variant's across-seed mean
    return with a band of one std; below, its mean bias (estimate - return)
    with a band, and a zero line. variants: ablation_markdown's list, the
    default first (drawn in the preset's colour)."""
    plt = pyplot()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 7.6), sharex=True)
    cycle = [c for c in plt.rcParams["axes.prop_cycle"].by_key()["color"] if c != PRESET_COLORS.get(preset)]
    colors = [PRESET_COLORS.get(preset, "tab:red")] + cycle
    last = 0
    for v, color in zip(variants, colors):
        label = "%s (%d seed%s)" % (v["name"], v["summary"]["n_seeds"], "" if v["summary"]["n_seeds"] == 1 else "s")
        if len(v["summary"]["steps"]):
            last = max(last, plot_band(top, v["summary"], color, label))
        if v["values"] is not None and len(v["values"]["steps"]):
            last = max(last, plot_band(bottom, v["values"]["bias"], color, label))
    bottom.axhline(0.0, color="black", linewidth=0.8)
    top.set_title("%s, %s: ablations" % (task_title(task), preset))
    finish_axes(top, "average return", last)
    bottom.set_xlabel("time steps")
    finish_axes(bottom, "value bias (estimate - return)", last)
    save_figure(plt, fig, path)


# ---------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------
def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    # The repository's results by default, from wherever it is run (named
    # relative to the current folder, as the reports quote them).
    p.add_argument("--runs", default=os.path.relpath(os.path.join(REPO_ROOT, "results", "runs")),
                   help="results tree <runs>/<task>/<preset>/seed<seed>/eval.csv (default results/runs)")
    p.add_argument("--out", default=os.path.relpath(os.path.join(REPO_ROOT, "results")),
                   help="folder for <task>.png, <task>_bias.png and summary.md (default results)")
    p.add_argument("--td3-curves", metavar="DIR", default=TD3_CURVES_DIR,
                   help="folder of the TD3 paper's curves, <task>.csv (default data/td3_paper_curves; "
                        "'' for none)")
    p.add_argument("--tasks", nargs="+", help="tasks to report (default: every task found)")
    p.add_argument("--presets", nargs="+", help="presets to report (default: every preset found)")
    p.add_argument("--finished-only", action="store_true", help="leave out seeds without a DONE file")
    p.add_argument("--no-plots", action="store_true", help="write summary.md only")
    p.add_argument("--compare-precision", metavar="BF16_RUNS",
                   help="a second results tree of bf16 runs (opac_train --set precision=bf16): write "
                        "precision.md and <task>_precision.png comparing them with --runs (fp32) "
                        "(default: <runs>_bf16 when it exists; '' for none)")
    p.add_argument("--compare-ablations", metavar="ABLATIONS",
                   help="a folder of ablation trees <name>/<task>/<preset>/seed<N> (opac_train --set): write "
                        "ablations.md and <task>_<preset>_ablations.png comparing each with the --runs default "
                        "(default: ablations/ beside <runs> when it exists; '' for none)")
    p.add_argument("--study", metavar="TREE", nargs="*",
                   help="results trees whose Walker2d and Hopper runs make the settings study: write study.md and "
                        "<task>_study.png (default: <runs> and every ablation tree; none given: no study)")
    p.add_argument("--launch-timings", metavar="DIR",
                   help="the timed default launches (./opac time-launch's folder, or a folder of such folders, "
                        "one per timed set): each set's outcome goes with the default's (default: default_launch/ "
                        "beside <runs> when it exists; '' for none)")
    p.add_argument("--headline-into", metavar="MARKDOWN",
                   help="also write the headline table between the results-headline markers of this file "
                        "(default: the repository's README.md when --out is the repository's results/)")
    args = p.parse_args(argv)
    parent = os.path.dirname(os.path.normpath(args.runs))
    if args.compare_precision is None:
        candidate = os.path.normpath(args.runs) + "_bf16"
        args.compare_precision = candidate if os.path.isdir(candidate) else ""
    if args.compare_ablations is None:
        candidate = os.path.join(parent, "ablations")
        args.compare_ablations = candidate if os.path.isdir(candidate) else ""
    if args.launch_timings is None:
        candidate = os.path.join(parent, "default_launch")
        args.launch_timings = candidate if os.path.isdir(candidate) else ""
    if args.study is None:
        args.study = [args.runs] + [os.path.join(args.compare_ablations, n)
                                    for n in ablation_names(args.compare_ablations)]
    if args.headline_into is None:
        default_out = os.path.join(REPO_ROOT, "results")
        args.headline_into = (os.path.join(REPO_ROOT, "README.md")
                              if os.path.abspath(args.out) == default_out else "")
    return args


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    runs = find_runs(args.runs)
    if not runs and not args.tasks:
        print("plot_results: no runs under %s (expected <task>/<preset>/seed<N>/eval.csv)" % args.runs,
              file=sys.stderr)
        return 1
    tasks = args.tasks or ordered(runs, TASK_ORDER)
    presets = args.presets or ordered({p for t in runs.values() for p in t}, PRESET_ORDER)
    summaries, notes, walls, values = {}, {}, {}, {}
    for task in tasks:
        for preset in presets:
            seed_dirs = runs.get(task, {}).get(preset)
            if not seed_dirs:
                continue
            curves, walls[(task, preset)], cell_notes = load_cell(seed_dirs, args.finished_only)
            summaries[(task, preset)] = summarize(curves)
            notes[(task, preset)] = cell_notes
            cell_values, value_notes = load_values_cell(seed_dirs, args.finished_only)
            if cell_values:
                values[(task, preset)] = (summarize_values(cell_values), value_notes)
    td3 = None
    if args.td3_curves:
        if not os.path.isdir(args.td3_curves):
            print("plot_results: --td3-curves %s is not a folder" % args.td3_curves, file=sys.stderr)
            return 1
        td3 = {task: load_td3_curves(args.td3_curves, task) for task in TASK_ORDER}
    task_thresholds = rs.thresholds(td3)
    statistics = {}
    for (task, preset) in summaries:
        stats_runs = [r for seed, d, _ in cell_seeds(runs[task][preset], args.finished_only, [])
                      for r in [rs.read_run(sys.modules[__name__], seed, d, task_thresholds.get(task))] if r]
        if stats_runs:
            statistics[(task, preset)] = rs.cell_statistics(stats_runs, rs.cell_setting(sys.modules[__name__], stats_runs))
    os.makedirs(args.out, exist_ok=True)
    text = summary_markdown(summaries, tasks, presets, td3, notes, source=args.runs, walls=walls, values=values,
                            bias_figures=not args.no_plots)
    text += "\n".join(statistics_markdown(statistics, tasks, presets, task_thresholds, td3)) + "\n"
    with open(os.path.join(args.out, "summary.md"), "w") as f:
        f.write(text)
    print(text, end="")
    if not args.no_plots:
        for task in tasks:
            cells = {p: summaries[(task, p)] for p in presets if (task, p) in summaries}
            if not any(len(s["steps"]) for s in cells.values()):
                print("plot_results: %s: no evaluation points, no plot" % task, file=sys.stderr)
                continue
            path = os.path.join(args.out, "%s.png" % task)
            plot_task(task, cells, presets, path, td3.get(task) if td3 else None)
            print("plot_results: wrote %s" % path, file=sys.stderr)
        for task in tasks:
            cells = {p: values[(task, p)][0] for p in presets if (task, p) in values}
            if not any(len(v["steps"]) for v in cells.values()):
                continue
            path = os.path.join(args.out, "%s_bias.png" % task)
            plot_bias(task, cells, presets, path)
            print("plot_results: wrote %s" % path, file=sys.stderr)
    print("plot_results: wrote %s" % os.path.join(args.out, "summary.md"), file=sys.stderr)
    rc = 0
    precision_lines = []
    trees = ablation_trees(args.compare_ablations)
    if args.compare_precision:
        rc, precision_lines = write_precision_comparison(args, runs, tasks, presets, trees)
    if args.compare_ablations:
        rc = write_ablation_comparison(args, runs, tasks, presets, trees) or rc
    study, aggregate = write_study(args, td3, task_thresholds) if args.study else ({}, {})
    timing_sets = [(path, rs.read_launch_timings(path)) for path in rs.launch_timing_sets(args.launch_timings)]

    def default_lines(where, short=False):
        """The default's lines for a Markdown file in folder `where`: the
        timed sets line by line, or (`short`, the front README) as a table
        linking those lines."""
        def link(path):
            return os.path.relpath(path, os.path.abspath(where))
        study_lines = rs.study_summary_lines(study, aggregate, task_thresholds, task_title,
                                             link(os.path.join(args.out, "study.md"))) if study else []
        rest = ["  " + line if line.startswith("- ") else "- " + line
                for line in study_lines + (precision_lines if study else [])]
        if short:
            details = ("results/README.md", link(os.path.join(args.out, "README.md")) + "#the-default-setting")
            table = rs.launch_sets_table(sys.modules[__name__], [(link(path), timings) for path, timings in timing_sets],
                                         details)
            return table + ([""] if table and rest else []) + rest
        launch_lines = [line for path, timings in timing_sets
                        for line in rs.launch_timing_lines(timings, link(path))]
        across = rs.launch_sets_line([(link(path), timings) for path, timings in timing_sets])
        launch_lines += [across] if across else []
        # A list: the time to a walking walker first, then what chose the default.
        return ["- " + line for line in launch_lines] + rest

    headline = headline_markdown(statistics, tasks, presets, task_thresholds, args.runs)
    write_results_index(args, headline, tasks, default_lines(args.out))
    if args.headline_into:
        rc = write_between_markers(args.headline_into, HEADLINE_BEGIN, HEADLINE_END, headline) or rc
        lines = default_lines(os.path.dirname(os.path.abspath(args.headline_into)), short=True)
        if lines:
            rc = write_between_markers(args.headline_into, DEFAULT_BEGIN, DEFAULT_END, lines) or rc
    return rc


def statistics_markdown(statistics, tasks, presets, task_thresholds, td3):
    """The summary's statistics section: the IQM table and the thresholds."""
    return ["", "## Statistics that carry: IQM, bootstrap intervals, time to threshold", "",
            "Score of a run: its mean evaluation return over its last 50,000 steps. IQM: the interquartile "
            "mean of the scores of a cell's runs; [95%% CI]: a stratified bootstrap interval over %d resamples "
            "with a fixed seed (scripts/rl_statistics.py). Time to threshold: the first evaluation at or above "
            "the task's threshold; the median over runs counts a run that never reached it as the latest, and is "
            "— when half the runs or more never did. Wall times are the runs' own (one learner thread, two "
            "runs at a time on a 2-core machine). %s" % (rs.st.BOOTSTRAP_RESAMPLES, WALL_RULE), ""] + \
        rs.statistics_table(statistics, tasks, presets, task_thresholds, task_title) + \
        ["", "### Thresholds", "",
         "One rule for every task: the TD3 paper's mean curve (data/td3_paper_curves) at %d steps, our budget, "
         "rounded down to a multiple of %d: a level a good run of any of the algorithms reaches within our "
         "budget, and for Walker2d the 3000 of a walker that walks." % (rs.THRESHOLD_STEP, rs.THRESHOLD_UNIT), ""] + \
        rs.threshold_lines(task_thresholds, td3, ordered(set(tasks) | set(task_thresholds), TASK_ORDER), task_title)


HEADLINE_BEGIN, HEADLINE_END = "<!-- results-headline:begin -->", "<!-- results-headline:end -->"
# The settings study's outcome (rs.study_summary_lines) in the front README.
DEFAULT_BEGIN, DEFAULT_END = "<!-- results-default:begin -->", "<!-- results-default:end -->"


def headline_markdown(statistics, tasks, presets, task_thresholds, source):
    """The headline table (results/README.md and the front README): per
    task and preset, the IQM of the scores with its interval and the median
    wall time to the threshold."""
    return ["Generated by `./opac plot` from the runs under `%s` (each run: 300,000 steps or as noted in "
            "results/summary.md). %s" % (source, WALL_RULE), ""] + \
        rs.statistics_table(statistics, tasks, presets, task_thresholds, task_title)


def write_study(args, td3, task_thresholds):
    """study.md and <task>_study.png of the settings study. Returns the
    study (rs.collect_study) and its aggregate (rs.study_aggregate), both {}
    without finished runs."""
    me = sys.modules[__name__]
    study = rs.collect_study(me, args.study, task_thresholds)
    if not study:
        print("plot_results: no finished study runs under %s" % ", ".join(args.study), file=sys.stderr)
        return {}, {}
    aggregate = rs.study_aggregate(me, study, td3 or {})
    figures = []
    if not args.no_plots:
        for task in rs.STUDY_TASKS:
            if any(k[0] == task for k in study):
                name = "%s_study.png" % task
                rs.plot_study(me, task, study, os.path.join(args.out, name), task_title)
                figures.append(name)
    lines = rs.study_markdown(study, aggregate, task_thresholds, task_title, figures)
    lines.insert(2, "Runs: %s." % ", ".join("`%s`" % t for t in args.study))
    lines.insert(3, "")
    write_text(os.path.join(args.out, "study.md"), "\n".join(lines) + "\n")
    return study, aggregate


def write_text(path, text):
    with open(path, "w") as f:
        f.write(text)
    print("plot_results: wrote %s" % path, file=sys.stderr)


# opac_train options a run folder's log names that say nothing of its
# settings (its place, its length, the binary's path), left out of the runs
# index; each run's full command is the second line of its log.txt.
PLACE_OPTIONS = {"--task", "--preset", "--seed", "--steps", "--output"}


def run_command(run_dir):
    """The opac_train command line its log.txt records first, or None."""
    try:
        with open(os.path.join(run_dir, "log.txt")) as f:
            for line in f:
                if line.startswith("=== ") and " --task " in line:
                    return line[4:].split()
    except OSError:
        pass
    return None


def settings_options(command):
    """The options of an opac_train command beyond its place and length."""
    out, words = [], command[1:]
    i = 0
    while i < len(words):
        w = words[i]
        takes_value = i + 1 < len(words) and not words[i + 1].startswith("--")
        if w in PLACE_OPTIONS:
            i += 2 if takes_value else 1
            continue
        out.append(w + (" " + words[i + 1] if takes_value else ""))
        i += 2 if takes_value else 1
    return " ".join(out)


def run_trees(args):
    """The results trees ./opac plot read: --runs, the bf16 tree, each ablation."""
    trees = [args.runs]
    if args.compare_precision:
        trees.append(args.compare_precision)
    trees += [os.path.join(args.compare_ablations, n) for n in ablation_names(args.compare_ablations)]
    for t in args.study or []:
        if t not in trees:
            trees.append(t)
    return trees


def runs_index_lines(args):
    """One row per (tree, task, preset) cell: its seeds, how many are done,
    the last evaluated step of its runs, and the opac_train options they ran
    with."""
    lines = ["| folder | seeds | done | steps | opac_train options |", "|---|---|---|---|---|"]
    for tree in run_trees(args):
        found = find_runs(tree)
        for task in ordered(found, TASK_ORDER):
            for preset in ordered(found[task], PRESET_ORDER):
                seed_dirs = found[task][preset]
                done = sum(os.path.exists(os.path.join(d, "DONE")) for d in seed_dirs.values())
                steps, options = set(), []
                for seed in sorted(seed_dirs):
                    path = os.path.join(seed_dirs[seed], "eval.csv")
                    evaluated = read_eval_csv(path)[0] if os.path.exists(path) else []
                    if evaluated:
                        steps.add(evaluated[-1])
                    command = run_command(seed_dirs[seed])
                    if not command:
                        continue
                    o = settings_options(command)
                    if o not in options:
                        options.append(o)
                folder = os.path.relpath(os.path.join(tree, task, preset), args.out)
                lines.append("| `%s` | %s | %d | %s | %s |" % (
                    folder, ", ".join(str(x) for x in sorted(seed_dirs)), done,
                    ", ".join("{:,}".format(x) for x in sorted(steps)) or "—",
                    "; ".join("`%s`" % o if o else "(none)" for o in options) or "—"))
    return lines


def figure_description(name, tasks):
    """What a figure of results/ shows, and from which runs, by its name."""
    stem = name[:-len(".png")]
    task = next((t for t in sorted(TASK_ORDER, key=len, reverse=True) if stem == t or stem.startswith(t + "_")), None)
    rest = stem[len(task) + 1:] if task else stem
    if task and not rest:
        return "return against steps, mean and one standard deviation over seeds, per preset (runs/%s/)" % task
    if task and rest == "bias":
        return "the critics' value bias against steps, per preset (runs/%s/)" % task
    if task and rest == "precision":
        return "bf16 against fp32 (runs_bf16/%s/ and runs/%s/)" % (task, task)
    if task and rest == "study":
        return "the settings study: return against steps and against wall time (study.md's runs)"
    if task and rest.endswith("_ablations"):
        preset = rest[:-len("_ablations")]
        return "each ablation of %s against its default (ablations/*/%s/%s/)" % (preset, task, preset)
    if task and rest == "rviz":
        return "a frame of a recorded bag in rviz, made with `./opac snapshot BAG PNG`, not by `./opac plot`"
    return "a figure this script does not make"


def write_results_index(args, headline, tasks, default=()):
    """<out>/README.md: the headline table, the settings study's outcome
    (`default`, when there is one), every report and figure there, and the
    runs behind them."""
    reports = [("summary.md", "the paper's Table 1 statistic, final returns, the published numbers, the value "
                "bias, and the statistics that carry (IQM, intervals, time to threshold) with the thresholds"),
               ("study.md", "the settings study: opac_mean's network and optimizer, and the default it decides"),
               ("ablations.md", "the ablations: one change to a preset at a time"),
               ("precision.md", "bf16 against fp32, and the bf16 rule"),
               ("bf16_rounding.txt", "which of bf16's roundings bends the update most, measured on checkpoints by "
                "`opac_bf16_rounding` (written by that tool, not by `./opac plot`)")]
    lines = ["# Results", "",
             "Every table of this folder, and every figure but the rviz snapshots, is written by `./opac plot` "
             "from the committed runs; a test (test/test_plot_results.py) fails when a committed table differs "
             "from what the script makes of them. The runs are opac_train's run folders: "
             "`runs/<task>/<preset>/seed<N>/` at each preset's settings of the day they ran (the tables' setting "
             "column names the network and optimizer; Walker2d's and Hopper's `opac_mean` are at the default, the "
             "settings study's choice), `ablations/<name>/...` with one change each (the change is in each run's "
             "config.yaml; `sac_paper_network` holds the runs of a preset's earlier SAC-paper setting), "
             "`runs_bf16/` in bf16; [the runs](#runs) lists them all.", "", "## Headline", ""] + headline + \
        (["", "## The default setting", ""] + list(default) if default else []) + ["", "## Reports", ""]
    for name, what in reports:
        if os.path.exists(os.path.join(args.out, name)):
            lines.append("- [%s](%s): %s." % (name, name, what))
    figures = sorted(f for f in os.listdir(args.out) if f.endswith(".png"))
    if figures:
        lines += ["", "## Figures", ""]
        lines += ["- [%s](%s): %s." % (f, f, figure_description(f, tasks)) for f in figures]
    lines += ["", "## Runs", "",
              "Every run folder behind the tables and figures, by cell. Steps: the last evaluation of each run "
              "(eval.csv). Options: read from each run's log.txt, whose second line is the whole opac_train "
              "command, without the run's place (task, preset, seed, output) and length; they change the preset "
              "as it was when the run was made, and each run's config.yaml holds every setting it ran with. A "
              "run resumed after a stop appends to its log and keeps its first command.", ""] + runs_index_lines(args)
    write_text(os.path.join(args.out, "README.md"), "\n".join(lines) + "\n")


def write_between_markers(path, begin_marker, end_marker, lines):
    """Replaces what stands between the two markers of `path` with `lines`."""
    try:
        with open(path) as f:
            text = f.read()
    except OSError as e:
        print("plot_results: %s: %s" % (path, e.strerror), file=sys.stderr)
        return 1
    begin, end = text.find(begin_marker), text.find(end_marker)
    if begin < 0 or end < begin:
        print("plot_results: %s has no %s ... %s markers; not written there" % (path, begin_marker, end_marker),
              file=sys.stderr)
        return 0
    new = text[:begin + len(begin_marker)] + "\n" + "\n".join(lines) + "\n" + text[end:]
    if new != text:
        write_text(path, new)
    return 0


def fp32_counterpart(trees, runs32, task, preset, dirs16):
    """The fp32 runs a cell of bf16 runs is compared with: of --runs' cell
    and the cells of the same task and preset in `trees` (ablation_trees; in
    that order), the first whose learner settings are the bf16 runs' but for
    the precision, so that a preset whose settings changed since the bf16 runs is
    compared at the setting they ran with; --runs' cell when none is."""
    bf16 = read_learner_settings(dirs16[min(dirs16)])
    candidates = [runs32.get(task, {}).get(preset)]
    candidates += [trees[name].get(task, {}).get(preset) for name in sorted(trees)]
    candidates = [c for c in candidates if c]
    for dirs in candidates:
        if [c for c in setting_changes(read_learner_settings(dirs[min(dirs)]), bf16)
                if c.partition("=")[0] != "precision"] == []:
            return dirs
    return candidates[0] if candidates else None


def write_precision_comparison(args, runs32, tasks, presets, trees):
    """precision.md and the <task>_precision.png figures for the cells with
    runs in both trees (args.compare_precision, bf16, and fp32 runs of the
    same setting: fp32_counterpart among `trees`, ablation_trees), with the
    bf16 rule's outcome per cell.
    Returns (rc, lines): lines, for the README's default, say the rule's
    outcome for the study's preset on its task ([] without those runs)."""
    runs16 = find_runs(args.compare_precision)
    if not runs16:
        print("plot_results: no runs under %s" % args.compare_precision, file=sys.stderr)
        return 1, []
    me = sys.modules[__name__]
    pairs, walls, rules = {}, {}, {}
    for task in (args.tasks or ordered(set(tasks) | set(runs16), TASK_ORDER)):
        for preset in presets:
            dirs16 = runs16.get(task, {}).get(preset)
            dirs32 = fp32_counterpart(trees, runs32, task, preset, dirs16) if dirs16 else None
            if not dirs32 or not dirs16:
                continue
            # The fp32 seeds are those of the bf16 runs: the same seeds in each precision.
            dirs32 = {seed: d for seed, d in dirs32.items() if seed in dirs16}
            if not dirs32:
                continue
            curves32, walls[(task, preset, "fp32")], _ = load_cell(dirs32, args.finished_only)
            curves16, walls[(task, preset, "bf16")], _ = load_cell(dirs16, args.finished_only)
            s32, s16 = summarize(curves32), summarize(curves16)
            pairs[(task, preset)] = (s32, s16, compare_precisions(s32, s16))
            rule = precision_rule_of(dirs32, dirs16)
            if rule:
                rules[(task, preset, "")] = (rule, rs.cell_setting(me, rule["runs16"]))
    rules.update(bf16_variant_rules(trees, runs32))
    if not pairs:
        print("plot_results: no task and preset with runs in both %s and %s" % (args.runs, args.compare_precision),
              file=sys.stderr)
        return 1, []
    pair_tasks = ordered({t for t, _ in pairs}, TASK_ORDER)
    order = sorted(rules, key=lambda k: (TASK_ORDER.index(k[0]) if k[0] in TASK_ORDER else len(TASK_ORDER), k[1], k[2]))
    rule_lines = [rs.precision_rule_line(rules[k][0], k[0], k[1], rules[k][1], task_title, k[2]) for k in order]
    text = "\n".join(precision_markdown(pairs, pair_tasks, presets, walls, figures=not args.no_plots) +
                     precision_rule_markdown(rule_lines))
    path = os.path.join(args.out, "precision.md")
    with open(path, "w") as f:
        f.write(text)
    print(text, end="")
    if not args.no_plots:
        for (task, preset), (s32, s16, c) in sorted(pairs.items()):
            figure = os.path.join(args.out, "%s_precision.png" % task)
            plot_precision(task, preset, s32, s16, c, figure)
            print("plot_results: wrote %s" % figure, file=sys.stderr)
    print("plot_results: wrote %s" % path, file=sys.stderr)
    deciding = [k for k in order if k[:2] == (rs.BF16_TASK, rs.STUDY_PRESET)]
    if not deciding:
        return 0, []
    lines = ["bf16 at that setting, by the rule fixed before its runs (%s of fp32's IQM and overlapping "
             "intervals):" % "{:.0%}".format(rs.BF16_SHARE)]
    lines += ["- " + rs.precision_rule_line(rules[k][0], k[0], k[1], rules[k][1], task_title, k[2]) for k in deciding]
    verdict = rs.bf16_default([(k[2], rules[k][0]) for k in deciding])
    return 0, lines + ([verdict] if verdict else [])


def bf16_variant_rules(trees, runs32):
    """{(task, preset, variant): (rule, setting)} of the ablation trees
    (`trees`, ablation_trees) of bf16 runs whose settings differ from --runs'
    only in the precision and in products kept in fp32 (bf16_fp32_* fields;
    `variant` names them): the bf16 rule applies to them as to runs_bf16's."""
    me = sys.modules[__name__]
    found = {}
    for name in sorted(trees):
        for task, cells in trees[name].items():
            for preset, dirs16 in cells.items():
                settings16 = read_learner_settings(dirs16[min(dirs16)])
                dirs32 = runs32.get(task, {}).get(preset)
                if settings16.get("precision") != "bf16" or not dirs32:
                    continue
                other = [c for c in setting_changes(read_learner_settings(dirs32[min(dirs32)]), settings16)
                         if c.partition("=")[0] != "precision" and not c.startswith("bf16_fp32_")]
                kept = [k[len("bf16_fp32_"):].replace("_", " ") for k in sorted(settings16)
                        if k.startswith("bf16_fp32_") and settings16[k] == "true"]
                if other or not kept:
                    continue
                rule = precision_rule_of(dirs32, dirs16)
                if rule:
                    variant = "%s in fp32, %s" % (" and ".join(kept), name)
                    found[(task, preset, variant)] = (rule, rs.cell_setting(me, rule["runs16"]))
    return found


def precision_rule_of(dirs32, dirs16):
    """rs.precision_rule of the seeds that have a full run (rs.full_run) in
    both precisions, with the bf16 RunStats as "runs16"; None when no seed
    has."""
    me = sys.modules[__name__]
    pairs = []
    for seed in sorted(set(dirs32) & set(dirs16)):
        r32, r16 = (rs.read_run(me, seed, d[seed], None) for d in (dirs32, dirs16))
        if rs.full_run(r32) and rs.full_run(r16):
            pairs.append((r32, r16))
    if not pairs:
        return None
    rule = rs.precision_rule([a for a, _ in pairs], [b for _, b in pairs])
    rule["runs16"] = [b for _, b in pairs]
    return rule


def precision_rule_markdown(rule_lines):
    """precision.md's section on the rule: what it asks, and each cell's outcome."""
    if not rule_lines:
        return []
    return ["## The bf16 rule", "",
            "Fixed before the bf16 runs: bf16 becomes the default on CPUs that have it only if, over the five "
            "study seeds (%s) of %s at `%s`'s chosen setting, its IQM (of the scores: the mean return of the "
            "last 50,000 steps) is at least %s of fp32's and the two 95%% intervals overlap. Only finished "
            "%s-step runs of seeds in both precisions count." % (
                ", ".join(str(s) for s in rs.STUDY_SEEDS), task_title(rs.BF16_TASK), rs.STUDY_PRESET,
                "{:.0%}".format(rs.BF16_SHARE), "{:,}".format(rs.THRESHOLD_STEP)), ""] + \
        ["- " + line for line in rule_lines] + [""]


def finished_cells(cells):
    """cells = {variant: {seed: run_dir}} without the seeds that have no DONE
    file, and without the variants left with no seed. Returns (cells,
    notes), a note per seed left out."""
    kept, notes = {}, []
    for name in sorted(cells):
        seed_notes = []
        chosen = cell_seeds(cells[name], True, seed_notes)
        notes += ["%s: %s" % (name, note) for note in seed_notes]
        if chosen:
            kept[name] = {seed: run_dir for seed, run_dir, _ in chosen}
    return kept, notes


def set_keys(run_dir):
    """The learner fields a run's opac_train command set (--set KEY=VALUE)."""
    command = run_command(run_dir) or []
    return {command[i + 1].partition("=")[0] for i, w in enumerate(command[:-1]) if w == "--set"}


def changes_against(baseline, settings, changed_keys):
    """setting_changes(baseline, settings), and each field the runs set
    (changed_keys) that the baseline's config.yaml lacks: it was made before
    the field existed, so with the one value there was, which the runs
    changed (precision=bf16 against runs made before bf16)."""
    changes = setting_changes(baseline, settings)
    added = ["%s=%s" % (k, settings[k]) for k in changed_keys if k in settings and k not in baseline
             and k not in PER_RUN_SETTINGS]
    return sorted(changes + added)


def baseline_of(name, settings, changed_keys):
    """The variant of a group that `name` is compared with: the first other
    one ("default" first) whose learner settings differ from `name`'s only
    in fields that `name`'s runs set, and in at least one (changes_against);
    "default" when none does. settings = {variant: its read_learner_settings}."""
    for other in ["default"] + sorted(n for n in settings if n != "default"):
        if other == name or not settings.get(other):
            continue
        differ = {c.partition("=")[0] for c in changes_against(settings[other], settings[name], changed_keys)}
        if differ and differ <= changed_keys:
            return other
    return "default"


def load_variant(name, seed_dirs, baseline_settings, finished_only, baseline="default", changed_keys=()):
    """One row of the ablation comparison: ablation_markdown's dict for the
    runs `seed_dirs` ({seed: run_dir}) of the variant `name`, with its
    changes against `baseline`'s settings (changes_against, with the fields
    its runs set)."""
    curves, walls, cell_notes = load_cell(seed_dirs, finished_only)
    cell_values, value_notes = load_values_cell(seed_dirs, finished_only)
    settings = read_learner_settings(seed_dirs[min(seed_dirs)])
    return {"name": name, "baseline": baseline,
            "changes": changes_against(baseline_settings, settings, changed_keys) if baseline_settings else [],
            "curves": curves, "summary": summarize(curves), "walls": walls,
            "values": summarize_values(cell_values) if cell_values else None,
            "notes": ["%s: %s" % (name, note) for note in cell_notes + value_notes]}


def write_ablation_comparison(args, runs, tasks, presets, trees):
    """ablations.md and the <task>_<preset>_ablations.png figures: every ablation
    tree (`trees`, ablation_trees of args.compare_ablations) against the
    --runs default of the same task, preset and seeds."""
    root = args.compare_ablations
    if not trees:
        print("plot_results: no ablation runs under %s (expected <name>/<task>/<preset>/seed<N>)" % root,
              file=sys.stderr)
        return 1
    groups, notes = {}, {}
    all_tasks = args.tasks or ordered(set(tasks) | {t for tree in trees.values() for t in tree}, TASK_ORDER)
    all_presets = args.presets or ordered(set(presets) | {p for tree in trees.values() for t in tree.values()
                                                          for p in t}, PRESET_ORDER)
    for task in all_tasks:
        for preset in all_presets:
            cells = {name: tree[task][preset] for name, tree in trees.items() if preset in tree.get(task, {})}
            left_out = []
            if args.finished_only:
                cells, left_out = finished_cells(cells)
            if not cells:
                for note in left_out:
                    print("plot_results: ablations, %s, %s: %s" % (task, preset, note), file=sys.stderr)
                continue
            seeds = set().union(*cells.values())
            default_dirs = {seed: d for seed, d in runs.get(task, {}).get(preset, {}).items() if seed in seeds}
            default_settings = read_learner_settings(default_dirs[min(default_dirs)]) if default_dirs else {}
            group = []
            if default_dirs:
                group.append(load_variant("default", default_dirs, {}, args.finished_only))
            # Each variant against the default or, where its runs changed a
            # preset as it was on an earlier day, against the variant that
            # holds that day's setting.
            settings = {"default": default_settings}
            settings.update({name: read_learner_settings(cells[name][min(cells[name])]) for name in cells})
            for name in sorted(cells):
                keys = set_keys(cells[name][min(cells[name])])
                baseline = baseline_of(name, settings, keys)
                group.append(load_variant(name, cells[name], settings[baseline], args.finished_only, baseline, keys))
            groups[(task, preset)] = group
            notes[(task, preset)] = left_out + [note for v in group for note in v["notes"]]
    if not groups:
        print("plot_results: no ablation runs of the tasks and presets asked for under %s" % root, file=sys.stderr)
        return 1
    text = "\n".join(ablation_markdown(groups, all_tasks, all_presets, figures=not args.no_plots, notes=notes))
    path = os.path.join(args.out, "ablations.md")
    with open(path, "w") as f:
        f.write(text)
    print(text, end="")
    if not args.no_plots:
        for (task, preset), group in sorted(groups.items()):
            figure = os.path.join(args.out, "%s_%s_ablations.png" % (task, preset))
            plot_ablations(task, preset, group, figure)
            print("plot_results: wrote %s" % figure, file=sys.stderr)
    print("plot_results: wrote %s" % path, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
