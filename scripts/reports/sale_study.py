"""sale_study.md and <task>_sale_study.png: TD7's parts as options of the one rule (the td7 and
opac_sale presets) on Walker2d and Hopper, against opac_mean, sac and td3.

Each cell is a (task, preset) of one results tree at one precision. Its
statistics are the results report's (run_statistics.cell_statistics: each
run's mean return over its last 50,000 steps, the IQM of those with a 95%
stratified bootstrap interval, the runs that reach the task's threshold
and the median steps and wall time to it), over the finished runs of at
least 300,000 steps; runs still going are listed with their last
evaluation. Published: TD7's own 300k returns (data/td7_paper_table1.csv).
The figure of a task: each cell's mean evaluation curve over its finished
runs against steps (with TD7's published 300k return as a point) and
against the runs' mean wall time where the machine was quiet enough for it
to count (run_folders.WALL_RULE).

Two rules fixed before the runs:
  - the td7 check: td7 below 4000 at 300k on Walker2d means our models, a
    setting or a defect, to be found before the study counts;
  - the default: opac_sale becomes the launch default if its Walker2d IQM
    is above opac_mean's (at the run default's precision) with intervals
    that do not overlap, and its timed default launch's median time to 3000
    (`./opac time-launch --algorithm opac_sale`, every study seed) is no
    worse than today's (opac_mean's latest complete timed set); otherwise
    the default stays.
"""
import csv
import os

import run_statistics as rs
from reports import default_setting, figures, run_folders
from reports.markdown import write_text
from reports.published import DATA_DIR

TASKS = ("walker2d", "hopper")
SEEDS = (0, 200, 872, 2359, 6574)
TD7_CHECK = 4000  # Walker2d at 300k: td7 below it is to be explained first
# (label, preset, tree under results/) of every cell: the new presets and
# opac_mean at the run default's precision (bf16_fp32_edges), td7 with TD7's
# policy checkpoints (`--set policy_checkpoints=true`, after the study; every
# preset leaves them off), and the fp32 runs of the settings study.
CHECKPOINTS_TREE = "td7_policy_checkpoints"
CELLS = (("td7", "td7", "runs_bf16"), ("opac_sale", "opac_sale", "runs_bf16"),
         ("opac_mean", "opac_mean", "ablations/bf16_fp32_edges"),
         ("td7 + policy checkpoints", "td7", CHECKPOINTS_TREE),
         ("opac_mean", "opac_mean", "runs"), ("sac", "sac", "runs"), ("td3", "td3", "runs"))
# The cells of the front README's short table: the study's precision alone.
FRONT_TREES = ("runs_bf16", "ablations/bf16_fp32_edges", CHECKPOINTS_TREE)


def load_td7_table(path=os.path.join(DATA_DIR, "td7_paper_table1.csv")):
    """{task: (return at 300k, std or None)} of the TD7 paper's Table 1."""
    with open(path, newline="") as f:
        return {r["task"]: (float(r["return_300k"]), float(r["std"]) if r["std"] else None) for r in csv.DictReader(f)}


def read_cell(results, tree, task, preset, threshold):
    """(finished [RunStats], going [RunStats], precision text) of one cell."""
    seeds = run_folders.find_runs(os.path.join(results, tree)).get(task, {}).get(preset, {})
    finished, going, precisions = [], [], set()
    for seed, run_dir in sorted(seeds.items()):
        if seed not in SEEDS:
            continue
        run = rs.read_run(seed, run_dir, threshold)
        if run is None:
            continue
        precisions.add(rs.precision_of_settings(run_folders.read_learner_settings(run_dir)))
        (finished if rs.full_run(run) else going).append(run)
    return finished, going, " / ".join(sorted(precisions)) or "—"


def value_at(run, step):
    """The run's evaluation at `step`, or None."""
    hits = [m for s, m in zip(run.steps, run.means) if s == step]
    return float(hits[-1]) if hits else None


