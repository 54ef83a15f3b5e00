"""summary.md: per task and preset of --runs, the paper's Table 1 statistic
(the maximum over evaluation points of the across-seed mean), the final
return, the published numbers beside ours, the value bias from values.csv,
and the statistics that carry (IQM and its interval, time to threshold:
run_statistics) with the thresholds.

Reads the cells through run_folders (eval.csv, values.csv, DONE,
config.yaml for the setting column); the TD3 paper's curves come in as
published.load_td3_curves reads them."""
import os

import run_statistics as rs
from reports.cell_summary import BIAS_WINDOW, summarize, summarize_values
from reports.markdown import MISSING, fmt_best, fmt_pm, fmt_walls, write_report
from reports.published import PAPER_BUDGET, PAPER_TABLE1, TD3_EVAL_INTERVAL, td3_value_at
from reports.run_folders import WALL_RULE, cell_seeds, load_cell, load_values_cell
from reports.tasks_presets import TASK_ORDER, ordered, preset_title, task_title


def read_cells(runs, tasks, presets, finished_only):
    """The cells of `runs` (run_folders.find_runs) of `tasks` and `presets`
    that have runs, as summary_markdown takes them. Returns (summaries,
    notes, walls, values), each {(task, preset): ...}: summarize() of its
    eval.csv curves, load_cell's notes and walls, and (summarize_values(),
    notes) of its values.csv rows (only the cells with such rows)."""
    summaries, notes, walls, values = {}, {}, {}, {}
    for task in tasks:
        for preset in presets:
            seed_dirs = runs.get(task, {}).get(preset)
            if not seed_dirs:
                continue
            curves, walls[(task, preset)], cell_notes = load_cell(seed_dirs, finished_only)
            summaries[(task, preset)] = summarize(curves)
            notes[(task, preset)] = cell_notes
            cell_values, value_notes = load_values_cell(seed_dirs, finished_only)
            if cell_values:
                values[(task, preset)] = (summarize_values(cell_values), value_notes)
    return summaries, notes, walls, values


def read_statistics(runs, cells, finished_only, task_thresholds):
    """{(task, preset): rs.cell_statistics} of the `cells` ((task, preset)
    of `runs`) with a run that has evaluations."""
    statistics = {}
    for (task, preset) in cells:
        stats_runs = [r for seed, d, _ in cell_seeds(runs[task][preset], finished_only, [])
                      for r in [rs.read_run(seed, d, task_thresholds.get(task))] if r]
        if stats_runs:
            statistics[(task, preset)] = rs.cell_statistics(stats_runs, rs.cell_setting(stats_runs))
    return statistics


def write_summary(args, tasks, presets, cells, td3, statistics, task_thresholds):
    """Writes <out>/summary.md and prints it. cells = read_cells(), td3 =
    {task: load_td3_curves()} or None, statistics = read_statistics()."""
    summaries, notes, walls, values = cells
    text = summary_markdown(summaries, tasks, presets, td3, notes, source=args.runs, walls=walls, values=values,
                            bias_figures=not args.no_plots)
    text += "\n".join(statistics_markdown(statistics, tasks, presets, task_thresholds, td3)) + "\n"
    write_report(os.path.join(args.out, "summary.md"), text)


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
            cells.append(MISSING if s is None else fmt_best(s))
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
                row += [fmt_best(s), fmt_pm(s["final_mean"], s["final_std"]), str(s["n_seeds"]), str(s["final_step"])]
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
