#!/usr/bin/python3
"""Statistics of runs that carry: interquartile means, stratified bootstrap
intervals, probabilities of improvement and times to a threshold.

The methods are those of Agarwal, Schwarzer, Castro, Courville and
Bellemare, "Deep Reinforcement Learning at the Edge of the Statistical
Precipice" (NeurIPS 2021), written here with numpy and scipy:

  score of a run          the mean evaluation return over the run's last
                          SCORE_WINDOW steps (the evaluations at steps
                          > last step - SCORE_WINDOW: ten at the paper's
                          5,000-step interval)
  IQM                     the interquartile mean of the runs' scores: the
                          mean of the middle 50% (scipy.stats.trim_mean with
                          0.25 cut at each end), robust to one stalled or one
                          lucky seed, and less noisy than the median
  stratified bootstrap    resample the runs with replacement within each task
                          (the stratum), recompute the statistic; the 95%
                          interval is the 2.5th and 97.5th percentiles of
                          BOOTSTRAP_RESAMPLES resamples, drawn from a
                          generator with a fixed seed so that the same runs
                          give the same table
  probability of          P(X > Y) for a run X of one configuration and a run
  improvement             Y of another on the same task (ties count one half:
                          the Mann-Whitney U statistic over n*m), averaged over
                          tasks
  normalised score        a task's score divided by the TD3 paper's mean curve
                          over the same steps, so that tasks can be aggregated
  steps to threshold      the first evaluation step whose mean return reaches
                          the threshold, and the run's wall time there

Every function here is pure: arrays in, numbers out.
"""
import math

import numpy as np
from scipy import stats

SCORE_WINDOW = 50000
BOOTSTRAP_RESAMPLES = 10000
BOOTSTRAP_SEED = 20211206  # fixed: the same runs give the same intervals
CONFIDENCE = 0.95


def run_score(steps, returns, window=SCORE_WINDOW):
    """Mean of `returns` at the steps after (last step - window); None
    without an evaluation."""
    steps = np.asarray(steps)
    returns = np.asarray(returns, dtype=np.float64)
    if not len(steps):
        return None
    return float(returns[steps > steps[-1] - window].mean())


def score_steps(steps, window=SCORE_WINDOW):
    """The steps run_score averages over."""
    steps = np.asarray(steps)
    return steps[steps > steps[-1] - window] if len(steps) else steps


def iqm(scores):
    """Interquartile mean: the mean of the middle half (25% cut at each end,
    scipy's trim_mean: with n scores, int(0.25 n) are cut at each end)."""
    scores = np.asarray(scores, dtype=np.float64).ravel()
    if not len(scores):
        raise ValueError("iqm of no scores")
    return float(stats.trim_mean(scores, 0.25))


def _strata(scores_by_task):
    strata = [np.asarray(s, dtype=np.float64).ravel() for s in scores_by_task]
    if not strata or any(len(s) == 0 for s in strata):
        raise ValueError("every task needs at least one run")
    return strata


def stratified_bootstrap(statistic, samples_by_task, resamples=BOOTSTRAP_RESAMPLES, seed=BOOTSTRAP_SEED):
    """The bootstrap distribution of `statistic`, an array of `resamples`
    values. `samples_by_task` is a list over tasks of tuples of arrays (one
    array per configuration: its runs on that task). Each resample draws,
    within each task and each configuration, as many runs as it has, with
    replacement. statistic() is given every resample at once, in the same
    structure with each array replaced by a (resamples, runs) matrix, one
    resample a row, and returns one value per row."""
    rng = np.random.default_rng(seed)
    drawn = []
    for task in samples_by_task:
        arrays = tuple(np.asarray(a, dtype=np.float64).ravel() for a in task)
        drawn.append(tuple(a[rng.integers(0, len(a), (resamples, len(a)))] for a in arrays))
    return np.asarray(statistic(drawn), dtype=np.float64)


