"""What the reports' figures share: matplotlib's pyplot on the Agg backend
(imported only when a figure is drawn, so that the rest of the reports
needs no matplotlib), the presets' colours, a summarize() curve with its
band of one std, a cell's runs against steps and wall time, the legend and
axes, and saving a PNG. Reads nothing."""
import numpy as np

from reports.tasks_presets import PRESET_LABELS

PRESET_COLORS = {"opac_mean": "tab:red", "opac_median": "tab:purple", "sac": "tab:blue", "td3": "tab:green"}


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


def plot_steps_and_wall(left, right, runs, label, style, color):
    """A cell's runs (RunStats) as their mean return over seeds against steps
    on `left` and against their mean wall time in minutes on `right`, the
    latter only where every run's wall time means something
    (run_folders.WALL_RULE); over the evaluations all of them have."""
    n = min(len(r.means) for r in runs)
    mean = np.mean([r.means[:n] for r in runs], axis=0)
    walls = np.array([r.walls[:n] for r in runs], dtype=float)
    left.plot(runs[0].steps[:n], mean, style, label=label, color=color)
    if np.isfinite(walls).all():
        right.plot(walls.mean(axis=0) / 60.0, mean, style, label=label, color=color)


def finish_steps_and_wall(fig, left, right, wall_label, ylabel, title):
    """The axes of plot_steps_and_wall's two panels, and the figure's title."""
    if not right.lines:
        right.text(0.5, 0.5, "no wall times: these runs' machine\nwas not recorded quiet", ha="center", va="center",
                   transform=right.transAxes)
    left.set_xlabel("time steps")
    right.set_xlabel(wall_label)
    left.set_ylabel(ylabel)
    for ax in (left, right):
        ax.grid(True, alpha=0.3)
    left.legend(loc="best", fontsize="x-small")
    fig.suptitle(title)
