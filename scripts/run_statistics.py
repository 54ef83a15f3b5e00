#!/usr/bin/python3
"""The statistics of the results report, per cell of runs and for the
settings study (see rl_statistics.py for the methods).

  cell statistics     per (task, preset): each run's score (the mean return
                      over its last 50,000 steps), the IQM of the scores with
                      its 95% stratified bootstrap interval, and the steps and
                      wall time to the task's threshold (each run's, and the
                      median over runs)
  thresholds          one per task, by one rule: the TD3 paper's mean curve
                      at THRESHOLD_STEP (300,000, our budget), rounded down to
                      a multiple of THRESHOLD_UNIT (500). Walker2d: 3335 -> 3000.
                      A task without a published TD3 curve has none.
  the settings study  opac_mean (and the baselines) under each learner setting
                      found in the runs' config.yaml, on the study's tasks:
                      IQM per task, the IQM of the scores normalised by the
                      TD3 paper's curve over both tasks, the probability of
                      improvement of one setting over the other, times to
                      threshold, and the decision by the rule fixed before the
                      runs (the higher aggregate IQM; where the intervals
                      overlap, the cheaper setting)

Reads the runs through reports/run_folders.py; pure apart from reading.
"""
import collections
import math
import os

import numpy as np

import rl_statistics as st
from reports import figures, printed_config, run_folders

THRESHOLD_STEP = 300000
THRESHOLD_UNIT = 500

# The settings that tell the study's configurations apart, and the names of
# the two settings the study compares, each that of a preset: their values
# are the preset's, as opac_train prints them (printed_config).
SETTING_KEYS = ("hidden", "critic_lr", "actor_lr", "batch_size")
SETTING_PRESETS = (("sac", "SAC paper (256-256, 3e-4, batch 256)"), ("td3", "TD3 paper (400-300, 1e-3, batch 100)"))
SETTING_NAMES = tuple(name for _, name in SETTING_PRESETS)
STUDY_TASKS = ("walker2d", "hopper")
STUDY_PRESET = "opac_mean"
STUDY_SEEDS = (0, 200, 872, 2359, 6574)

RunStats = collections.namedtuple("RunStats", "seed dir steps means walls score reach_step reach_wall done")


def thresholds(td3_curves):
    """{task: threshold} for the tasks with a TD3 paper curve reaching
    THRESHOLD_STEP. td3_curves = {task: (steps, returns) or None}."""
    out = {}
    for task, curve in (td3_curves or {}).items():
        if curve is None:
            continue
        steps, returns = curve
        idx = int(np.searchsorted(steps, THRESHOLD_STEP, side="right")) - 1
        if idx >= 0 and steps[idx] == THRESHOLD_STEP:
            out[task] = st.round_down(float(returns.mean(axis=0)[idx]), THRESHOLD_UNIT)
    return out


def read_run(seed, run_dir, threshold):
    """RunStats of one run folder (run_folders.read_eval_csv); None without
    evaluations."""
    path = os.path.join(run_dir, "eval.csv")
    if not os.path.exists(path):
        return None
    steps, means, info = run_folders.read_eval_csv(path)
    if not steps:
        return None
    walls = [info["wall_s"].get(s, float("nan")) for s in steps]
    step, wall = (None, None) if threshold is None else st.first_reach(steps, means, threshold, walls)
    if wall is not None and not math.isfinite(wall):
        wall = None  # a wall time that means nothing (run_folders.WALL_RULE): steps only
    return RunStats(seed, run_dir, np.array(steps), np.array(means), np.array(walls), st.run_score(steps, means), step, wall,
                    os.path.exists(os.path.join(run_dir, "DONE")))


def full_run(run):
    """Whether a run (RunStats or None) counts in the study and the bf16
    rule: finished (DONE) and at least THRESHOLD_STEP steps long."""
    return run is not None and run.done and run.steps[-1] >= THRESHOLD_STEP


def cell_setting(runs):
    """The learner setting (setting_of) the runs of a cell ran with, or the
    settings joined with " / " when they differ."""
    return " / ".join(sorted({setting_of(run_folders.read_learner_settings(r.dir)) for r in runs}))