def percentile_interval(distribution, confidence=CONFIDENCE):
    """The (lower, upper) percentile interval of a bootstrap distribution."""
    tail = (1.0 - confidence) / 2.0 * 100.0
    lo, hi = np.percentile(distribution, [tail, 100.0 - tail])
    return float(lo), float(hi)


def iqm_with_interval(scores_by_task, resamples=BOOTSTRAP_RESAMPLES, seed=BOOTSTRAP_SEED):
    """IQM over every run of every task (scores already comparable across
    tasks: one task, or normalised), with its stratified bootstrap interval.
    Returns (iqm, (lower, upper))."""
    strata = _strata(scores_by_task)
    point = iqm(np.concatenate(strata))
    dist = stratified_bootstrap(lambda d: stats.trim_mean(np.hstack([t[0] for t in d]), 0.25, axis=1),
                                [(s,) for s in strata], resamples, seed)
    return point, percentile_interval(dist)


def probability_greater(x, y):
    """P(X > Y) + P(X = Y) / 2 for X drawn from x and Y from y: the
    Mann-Whitney U statistic of x over n * m. x and y may be matrices of
    rows of runs (one resample a row): then one probability per row."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if not x.size or not y.size:
        raise ValueError("probability of improvement needs runs on both sides")
    x, y = x[..., :, None], y[..., None, :]
    u = (x > y).sum(axis=(-2, -1)) + 0.5 * (x == y).sum(axis=(-2, -1))
    return u / (x.shape[-2] * y.shape[-1])


def probability_of_improvement(x_by_task, y_by_task, resamples=BOOTSTRAP_RESAMPLES, seed=BOOTSTRAP_SEED):
    """The average over tasks of P(X > Y), X a run of the first configuration
    and Y of the second on that task, with its stratified bootstrap interval.
    Returns (probability, (lower, upper))."""
    xs, ys = _strata(x_by_task), _strata(y_by_task)
    if len(xs) != len(ys):
        raise ValueError("both configurations need the same tasks")

    def statistic(drawn):
        return np.mean([probability_greater(x, y) for x, y in drawn], axis=0)

    point = float(statistic(list(zip(xs, ys))))
    return point, percentile_interval(stratified_bootstrap(statistic, list(zip(xs, ys)), resamples, seed))


def normaliser(reference_steps, reference_returns, steps):
    """The reference curve's mean (over its seeds, then over `steps`) at the
    given steps, each taken at the last reference point at or before it.
    None when a step lies before the curve or the mean is not positive."""
    reference_steps = np.asarray(reference_steps)
    mean = np.atleast_2d(np.asarray(reference_returns, dtype=np.float64)).mean(axis=0)
    idx = np.searchsorted(reference_steps, np.asarray(steps), side="right") - 1
    if not len(idx) or (idx < 0).any():
        return None
    value = float(mean[idx].mean())
    return value if value > 0 else None


def first_reach(steps, returns, threshold, walls=None):
    """(step, wall) of the first evaluation whose return is >= threshold;
    (None, None) if none is. wall is None without `walls`."""
    returns = np.asarray(returns, dtype=np.float64)
    hits = np.nonzero(returns >= threshold)[0]
    if not len(hits):
        return None, None
    i = int(hits[0])
    return int(np.asarray(steps)[i]), (None if walls is None else float(np.asarray(walls)[i]))


def median_reach(values):
    """The median of per-run times to a threshold, where a run that never
    reached it (None) counts as later than every run that did. None when at
    least half the runs never reached it (the median is then not a time)."""
    if not values:
        return None
    ordered = sorted(values, key=lambda v: math.inf if v is None else v)
    n = len(ordered)
    lo, hi = ordered[(n - 1) // 2], ordered[n // 2]
    if lo is None or hi is None:
        return None
    return (lo + hi) / 2.0


def round_down(value, unit):
    """`value` rounded down to a multiple of `unit`."""
    return math.floor(value / unit) * unit
