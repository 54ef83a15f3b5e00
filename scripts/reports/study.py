"""study.md and <task>_study.png: the settings study (run_statistics:
collect_study, study_aggregate, study_markdown, plot_study) of the trees
--study names, which decides opac_mean's default network and optimizer.
Reads the runs through run_statistics, which reads them through
run_folders (eval.csv, DONE, config.yaml)."""
import os
import sys

import run_statistics as rs
from reports.markdown import write_text
from reports.tasks_presets import task_title


def write_study(args, td3, task_thresholds):
    """study.md and <task>_study.png of the settings study. Returns the
    study (rs.collect_study) and its aggregate (rs.study_aggregate), both {}
    without finished runs."""
    study = rs.collect_study(args.study, task_thresholds)
    if not study:
        print("plot_results: no finished study runs under %s" % ", ".join(args.study), file=sys.stderr)
        return {}, {}
    aggregate = rs.study_aggregate(study, td3 or {})
    figures = []
    if not args.no_plots:
        for task in rs.STUDY_TASKS:
            if any(k[0] == task for k in study):
                name = "%s_study.png" % task
                rs.plot_study(task, study, os.path.join(args.out, name), task_title)
                figures.append(name)
    lines = rs.study_markdown(study, aggregate, task_thresholds, task_title, figures)
    lines.insert(2, "Runs: %s." % ", ".join("`%s`" % t for t in args.study))
    lines.insert(3, "")
    write_text(os.path.join(args.out, "study.md"), "\n".join(lines) + "\n")
    return study, aggregate