def cell_statistics(runs, setting=""):
    """Statistics of one cell: runs = [RunStats]. Returns a dict: n, seeds,
    scores, iqm, interval, reached (runs at the threshold), median_step,
    median_wall (None: half the runs or more never reached it), last_step
    (the shortest run's last step), setting (as given: cell_setting's)."""
    scores = [r.score for r in runs]
    point, interval = st.iqm_with_interval([scores])
    return {"n": len(runs), "seeds": [r.seed for r in runs], "scores": scores, "iqm": point, "interval": interval,
            "setting": setting,
            "reached": sum(r.reach_step is not None for r in runs),
            "median_step": st.median_reach([r.reach_step for r in runs]),
            "median_wall": st.median_reach([r.reach_wall for r in runs]),
            "last_step": min(int(r.steps[-1]) for r in runs)}


def fmt_interval(point, interval, digits=0):
    return "%.*f [%.*f, %.*f]" % (digits, point, digits, interval[0], digits, interval[1])


def fmt_minutes(seconds):
    return "—" if seconds is None or not math.isfinite(seconds) else "%.1f min" % (seconds / 60.0)


def fmt_step(step):
    return "—" if step is None else "%dk" % round(step / 1000.0)


def statistics_table(cells, tasks, presets, task_thresholds, title_of):
    """Markdown lines: per task and preset with runs, the learner setting
    they ran with, the IQM of the scores [95% interval], the runs that reach
    the threshold, and the median steps and wall time to it.
    cells = {(task, preset): cell_statistics()}."""
    lines = ["| task | preset | setting | runs | IQM of the last 50k steps [95% CI] | threshold | reached | "
             "median steps to it | median wall time to it |",
             "|---|---|---|---|---|---|---|---|---|"]
    for task in tasks:
        for preset in presets:
            c = cells.get((task, preset))
            if c is None:
                continue
            threshold = task_thresholds.get(task)
            lines.append("| %s | %s | %s | %d | %s | %s | %s | %s | %s |" % (
                title_of(task), preset, c.get("setting") or "—", c["n"], fmt_interval(c["iqm"], c["interval"]),
                "—" if threshold is None else "%d" % threshold,
                "—" if threshold is None else "%d of %d" % (c["reached"], c["n"]),
                fmt_step(c["median_step"]), fmt_minutes(c["median_wall"])))
    return lines


