"""The learning-curve figures: <task>.png, every preset's across-seed mean
evaluation return with a band of one std and the TD3 paper's mean curve
dashed (the paper's Figure 1), and <task>_bias.png, every preset's value
bias with the estimate and the return below it. Draws what
cell_summary summarised of the cells summary.read_cells read; reads
nothing itself."""
import os
import sys

import numpy as np

from reports.figures import curve_label, drawn_cells, finish_axes, plot_band, pyplot, save_figure
from reports.markdown import wrote
from reports.tasks_presets import task_title


def write_curves(out, tasks, presets, summaries, values, td3):
    """<out>/<task>.png of each task with an evaluation point, and
    <out>/<task>_bias.png of each task with values.csv rows. summaries,
    values as summary.read_cells gives them; td3 = {task:
    load_td3_curves()} or None."""
    for task in tasks:
        cells = {p: summaries[(task, p)] for p in presets if (task, p) in summaries}
        if not any(len(s["steps"]) for s in cells.values()):
            print("plot_results: %s: no evaluation points, no plot" % task, file=sys.stderr)
            continue
        path = os.path.join(out, "%s.png" % task)
        plot_task(task, cells, presets, path, td3.get(task) if td3 else None)
        wrote(path)
    for task in tasks:
        cells = {p: values[(task, p)][0] for p in presets if (task, p) in values}
        if not any(len(v["steps"]) for v in cells.values()):
            continue
        path = os.path.join(out, "%s_bias.png" % task)
        plot_bias(task, cells, presets, path)
        wrote(path)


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