def plot_sale_study(task, cell_runs, td7_paper, path, title_of):
    """One task's figure: {(label, tree): [finished RunStats]} as mean
    curves over seeds against steps (left) and wall time (right), TD7's
    published return at 300k on the left. Writes a PNG to `path`."""
    plt = figures.pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(11.0, 4.4), sharey=True)
    for i, ((name, tree), runs) in enumerate(cell_runs.items()):
        label = "%s, results/%s (%d seed%s)" % (name, tree, len(runs), "" if len(runs) == 1 else "s")
        style = "-" if name.startswith(("td7", "opac_sale")) else "--"
        figures.plot_steps_and_wall(left, right, runs, label, style, "C%d" % i)
    if task in td7_paper:
        value, sd = td7_paper[task]
        left.errorbar([300000], [value], yerr=[sd] if sd else None, fmt="k*", markersize=9, capsize=3,
                      label="TD7 paper at 300k (Gym -v4, 10 seeds)")
    figures.finish_steps_and_wall(fig, left, right, "wall time (minutes, one learner thread)",
                                  "average return (mean over finished seeds)",
                                  "%s: TD7's parts in the one rule" % title_of(task))
    figures.save_figure(plt, fig, path)


def complete_launch_sets(root, preset):
    """[(set folder, median minutes to 3000 or None)] of the timed default
    launches of `preset` under `root` (time-launch --algorithm) that timed
    every study seed, in the folders' order."""
    goals = [(path, rs.launch_goal(timings)) for path, timings in default_setting.timing_sets(root, preset)]
    return [(path, median) for path, (missing, _, median) in goals if not missing]


def launch_clause(results, launch_root):
    """The default rule's second clause: opac_sale's latest complete timed
    set against opac_mean's latest (today's default) under `launch_root`:
    (holds, text), holds None when either is not timed."""
    sale, mean = complete_launch_sets(launch_root, "opac_sale"), complete_launch_sets(launch_root, "opac_mean")
    if not sale or not mean:
        return None, ("the timed default launch decides the rest, and until it is timed the default stays "
                      "opac_mean.")
    (sale_set, sale_min), (mean_set, mean_min) = sale[-1], mean[-1]

    def said(minutes):
        return "not a time (half the seeds or more did not reach 3000)" if minutes is None else "%.2f min" % minutes
    holds = sale_min is not None and mean_min is not None and sale_min <= mean_min
    return holds, "its timed default launch (`%s`) has a median time to 3000 of %s, against opac_mean's %s " \
        "(`%s`): %s" % (os.path.relpath(sale_set, results), said(sale_min), said(mean_min),
                         os.path.relpath(mean_set, results),
                         "both clauses hold, so opac_sale is to become the launch default." if holds
                         else "the second clause does not hold, so the default stays opac_mean.")


