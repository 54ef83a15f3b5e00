"""The reader of opac_train's run folders, which every report reads
through.

A run folder is <tree>/<task>/<preset>/seed<N>/ (find_runs finds them; an
ablations folder holds one such tree per variant: ablation_names,
ablation_trees). Of a run folder it reads:
  eval.csv     step,mean,std,min,max,wall_s[,load_per_core], a row per
               evaluation (read_eval_csv; a cell's seeds: load_cell)
  values.csv   step,estimate,return,bias,critic_std,alpha,entropy
               (read_values_csv; a cell's seeds: load_values_cell)
  config.yaml  its learner section (read_learner_settings; setting_changes
               compares two)
  DONE         whether the run finished (cell_seeds)
  log.txt      the opac_train command it ran (run_command, set_keys)

Needs only numpy.
"""
import csv
import io
import math
import os
import re

import numpy as np

SEED_DIR = re.compile(r"^seed(\d+)$")

# values.csv's columns (opac_train's header).
VALUE_COLUMNS = ("step", "estimate", "return", "bias", "critic_std", "alpha", "entropy")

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


def changes_against(baseline, settings, changed_keys):
    """setting_changes(baseline, settings), and each field the runs set
    (changed_keys) that the baseline's config.yaml lacks: it was made before
    the field existed, so with the one value there was, which the runs
    changed (precision=bf16 against runs made before bf16)."""
    changes = setting_changes(baseline, settings)
    added = ["%s=%s" % (k, settings[k]) for k in changed_keys if k in settings and k not in baseline
             and k not in PER_RUN_SETTINGS]
    return sorted(changes + added)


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


def set_keys(run_dir):
    """The learner fields a run's opac_train command set (--set KEY=VALUE)."""
    command = run_command(run_dir) or []
    return {command[i + 1].partition("=")[0] for i, w in enumerate(command[:-1]) if w == "--set"}
