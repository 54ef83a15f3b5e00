"""ablations.md and <task>_<preset>_ablations.png: every ablation tree
(--compare-ablations: <name>/<task>/<preset>/seed<N>, each the runs of one
variant of a preset made with opac_train --set) against the --runs default
of the same task, preset and seeds, or against the variant that holds an
earlier day's setting of the preset (baseline_of): the learner settings
changed, each seed's final return, the Table 1 statistic, the final
return, the mean bias over the last evaluations and its share of the
return, and the wall time.

Reads the runs through run_folders (eval.csv, values.csv, DONE,
config.yaml, and log.txt for the fields a variant's runs set)."""
import os
import sys

import numpy as np

from reports.cell_summary import BIAS_WINDOW, summarize, summarize_values
from reports.figures import PRESET_COLORS, finish_axes, plot_band, pyplot, save_figure
from reports.markdown import MISSING, fmt_best, fmt_pm, fmt_walls, write_report, wrote
from reports.run_folders import (cell_seeds, changes_against, load_cell, load_values_cell,
                                 read_learner_settings, set_keys)
from reports.tasks_presets import PRESET_ORDER, TASK_ORDER, ordered, preset_title, task_title


def write_ablation_comparison(args, runs, tasks, presets, trees):
    """ablations.md and the <task>_<preset>_ablations.png figures: every ablation
    tree (`trees`, ablation_trees of args.compare_ablations) against the
    --runs default of the same task, preset and seeds."""
    root = args.compare_ablations
    if not trees:
        print("plot_results: no ablation runs under %s (expected <name>/<task>/<preset>/seed<N>)" % root,
              file=sys.stderr)
        return 1
    all_tasks = args.tasks or ordered(set(tasks) | {t for tree in trees.values() for t in tree}, TASK_ORDER)
    all_presets = args.presets or ordered(set(presets) | {p for tree in trees.values() for t in tree.values()
                                                          for p in t}, PRESET_ORDER)
    groups, notes = read_groups(args, runs, trees, all_tasks, all_presets)
    if not groups:
        print("plot_results: no ablation runs of the tasks and presets asked for under %s" % root, file=sys.stderr)
        return 1
    text = "\n".join(ablation_markdown(groups, all_tasks, all_presets, figures=not args.no_plots, notes=notes))
    path = os.path.join(args.out, "ablations.md")
    write_report(path, text)
    if not args.no_plots:
        for (task, preset), group in sorted(groups.items()):
            figure = os.path.join(args.out, "%s_%s_ablations.png" % (task, preset))
            plot_ablations(task, preset, group, figure)
            wrote(figure)
    wrote(path)
    return 0


def read_groups(args, runs, trees, tasks, presets):
    """The groups of ablation_markdown: {(task, preset): read_group()} of
    the tasks and presets with ablation runs (with args.finished_only, only
    the finished seeds: finished_cells), and their notes {(task, preset):
    [line]}. The default is --runs' cell (`runs`), of the ablations' seeds."""
    groups, notes = {}, {}
    for task in tasks:
        for preset in presets:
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
            group = read_group(cells, default_dirs, args.finished_only)
            groups[(task, preset)] = group
            notes[(task, preset)] = left_out + [note for v in group for note in v["notes"]]
    return groups, notes


def read_group(cells, default_dirs, finished_only):
    """The rows of one task and preset's table, load_variant's: the default
    (`default_dirs`, {seed: run_dir}; no row without runs) first, then each
    variant of `cells` ({name: {seed: run_dir}}) in name order."""
    default_settings = read_learner_settings(default_dirs[min(default_dirs)]) if default_dirs else {}
    group = []
    if default_dirs:
        group.append(load_variant("default", default_dirs, {}, finished_only))
    # Each variant against the default or, where its runs changed a
    # preset as it was on an earlier day, against the variant that
    # holds that day's setting.
    settings = {"default": default_settings}
    settings.update({name: read_learner_settings(cells[name][min(cells[name])]) for name in cells})
    for name in sorted(cells):
        keys = set_keys(cells[name][min(cells[name])])
        baseline = baseline_of(name, settings, keys)
        group.append(load_variant(name, cells[name], settings[baseline], finished_only, baseline, keys))
    return group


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
                best = fmt_best(s)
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