def sale_study_lines(results, task_thresholds, title_of, launch_root=None):
    """The Markdown lines of sale_study.md, {task: {(label, tree):
    [finished RunStats]}} for the figures, and the front README's short
    lines (front_lines). launch_root: the timed default launches (None:
    <results>/default_launch; "": none)."""
    td7_paper = load_td7_table()
    cells = {}
    finished_runs = {}
    finished_cells = {}  # (task, preset, tree): [finished RunStats]
    front_rows = []
    lines = ["# TD7's parts in the one rule: td7 and opac_sale", "",
             "Generated by `./opac plot` (scripts/reports/sale_study.py). Walker2d and Hopper, the paper's seeds, "
             "300,000 steps; `td7` and `opac_sale` with `--random-steps 25000` (TD7's), the others with 10,000. "
             "Every run has TD7's policy checkpoints off, as every preset does, but `td7 + policy checkpoints` "
             "(`--set policy_checkpoints=true`, `results/%s`). "
             "A run's score is its mean return over its last 50,000 steps; only finished 300,000-step runs count."
             % CHECKPOINTS_TREE,
             "", "| task | preset | runs (tree) | precision | finished seeds | IQM of the last 50k steps [95% CI] | "
             "threshold reached | median steps to it | median wall time to it | still going |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for task in TASKS:
        threshold = task_thresholds.get(task)
        for label, preset, tree in CELLS:
            finished, going, precision = read_cell(results, tree, task, preset, threshold)
            if not finished and not going:
                continue
            c = rs.cell_statistics(finished) if finished else None
            cells[(task, preset, tree)] = c
            finished_cells[(task, preset, tree)] = finished
            if finished:
                finished_runs.setdefault(task, {})[(label, tree)] = finished
            going_text = ", ".join("seed %d at %dk (%.0f)" % (r.seed, r.steps[-1] // 1000, r.means[-1]) for r in going)
            if tree in FRONT_TREES:
                front_rows.append("| %s | %s | %d | %s | %s | %s | %s |" % (
                    title_of(task), label, len(finished), rs.fmt_interval(c["iqm"], c["interval"]) if c else "—",
                    "%d of %d (%d)" % (c["reached"], c["n"], threshold) if c and threshold is not None else "—",
                    rs.fmt_step(c["median_step"]) if c else "—", going_text or "—"))
            lines.append("| %s | %s | `results/%s` | %s | %s | %s | %s | %s | %s | %s |" % (
                title_of(task), label, tree, precision,
                ", ".join(str(r.seed) for r in finished) or "none",
                rs.fmt_interval(c["iqm"], c["interval"]) if c else "—",
                "%d of %d (%d)" % (c["reached"], c["n"], threshold) if c and threshold is not None else "—",
                rs.fmt_step(c["median_step"]) if c else "—", rs.fmt_minutes(c["median_wall"]) if c else "—",
                going_text or "—"))
    published = "TD7's own return at 300,000 steps (its Table 1, Gym -v4, ten seeds): " + \
        "; ".join("%s %.0f%s" % (title_of(t), v, " +- %.0f" % sd if sd else "")
                  for t, (v, sd) in td7_paper.items() if t in TASKS) + "."
    lines += ["", published]

    # The td7 check, on Walker2d.
    lines += ["", "## The td7 check", ""]
    finished, going, _ = read_cell(results, "runs_bf16", "walker2d", "td7", task_thresholds.get("walker2d"))
    at_300k = [(r.seed, value_at(r, 300000)) for r in finished]
    if not at_300k:
        check = "Not yet made: no finished td7 run on Walker2d."
    else:
        below = [s for s, v in at_300k if v is not None and v < TD7_CHECK]
        check = "td7 on Walker2d at 300,000 steps: %s, against %d (TD7's paper: %.0f). %s" % (
            ", ".join("seed %d %.0f" % (s, v) for s, v in at_300k if v is not None), TD7_CHECK,
            td7_paper["walker2d"][0],
            ("Below it: %s, explained in the dated note before the study counts." %
             ", ".join("seed %d" % seed for seed in below)) if below else "Passed.")
    lines.append(check)

    lines += checkpoint_lines(finished_cells, title_of)

    # The default.
    lines += ["", "## The launch default", ""]
    sale = cells.get(("walker2d", "opac_sale", "runs_bf16"))
    mean = cells.get(("walker2d", "opac_mean", "ablations/bf16_fp32_edges"))
    if not sale or sale["n"] < len(SEEDS) or not mean:
        default = ("Not decided: opac_sale has %d of %d finished Walker2d runs; the default stays opac_mean until "
                   "the rule can be applied." % (sale["n"] if sale else 0, len(SEEDS)))
    else:
        above = sale["iqm"] > mean["iqm"] and sale["interval"][0] > mean["interval"][1]
        _, launch = launch_clause(results, os.path.join(results, "default_launch") if launch_root is None
                                  else launch_root)
        default = "opac_sale %s against opac_mean %s on Walker2d: %s" % (
            rs.fmt_interval(sale["iqm"], sale["interval"]), rs.fmt_interval(mean["iqm"], mean["interval"]),
            "above with intervals apart; " + launch
            if above else "not above with intervals apart, so the default stays opac_mean.")
    lines.append(default)
    return lines, finished_runs, front_lines(front_rows, published, check, default)


def at_300k(run):
    """The run's evaluation at 300,000 steps as text, or a dash."""
    v = value_at(run, 300000)
    return "—" if v is None else "%.0f" % v


def checkpoint_lines(finished_cells, title_of):
    """sale_study.md's section on TD7's policy checkpoints: td7 with them
    (CHECKPOINTS_TREE) beside the study's td7 (runs_bf16, checkpoints off),
    seed by seed on each task with a finished run of both, and the IQMs over
    those seeds. finished_cells: {(task, preset, tree): [finished RunStats]}
    of the cells read. [] when no such pair exists."""
    rows, summary = [], []
    for task in TASKS:
        on = finished_cells.get((task, "td7", CHECKPOINTS_TREE), [])
        off = {r.seed: r for r in finished_cells.get((task, "td7", "runs_bf16"), [])}
        pairs = [(off[r.seed], r) for r in on if r.seed in off]
        if not pairs:
            continue
        for a, b in pairs:
            rows.append("| %s | %d | %.0f | %.0f | %s | %s |" % (title_of(task), a.seed, a.score, b.score,
                                                                  at_300k(a), at_300k(b)))
        c_off = rs.cell_statistics([a for a, _ in pairs])
        c_on = rs.cell_statistics([b for _, b in pairs])
        higher = sum(1 for a, b in pairs if b.score > a.score)
        summary.append("%s, %d seed%s: the IQM is %s with checkpoints against %s without, intervals %s; higher "
                       "with them on %d of %d." % (title_of(task), len(pairs), "" if len(pairs) == 1 else "s",
                                                   rs.fmt_interval(c_on["iqm"], c_on["interval"]),
                                                   rs.fmt_interval(c_off["iqm"], c_off["interval"]),
                                                   "overlapping" if rs.intervals_overlap(c_on, c_off) else "apart",
                                                   higher, len(pairs)))
    if not rows:
        return []
    return ["", "## TD7's policy checkpoints", "",
            "td7 with TD7's policy checkpoints (`--set policy_checkpoints=true`, `results/%s`) beside the study's "
            "td7 (checkpoints off, `results/runs_bf16`), seed by seed: a run's score (its mean return over its last "
            "50,000 steps) and its evaluation at 300,000. Runs at the same settings otherwise." % CHECKPOINTS_TREE, "",
            "| task | seed | score, off | score, on | at 300k, off | at 300k, on |", "|---|---|---|---|---|---|"] + \
        rows + [""] + ["- " + line for line in summary]


def front_lines(rows, published, check, default):
    """The front README's lines of the study: its cells at the study's
    precision (FRONT_TREES) in a short table, TD7's published returns, the
    td7 check and the default's rule, with a link to sale_study.md."""
    return ["Generated by `./opac plot`: Walker2d and Hopper, the paper's seeds, 300,000 steps, bf16_fp32_edges on "
            "one learner thread (`td7` and `opac_sale` with TD7's 25,000 random steps), TD7's policy checkpoints "
            "off but in `td7 + policy checkpoints`; a run's score is its mean "
            "return over its last 50,000 steps. Every cell, the fp32 presets and the figures: "
            "[results/sale_study.md](results/sale_study.md).", "",
            "| task | preset | finished seeds | IQM [95% CI] | threshold reached | median steps to it | still going |",
            "|---|---|---|---|---|---|---|"] + rows + \
        ["", "- " + published, "- The td7 check: " + check, "- The launch default: " + default]


def write_sale_study(out, results, task_thresholds, title_of, plots=True, launch_root=None):
    """sale_study.md and, with `plots`, <task>_sale_study.png of each task
    with finished runs, under `out`. Returns the front README's lines
    (front_lines)."""
    lines, finished_runs, front = sale_study_lines(results, task_thresholds, title_of, launch_root)
    if plots:
        td7_paper = load_td7_table()
        figure_lines = []
        for task in TASKS:
            if task in finished_runs:
                name = "%s_sale_study.png" % task
                plot_sale_study(task, finished_runs[task], td7_paper, os.path.join(out, name), title_of)
                figure_lines += ["", "Figure: `%s`." % name]
        # Under the table, after TD7's published returns.
        at = next(i for i, line in enumerate(lines) if line.startswith("TD7's own return")) + 1
        lines[at:at] = figure_lines
    write_text(os.path.join(out, "sale_study.md"), "\n".join(lines) + "\n")
    return front
