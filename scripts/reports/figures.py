"""What the reports' figures share: matplotlib's pyplot on the Agg backend
(imported only when a figure is drawn, so that the rest of the reports
needs no matplotlib), the presets' colours, a summarize() curve with its
band of one std, the legend and axes, and saving a PNG. Reads nothing."""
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
