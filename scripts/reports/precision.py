"""precision.md and <task>_precision.png: the bf16 runs (--compare-precision,
a second tree) against fp32 runs of the same seeds and learner setting
(of --runs or an ablation tree: fp32_counterpart), each precision's Table 1
statistic, final return and wall time, where the bf16 across-seed mean lies
against the fp32 seeds' range, and the bf16 rule (run_statistics) per cell,
also for the ablation trees of bf16 runs that keep products in fp32.

Reads the runs through run_folders (eval.csv, DONE, config.yaml)."""
import os
import sys

import numpy as np

import run_statistics as rs
from reports.cell_summary import summarize
from reports.figures import PRESET_COLORS, curve_label, finish_axes, plot_band, pyplot, save_figure
from reports.markdown import MISSING, fmt_best, fmt_pm, fmt_walls, write_report, wrote
from reports.run_folders import changes_against, find_runs, load_cell, read_learner_settings, set_keys
from reports.tasks_presets import TASK_ORDER, ordered, preset_title, task_title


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
    pairs, walls, rules = read_pairs(args, runs32, runs16, tasks, presets, trees)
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
    write_report(path, text)
    if not args.no_plots:
        for (task, preset), (s32, s16, c) in sorted(pairs.items()):
            figure = os.path.join(args.out, "%s_precision.png" % task)
            plot_precision(task, preset, s32, s16, c, figure)
            wrote(figure)
    wrote(path)
    return 0, deciding_lines(rules, order)


def read_pairs(args, runs32, runs16, tasks, presets, trees):
    """The cells of `runs16` (the bf16 tree) with fp32 runs of their seeds
    (fp32_counterpart). Returns (pairs, walls, rules): pairs = {(task,
    preset): (summary fp32, summary bf16, compare_precisions())}, walls =
    {(task, preset, precision): {seed: seconds}}, rules = {(task, preset,
    ""): (precision_rule_of(), the bf16 runs' rs.cell_setting)} of the cells
    with full runs."""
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
                rules[(task, preset, "")] = (rule, rs.cell_setting(rule["runs16"]))
    return pairs, walls, rules


def deciding_lines(rules, order):
    """The rule's outcome for the study's preset on its task (the cells of
    `rules` that decide the default, in `order`), for the README's default
    section; [] without such a cell."""
    deciding = [k for k in order if k[:2] == (rs.BF16_TASK, rs.STUDY_PRESET)]
    if not deciding:
        return []
    lines = ["bf16 at that setting, by the rule fixed before its runs (%s of fp32's IQM and overlapping "
             "intervals):" % "{:.0%}".format(rs.BF16_SHARE)]
    lines += ["- " + rs.precision_rule_line(rules[k][0], k[0], k[1], rules[k][1], task_title, k[2]) for k in deciding]
    verdict = rs.bf16_default([(k[2], rules[k][0]) for k in deciding])
    return lines + ([verdict] if verdict else [])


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
    set16 = set_keys(dirs16[min(dirs16)])
    for dirs in candidates:
        if [c for c in changes_against(read_learner_settings(dirs[min(dirs)]), bf16, set16)
                if c.partition("=")[0] != "precision"] == []:
            return dirs
    return candidates[0] if candidates else None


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


def precision_rule_of(dirs32, dirs16):
    """rs.precision_rule of the seeds that have a full run (rs.full_run) in
    both precisions, with the bf16 RunStats as "runs16"; None when no seed
    has."""
    pairs = []
    for seed in sorted(set(dirs32) & set(dirs16)):
        r32, r16 = (rs.read_run(seed, d[seed], None) for d in (dirs32, dirs16))
        if rs.full_run(r32) and rs.full_run(r16):
            pairs.append((r32, r16))
    if not pairs:
        return None
    rule = rs.precision_rule([a for a, _ in pairs], [b for _, b in pairs])
    rule["runs16"] = [b for _, b in pairs]
    return rule


def bf16_variant_rules(trees, runs32):
    """{(task, preset, variant): (rule, setting)} of the ablation trees
    (`trees`, ablation_trees) of bf16 runs whose settings differ from --runs'
    only in the precision and in products kept in fp32 (bf16_fp32_* fields;
    `variant` names them): the bf16 rule applies to them as to runs_bf16's."""
    found = {}
    for name in sorted(trees):
        for task, cells in trees[name].items():
            for preset, dirs16 in cells.items():
                settings16 = read_learner_settings(dirs16[min(dirs16)])
                dirs32 = runs32.get(task, {}).get(preset)
                if settings16.get("precision") != "bf16" or not dirs32:
                    continue
                # Fields the runs set that the fp32 runs' config lacks (made before
                # the field existed) count as changes too (changes_against).
                other = [c for c in changes_against(read_learner_settings(dirs32[min(dirs32)]), settings16,
                                                    set_keys(dirs16[min(dirs16)]))
                         if c.partition("=")[0] != "precision" and not c.startswith("bf16_fp32_")]
                kept = [k[len("bf16_fp32_"):].replace("_", " ") for k in sorted(settings16)
                        if k.startswith("bf16_fp32_") and settings16[k] == "true"]
                if other or not kept:
                    continue
                rule = precision_rule_of(dirs32, dirs16)
                if rule:
                    variant = "%s in fp32, %s" % (" and ".join(kept), name)
                    found[(task, preset, variant)] = (rule, rs.cell_setting(rule["runs16"]))
    return found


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
                best = fmt_best(s)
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