def threshold_lines(task_thresholds, td3_curves, tasks, title_of):
    """The table of thresholds and the rule that made them."""
    lines = ["| task | TD3 paper mean at %dk | threshold |" % (THRESHOLD_STEP // 1000), "|---|---|---|"]
    for task in tasks:
        curve = (td3_curves or {}).get(task)
        if curve is None:
            lines.append("| %s | no published curve | — |" % title_of(task))
            continue
        steps, returns = curve
        idx = int(np.searchsorted(steps, THRESHOLD_STEP, side="right")) - 1
        lines.append("| %s | %.0f | %s |" % (title_of(task), returns.mean(axis=0)[idx],
                                              "%d" % task_thresholds[task] if task in task_thresholds else "—"))
    return lines


# ---------------------------------------------------------------------------
# The settings study
# ---------------------------------------------------------------------------
def setting_of(settings):
    """The study's name of a run's learner setting (the name of the preset in
    SETTING_PRESETS whose SETTING_KEYS it has, compared as typed values;
    settings as read_learner_settings gives them), or the key=value list of
    it when it is neither of the two."""
    texts = tuple(settings.get(k, "?") for k in SETTING_KEYS)
    values = tuple(printed_config.typed_setting(t) for t in texts)
    for preset, name in SETTING_PRESETS:
        if values == tuple(printed_config.preset_learner(preset)[k] for k in SETTING_KEYS):
            return name
    return ", ".join("%s=%s" % kv for kv in zip(SETTING_KEYS, texts))


def collect_study(trees, task_thresholds, tasks=STUDY_TASKS):
    """{(task, preset, setting): [RunStats]} of the finished 300,000-step
    runs of `trees` (folders <task>/<preset>/seed<N>) on the study's tasks
    that differ from the first tree's runs of their task and preset in
    SETTING_KEYS only (so not in precision, nor in an ablation's change); a
    seed found twice in one setting counts once (the first tree's)."""
    found, reference = {}, {}
    for tree in trees:
        for task, presets in run_folders.find_runs(tree).items():
            if task not in tasks:
                continue
            for preset, seeds in presets.items():
                for seed, run_dir in sorted(seeds.items()):
                    settings = run_folders.read_learner_settings(run_dir)
                    base = reference.setdefault((task, preset), settings)
                    if [c for c in run_folders.setting_changes(base, settings)
                            if c.partition("=")[0] not in SETTING_KEYS]:
                        continue
                    run = read_run(seed, run_dir, task_thresholds.get(task))
                    if not full_run(run):
                        continue
                    cell = found.setdefault((task, preset, setting_of(settings)), {})
                    cell.setdefault(seed, run)
    return {key: [cell[s] for s in sorted(cell)] for key, cell in found.items()}


def normalised_scores(runs, td3_curve):
    """Each run's score divided by the TD3 paper curve's mean over the same
    steps; None without a curve."""
    if td3_curve is None:
        return None
    out = []
    for r in runs:
        norm = st.normaliser(td3_curve[0], td3_curve[1], st.score_steps(r.steps))
        if norm is None:
            return None
        out.append(r.score / norm)
    return out


def median_run_minutes(runs):
    """The median of the runs' wall times in minutes, "—" when a run has none (run_folders.WALL_RULE)."""
    walls = [float(r.walls[-1]) for r in runs]
    if not walls or not all(math.isfinite(w) for w in walls):
        return "—"
    return "%.1f" % (float(np.median(walls)) / 60.0)


def update_cost(settings):
    """Multiply-adds of the forward passes of one update, in millions: the
    batch through every critic (observation and action in, one value out)
    and the actor (a mean, and a log-std for a gaussian actor). The
    backward passes cost about twice as much again in both settings, so this
    orders settings as the time of an update does, without the load of the
    machine that the runs' wall times carry. None when config.yaml lacks a
    figure."""
    try:
        hidden = [int(h) for h in settings["hidden"].strip("[]").split(",")]
        obs, act, batch = int(settings["obs_dim"]), int(settings["act_dim"]), int(settings["batch_size"])
        critics = int(settings["num_critics"])
    except (KeyError, ValueError):
        return None
    heads = act * (2 if settings.get("actor_kind") == "gaussian" else 1)

    def macs(inputs, outputs):
        sizes = [inputs] + hidden + [outputs]
        return sum(a * b for a, b in zip(sizes, sizes[1:]))

    return batch * (critics * macs(obs + act, 1) + macs(obs, heads)) / 1e6


def intervals_overlap(a, b):
    """Whether two cells' intervals (dicts with interval = (low, high)) overlap."""
    return a["interval"][0] <= b["interval"][1] and b["interval"][0] <= a["interval"][1]


def decide(a, b):
    """The rule fixed before the runs, for two settings' aggregate results
    a and b (dicts with iqm, interval, cost, name): the higher IQM wins;
    where the intervals overlap, the cheaper (fewer multiply-adds an update)."""
    if intervals_overlap(a, b):
        winner = a if a["cost"] <= b["cost"] else b
        return winner, "the intervals overlap, so the cheaper setting wins (%.1fM against %.1fM multiply-adds " \
            "an update)" % (winner["cost"], (b if winner is a else a)["cost"])
    winner = a if a["iqm"] > b["iqm"] else b
    return winner, "its IQM is higher and the intervals do not overlap"


def study_markdown(study, aggregate, task_thresholds, title_of, figures=()):
    """The study's report lines. study = collect_study(), aggregate =
    study_aggregate() of it."""
    lines = ["# The settings study: opac_mean's network and optimizer", "",
             "Which learner setting `opac_mean` trains with by default. The two candidates are the SAC "
             "paper's (256-256 networks, learning rate 3e-4, batch 256) and the TD3 paper's (400-300, 1e-3, "
             "batch 100), on Walker2d and Hopper, seeds %s, 300,000 steps, fp32, one learner thread. The "
             "baselines are shown at their own papers' settings and at the other one where it ran. Only "
             "finished 300,000-step runs count." % ", ".join(str(s) for s in STUDY_SEEDS), "",
             "The rule, fixed before the runs: the default is the setting whose IQM (of the scores normalised "
             "by the TD3 paper's curve, over both tasks) is higher; where the 95% intervals overlap, the "
             "cheaper setting wins. `opac_median` follows `opac_mean`'s choice.", ""]
    lines += ["## Per task", "",
              "| task | preset | setting | seeds | IQM of the last 50k steps [95% CI] | Table 1 statistic | "
              "reached threshold | median steps to it | median wall time to it | median minutes a run |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for key in sorted(study, key=lambda k: (STUDY_TASKS.index(k[0]), k[1], k[2])):
        task, preset, setting = key
        runs = study[key]
        c = cell_statistics(runs)
        mean_curve = np.mean([r.means[:min(len(x.means) for x in runs)] for r in runs], axis=0)
        lines.append("| %s | %s | %s | %s | %s | %.0f | %d of %d (%s) | %s | %s | %s |" % (
            title_of(task), preset, setting, ", ".join(str(r.seed) for r in runs), fmt_interval(c["iqm"], c["interval"]),
            float(mean_curve.max()), c["reached"], c["n"], "%d" % task_thresholds[task] if task in task_thresholds
            else "—", fmt_step(c["median_step"]), fmt_minutes(c["median_wall"]), median_run_minutes(runs)))
    lines.append("")
    lines += ["## Over both tasks (%s), normalised by the TD3 paper's curve" % " and ".join(
        title_of(t) for t in STUDY_TASKS), ""]
    if len(aggregate) < 2:
        lines += ["Not both settings have finished runs on every study task yet.", ""]
        return lines
    lines += ["| setting | seeds per task | normalised IQM [95% CI] | multiply-adds an update (Walker2d) | "
              "median minutes a run |", "|---|---|---|---|---|"]
    for a in aggregate.values():
        lines.append("| %s | %s | %s | %.1fM | %s |" % (a["name"], " / ".join(str(n) for n in a["seeds"]),
                                                         fmt_interval(a["iqm"], a["interval"], 2), a["cost"],
                                                         a["minutes"]))
    a, b = list(aggregate.values())[:2]
    p, interval = st.probability_of_improvement(b["normed"], a["normed"])
    lines += ["", "Probability that a run with the %s setting scores above one with the %s setting, averaged over "
              "the tasks: %s." % (b["name"], a["name"], fmt_interval(p, interval, 2)), ""]
    per_task = []
    for i, t in enumerate(STUDY_TASKS):
        pt, it = st.probability_of_improvement([b["normed"][i]], [a["normed"][i]])
        per_task.append("%s %s" % (title_of(t), fmt_interval(pt, it, 2)))
    lines += ["Per task: %s." % "; ".join(per_task), ""]
    winner, why = decide(a, b)
    complete = study_complete(aggregate)
    lines += ["**By the rule: %s**, because %s.%s" % (
        winner["name"], why, "" if complete else " The study is not complete (fewer than %d seeds in a cell): "
        "this is the rule applied to the runs so far, not the decision." % len(STUDY_SEEDS)), ""]
    for figure in figures:
        lines += ["![%s](%s)" % (os.path.splitext(figure)[0], figure), ""]
    return lines


def study_complete(aggregate):
    """Whether every setting of the aggregate has all the study's seeds on every task."""
    return all(n >= len(STUDY_SEEDS) for x in aggregate.values() for n in x["seeds"])


def study_aggregate(study, td3_curves):
    """{setting name: dict(name, iqm, interval, normed, minutes, cost,
    seeds)} of opac_mean's settings with finished runs on every study task:
    the IQM of the scores normalised by the TD3 paper's curve over the
    tasks, and what the rule weighs."""
    settings = sorted({s for (t, p, s) in study if p == STUDY_PRESET and s in SETTING_NAMES})
    aggregate = {}
    for setting in settings:
        per_task = [study.get((t, STUDY_PRESET, setting)) for t in STUDY_TASKS]
        if any(r is None for r in per_task):
            continue
        normed = [normalised_scores(r, td3_curves.get(t)) for t, r in zip(STUDY_TASKS, per_task)]
        if any(n is None for n in normed):
            continue
        point, interval = st.iqm_with_interval(normed)
        aggregate[setting] = {"name": setting, "iqm": point, "interval": interval, "normed": normed,
                              "minutes": median_run_minutes([r for runs in per_task for r in runs]),
                              "cost": update_cost(run_folders.read_learner_settings(per_task[0][0].dir)),
                              "seeds": [len(r) for r in per_task]}
    return aggregate


def study_summary_lines(study, aggregate, task_thresholds, title_of, link):
    """The study's outcome in a few lines, for the front README and
    results/README.md (`link`: the path of study.md from there): the setting
    the rule chooses, why, both aggregates, and the time to the threshold of
    Walker2d at that setting. study = collect_study(), aggregate =
    study_aggregate() of it."""
    if len(aggregate) < 2:
        return ["The settings study ([%s](%s)) has no finished runs of both settings on every study task yet."
                % (link, link)]
    a, b = list(aggregate.values())[:2]
    winner, why = decide(a, b)
    loser = b if winner is a else a
    lines = ["`opac_mean`'s network and optimizer, by the settings study ([%s](%s)): **%s**%s. %s." % (
        link, link, winner["name"], "" if study_complete(aggregate) else
        " (the rule applied to the runs so far: the study lacks seeds)", why[0].upper() + why[1:]),
        "IQM of the scores normalised by the TD3 paper's curve, over %s: %s (%s seeds per task) against %s "
        "(%s)." % (" and ".join(title_of(t) for t in STUDY_TASKS), fmt_interval(winner["iqm"], winner["interval"], 2),
                   " / ".join(str(n) for n in winner["seeds"]), fmt_interval(loser["iqm"], loser["interval"], 2),
                   loser["name"])]
    task = STUDY_TASKS[0]
    runs = study.get((task, STUDY_PRESET, winner["name"]))
    threshold = task_thresholds.get(task)
    if runs and threshold is not None:
        c = cell_statistics(runs)
        minutes = [float(r.walls[-1]) / 60.0 for r in runs]
        if all(math.isfinite(m) for m in minutes):
            wall = (" and %s of the runs' own wall time (one learner thread, two runs at a time on a quiet machine; "
                    "the runs took %.0f to %.0f minutes each)" % (fmt_minutes(c["median_wall"]), min(minutes),
                                                                   max(minutes)))
        else:
            wall = " (steps only: these runs' machine was not recorded quiet, so their wall times are not given)"
        lines.append("%s at that setting: %d of %d seeds reach %d by step %s, at a median of %s steps%s." % (
            title_of(task), c["reached"], c["n"], threshold, "{:,}".format(THRESHOLD_STEP),
            fmt_step(c["median_step"]), wall))
    return lines


def plot_study(task, study, path, title_of):
    """One task's study figure: each configuration's mean return over its
    seeds against steps (left) and against the mean wall time (right)."""
    plt = figures.pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(11.0, 4.4), sharey=True)
    cells = sorted(k for k in study if k[0] == task)
    for i, key in enumerate(cells):
        runs = study[key]
        label = "%s, %s (%d)" % (key[1], key[2], len(runs))
        figures.plot_steps_and_wall(left, right, runs, label, "-" if key[1] == STUDY_PRESET else "--", "C%d" % i)
    figures.finish_steps_and_wall(fig, left, right, "wall time (minutes, one learner thread, two runs at a time)",
                                  "average return (mean over seeds)", "%s: the settings study" % title_of(task))
    figures.save_figure(plt, fig, path)


# ---------------------------------------------------------------------------
# The bf16 rule
# ---------------------------------------------------------------------------
# bf16 becomes the default on CPUs that have it only if, over the study's
# five seeds of Walker2d at the chosen setting, its IQM is at least
# BF16_SHARE of fp32's and the two 95% intervals overlap (fixed before the
# bf16 runs).
BF16_SHARE = 0.9
BF16_TASK = "walker2d"


def precision_rule(fp32_runs, bf16_runs):
    """The bf16 rule on one task and preset's runs ([RunStats] each, the
    same seeds in both). Returns a dict: fp32, bf16 (cell_statistics of
    each), share (bf16's IQM over fp32's), overlap (of the intervals),
    complete (every study seed in both), passes (share and overlap, on a
    complete set)."""
    a, b = cell_statistics(fp32_runs), cell_statistics(bf16_runs)
    share = b["iqm"] / a["iqm"] if a["iqm"] > 0 else float("nan")
    overlap = intervals_overlap(a, b)
    complete = all(set(STUDY_SEEDS) <= set(c["seeds"]) for c in (a, b))
    return {"fp32": a, "bf16": b, "share": share, "overlap": overlap, "complete": complete,
            "passes": complete and overlap and share >= BF16_SHARE}


def precision_rule_line(rule, task, preset, setting, title_of, variant=""):
    """One sentence: the rule's figures and its outcome for a cell of bf16
    runs (`variant`: what else they keep in fp32, "" for plain bf16). Only
    the study preset on BF16_TASK decides the default; another cell says
    whether it meets the rule's figures."""
    a, b = rule["fp32"], rule["bf16"]
    what = "bf16" + (" (%s)" % variant if variant else "")
    deciding = (task, preset) == (BF16_TASK, STUDY_PRESET)
    if not rule["complete"]:
        outcome = "not decided: the rule needs seeds %s in both precisions" % ", ".join(str(s) for s in STUDY_SEEDS)
    elif not deciding:
        outcome = "%s %s the rule's figures (only %s's `%s` decides the default)" % (
            what, "meets" if rule["passes"] else "does not meet", title_of(BF16_TASK), STUDY_PRESET)
    elif rule["passes"]:
        outcome = "%s passes, so it becomes the default on CPUs that have it" % what
    else:
        outcome = "%s fails (%s)%s" % (what, " and ".join(
            why for why, bad in (("its IQM is below %d%% of fp32's" % round(BF16_SHARE * 100), rule["share"] < BF16_SHARE),
                                 ("the intervals do not overlap", not rule["overlap"])) if bad),
            "" if variant else ", so plain bf16 does not become the default")
    return "%s, `%s` (%s), seeds %s: %s IQM %s is %.0f%% of fp32's %s; the intervals %s. Outcome: %s." % (
        title_of(task), preset, setting, ", ".join(str(s) for s in b["seeds"]), what,
        fmt_interval(b["iqm"], b["interval"]), 100.0 * rule["share"], fmt_interval(a["iqm"], a["interval"]),
        "overlap" if rule["overlap"] else "do not overlap", outcome)


def bf16_default(rules):
    """The sentence on the default precision from the deciding cell's rules
    [(variant, rule)] (plain bf16 first, "" as its variant): the first
    passing one becomes the default; fp32 stays while none has; None while a
    rule lacks seeds and none passed."""
    passing = [v for v, r in rules if r["passes"]]
    if passing:
        return "So the default precision on CPUs with bf16 is bf16%s." % (
            " (%s)" % passing[0] if passing[0] else "")
    if all(r["complete"] for _, r in rules):
        return "So fp32 stays the default precision."
    return None


# ---------------------------------------------------------------------------
# The default launch, timed (time_default_launch.py)
# ---------------------------------------------------------------------------
# The goal: Walker2d reaches 3000 by step 300,000 on at least GOAL_REACHING
# of the five study seeds, at a median of at most GOAL_MINUTES from
# roslaunch, one launch alone on the machine with the default settings.
GOAL_REACHING = 4
GOAL_MINUTES = 10.0
LAUNCH_TIMING_FILE = "launch_timing.yaml"


def read_launch_timings(root, preset=STUDY_PRESET):
    """{seed: {field: text}} of the launch_timing.yaml files under
    root/walker2d/<preset>/seed<N>/ (flat "key: value" lines, quotes
    dropped); {} without any."""
    timings = {}
    cell = os.path.join(root, "walker2d", preset)
    if not os.path.isdir(cell):
        return timings
    for name in sorted(os.listdir(cell)):
        path = os.path.join(cell, name, LAUNCH_TIMING_FILE)
        if not name.startswith("seed") or not name[4:].isdigit() or not os.path.exists(path):
            continue
        with open(path) as f:
            fields = dict(line.split(": ", 1) for line in f.read().splitlines() if ": " in line)
        timings[int(name[4:])] = {k: v.strip('"') for k, v in fields.items()}
    return timings


def launch_timing_sets(root, preset=STUDY_PRESET):
    """The folders of the timed sets of `preset` under `root`, in order:
    `root` itself when it holds walker2d/<preset>/ (one set), else each
    sub-folder that does (a set per time-launch --out, sorted by name); []
    without any."""
    def is_set(path):
        return os.path.isdir(os.path.join(path, "walker2d", preset))
    if not root or not os.path.isdir(root):
        return []
    if is_set(root):
        return [root]
    return [os.path.join(root, n) for n in sorted(os.listdir(root)) if is_set(os.path.join(root, n))]


GOAL_TEXT = "at least %d of the %d seeds %s at 3000, at a median of at most %.0f minutes" % (
    GOAL_REACHING, len(STUDY_SEEDS), ", ".join(str(s) for s in STUDY_SEEDS), GOAL_MINUTES)


def launch_goal(timings):
    """(missing, short, median) of a timed set against the goal: the study
    seeds not timed; when none is missing, what falls short (plain phrases,
    [] when the goal is met); the median minutes over the study seeds (None
    when it is no time)."""
    missing = [s for s in STUDY_SEEDS if s not in timings]
    if missing:
        return missing, [], None
    minutes = [float(timings[s]["launch_s"]) / 60.0 if timings[s].get("reached") == "true" else None
               for s in STUDY_SEEDS]
    reached = sum(m is not None for m in minutes)
    median = st.median_reach(minutes)
    short = [why for why, bad in (("%d of %d reach it" % (reached, len(STUDY_SEEDS)), reached < GOAL_REACHING),
                                  ("the median is %s" % ("not a time" if median is None else "%.2f min" % median),
                                   median is None or median > GOAL_MINUTES)) if bad]
    return [], short, median


def launch_sets_line(sets):
    """One line over several timed sets [(source, timings)]: in how many
    the goal holds, and the spread of their medians; None for fewer than
    two measured sets."""
    goals = [(source, launch_goal(t)) for source, t in sets]
    measured = [(source, goal) for source, goal in goals if not goal[0]]
    if len(measured) < 2:
        return None
    met = ["`%s`" % source for source, (_, short, _) in measured if not short]
    medians = [m for _, (_, _, m) in measured if m is not None]
    spread = "" if not medians else "; their medians range from %.2f to %.2f min" % (min(medians), max(medians))
    return "Over the %d timed sets, the goal is met in %d%s%s." % (
        len(measured), len(met), " (%s)" % ", ".join(met) if met else "", spread)


def precision_of_settings(settings):
    """A run's precision variant and threads from its learner settings
    (run_folders.read_learner_settings): "bf16_fp32_edges, 2 threads"."""
    precision = settings.get("precision", "fp32")  # the runs from before the setting were all fp32
    if precision == "bf16":
        first = settings.get("bf16_fp32_first_layer") == "true"
        output = settings.get("bf16_fp32_critic_output") == "true"
        precision = ("bf16_fp32_edges" if first and output else "bf16_fp32_first_layer" if first
                     else "bf16_fp32_critic_output" if output else "bf16")
    threads = settings.get("threads", "?")
    return "%s, %s thread%s" % (precision, threads, "" if threads == "1" else "s")


def launch_sets_table(sets, details):
    """The timed sets of the default launch as a short table: a row per set
    [(source, timings)], with when it ran, the seeds at 3000, the median
    minutes from roslaunch to it, whether the goal holds, the runs'
    precision and threads and the CPU; `details` links the per-seed lines."""
    if not sets:
        return []
    lines = ["The default launch, timed (`./opac time-launch`: `roslaunch opac train_walker.launch seed:=S` for the "
             "seeds %s, one at a time, alone on the machine; the goal: %s; per seed: [%s](%s)):" % (
                 ", ".join(str(s) for s in STUDY_SEEDS), GOAL_TEXT, details[0], details[1]), "",
             "| set | date | seeds at 3000 by step 300,000 | median minutes to 3000 | goal | precision, threads | CPU |",
             "|---|---|---|---|---|---|---|"]
    for source, timings in sets:
        if not timings:
            continue
        seeds = sorted(timings)
        dates = sorted(timings[s]["date"].split()[0] for s in seeds if timings[s].get("date"))
        missing, short, median = launch_goal(timings)
        reached = sum(timings[s].get("reached") == "true" for s in seeds)
        goal = "not measured" if missing else "met" if not short else "not met"
        first = timings[seeds[0]]
        run_dir = os.path.join(source, "walker2d", STUDY_PRESET, "seed%d" % seeds[0])
        lines.append("| [%s](%s) | %s | %d of %d | %s | %s | %s | %s |" % (
            os.path.basename(os.path.normpath(source)), source, dates[0] if dates else "?", reached, len(seeds),
            "—" if median is None else "%.2f" % median, goal,
            precision_of_settings(run_folders.read_learner_settings(run_dir)) if os.path.isdir(run_dir) else "?",
            first.get("machine", "?")))
    return lines


def launch_timing_lines(timings, source):
    """The timed default launches in a few lines: per seed its time from
    roslaunch to the first evaluation at the threshold (in minutes to two
    places, since the goal's bound is a round number), the median (a seed
    that did not reach it counts as later than every one that did), and
    whether the goal holds, said plainly. timings = read_launch_timings()."""
    if not timings:
        return []
    seeds = sorted(timings)
    first = timings[seeds[0]]
    per_seed, minutes = [], []
    for seed in seeds:
        t = timings[seed]
        reached = t.get("reached") == "true"
        launch_min = float(t["launch_s"]) / 60.0
        minutes.append(launch_min if reached else None)
        per_seed.append("%d: %s" % (seed, "%.2f min (step %s)" % (launch_min, fmt_step(int(t["step"]))) if reached
                                    else "not by step %s (stopped after %.2f min)" % (
                                        "{:,}".format(int(t["step_budget"])), launch_min)))
    n_reached = sum(m is not None for m in minutes)
    median = st.median_reach(minutes)
    dates = sorted(timings[s]["date"] for s in seeds if timings[s].get("date"))
    when = "" if not dates else ", on %s" % dates[0] if len(dates) == 1 else ", from %s to %s" % (dates[0], dates[-1])
    lines = ["The default launch, timed (`./opac time-launch`: `roslaunch opac train_walker.launch seed:=S`, one at "
             "a time, alone on %s%s; code %s; folders under `%s`): %d of %d seeds reach %s by step %s; median time "
             "from roslaunch to the first evaluation at %s: %s. Per seed: %s." % (
                 first.get("machine", "this machine"), when, first.get("code_version", "?"), source, n_reached,
                 len(seeds),
                 first.get("threshold", "?"), "{:,}".format(int(first.get("step_budget", THRESHOLD_STEP))),
                 first.get("threshold", "?"), "—" if median is None else "%.2f min" % median, "; ".join(per_seed))]
    missing, short, _ = launch_goal(timings)
    if missing:
        lines.append("The goal (%s) is not measured yet: seeds %s were not timed." % (
            GOAL_TEXT, ", ".join(str(s) for s in missing)))
    else:
        lines.append("The goal (%s): %s." % (GOAL_TEXT, "met" if not short else "not met: " + " and ".join(short)))
    return lines
