"""What the Markdown reports share: the formats of their table cells (a
mean +- std, a Table 1 statistic with its step, a wall time, MISSING for
no value), and the writing of a file of --out: write_text, which says so
on stderr ("plot_results: wrote PATH": wrote), and write_report, which
prints the report and leaves that line to its caller, to come after the
report's figures. Reads nothing."""
import sys

MISSING = "—"


def fmt_pm(mean, std, digits=2):
    if mean is None:
        return MISSING
    if std is None:
        return "%.*f" % (digits, mean)
    return "%.*f +- %.*f" % (digits, mean, digits, std)


def fmt_best(s):
    """summarize()'s Table 1 statistic: 'mean +- std (at step)', MISSING
    without a common step."""
    if s["best_mean"] is None:
        return MISSING
    return "%s (at %d)" % (fmt_pm(s["best_mean"], s["best_std"]), s["best_step"])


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


def wrote(path):
    """Says on stderr that `path` was written."""
    print("plot_results: wrote %s" % path, file=sys.stderr)


def write_text(path, text):
    """Writes `text` to `path`, and says so (wrote)."""
    with open(path, "w") as f:
        f.write(text)
    wrote(path)


def write_report(path, text):
    """Writes the report `text` to `path` and prints it; the caller says it
    wrote it (wrote) after the report's figures."""
    with open(path, "w") as f:
        f.write(text)
    print(text, end="")
