"""The tasks and presets the reports know: the paper's Table 1 order of the
tasks and their Gym names, the presets' order and labels, and the order
and titles the tables and figures give them. Reads nothing."""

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
PRESET_ORDER = ["opac_mean", "opac_median", "sac", "td3", "td7", "opac_sale"]
PRESET_LABELS = {
    "opac_mean": "OPAC mean of smaller 2",
    "opac_median": "OPAC median of 3",
    "sac": "SAC",
    "td3": "TD3",
}


def ordered(names, order):
    """`names` with the ones in `order` first, in that order, then the rest sorted."""
    names = list(dict.fromkeys(names))
    return [n for n in order if n in names] + sorted(n for n in names if n not in order)


def task_title(task):
    return PAPER_NAMES.get(task, task)


def preset_title(preset):
    label = PRESET_LABELS.get(preset)
    return "%s (`%s`)" % (label, preset) if label else "`%s`" % preset
