"""A cell's seeds summarised (a cell: the runs of one task and preset): the
across-seed mean and population std at each evaluation step common to all
seeds, the paper's Table 1 statistic and the final return (summarize), and
the same of values.csv's bias, estimate and return (summarize_values).
Pure: takes what run_folders.load_cell and load_values_cell read. Needs
only numpy."""
import numpy as np

# The number of last evaluations whose bias the value-bias tables average.
BIAS_WINDOW = 10


def summarize(curves):
    """Summary of one cell. `curves` = {seed: (steps, means)}, one evaluation
    curve per seed. Only the steps present in every seed count.

    Returns a dict:
      seeds, n_seeds          the seeds (sorted) and their number
      steps, mean, std        the common steps and, at each, the across-seed
                              mean and population std (numpy arrays)
      best_step, best_mean, best_std     the maximum of the mean curve (first
                              one if tied) and the std there (the paper's Table 1)
      final_step, final_mean, final_std  the last common step
      seed_last_steps         {seed: last step of that seed}
      values                  the values at the common steps, [seed, step] in
                              the order of seeds (numpy array)
      truncated               True if some seed has points outside the common steps
      dropped                 {seed: number of its points left out}
    best_* and final_* are None when there are no seeds or no common step."""
    seeds = sorted(curves)
    result = {
        "seeds": seeds, "n_seeds": len(seeds),
        "steps": np.zeros(0, dtype=np.int64), "mean": np.zeros(0), "std": np.zeros(0),
        "values": np.zeros((len(seeds), 0)), "best_step": None, "best_mean": None, "best_std": None,
        "final_step": None, "final_mean": None, "final_std": None,
        "seed_last_steps": {}, "truncated": False, "dropped": {},
    }
    if not seeds:
        return result
    tables = {}
    for seed in seeds:
        steps, means = curves[seed]
        if len(steps) != len(means):
            raise ValueError("seed %s: %d steps but %d values" % (seed, len(steps), len(means)))
        tables[seed] = dict(zip((int(s) for s in steps), (float(v) for v in means)))
        result["seed_last_steps"][seed] = max(tables[seed]) if tables[seed] else None
    common = set(tables[seeds[0]])
    for seed in seeds[1:]:
        common &= set(tables[seed])
    common = sorted(common)
    result["dropped"] = {seed: len(tables[seed]) - len(common) for seed in seeds}
    result["truncated"] = any(result["dropped"].values())
    if not common:
        return result
    values = np.array([[tables[seed][s] for s in common] for seed in seeds], dtype=np.float64)
    mean = values.mean(axis=0)
    std = values.std(axis=0)  # population std, ddof=0, as the paper and numpy
    best = int(np.argmax(mean))
    result.update({
        "steps": np.array(common, dtype=np.int64), "mean": mean, "std": std, "values": values,
        "best_step": common[best], "best_mean": float(mean[best]), "best_std": float(std[best]),
        "final_step": common[-1], "final_mean": float(mean[-1]), "final_std": float(std[-1]),
    })
    return result


def summarize_values(values, window=BIAS_WINDOW):
    """Value-bias summary of one cell. `values` = {seed: (steps, columns)}
    (load_values_cell's). Only the steps present in every seed count, as in
    summarize.

    Returns a dict:
      seeds, n_seeds, steps   as summarize's (steps: the common steps)
      bias, estimate, return  summarize() of each column (mean, std over seeds
                              at each common step; final_mean, final_std at
                              the last one)
      final_step              the last common step (None: no common step)
      recent_n                the number of last common evaluations averaged
                              (window, or fewer when there are fewer)
      recent_mean, recent_std each seed's mean bias over those evaluations,
                              mean and population std over seeds (None
                              without a common step)
      truncated, seed_last_steps  as summarize's"""
    result = {name: summarize({seed: (steps, columns[name]) for seed, (steps, columns) in values.items()})
              for name in ("bias", "estimate", "return")}
    bias = result["bias"]
    result.update({"seeds": bias["seeds"], "n_seeds": bias["n_seeds"], "steps": bias["steps"],
                   "final_step": bias["final_step"], "truncated": bias["truncated"],
                   "seed_last_steps": bias["seed_last_steps"], "recent_n": 0, "recent_mean": None,
                   "recent_std": None})
    if bias["final_step"] is not None:
        per_seed = bias["values"][:, -window:].mean(axis=1)
        result.update({"recent_n": int(min(window, len(bias["steps"]))), "recent_mean": float(per_seed.mean()),
                       "recent_std": float(per_seed.std())})
    return result
