#!/usr/bin/python3
"""Tests of scripts/plot_results.py: the summariser on hand-made eval.csv
and values.csv files whose answers are known, the TD3 curve look-up, the
Markdown report, and that the PNGs are written. Plain unittest (catkin_add_nosetests runs it)."""
import contextlib
import io
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

sys.dont_write_bytecode = True  # leave no __pycache__ in scripts/
SCRIPTS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scripts")
sys.path.insert(0, SCRIPTS)

import numpy as np  # noqa: E402

import plot_results as pr  # noqa: E402
import run_statistics as rs  # noqa: E402
from reports import (ablations, cell_summary, markdown, precision, published, results_index,  # noqa: E402
                     run_folders, sale_study, summary)
from reports.tasks_presets import task_title  # noqa: E402

REPO = os.path.dirname(SCRIPTS)
REFERENCE_CURVES = os.path.join(REPO, "data", "td3_paper_curves")


def write_eval(root, task, preset, seed, rows, done=True, wall_per_step=0.5, load=1.0):
    """rows: [(step, mean)]; writes eval.csv as opac_train does (and DONE),
    with wall_s = wall_per_step * step and the machine's load per core
    (`load`; None: the column of runs before it was recorded is left out)."""
    d = os.path.join(root, task, preset, "seed%d" % seed)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "eval.csv"), "w") as f:
        f.write("step,mean,std,min,max,wall_s%s\n" % ("" if load is None else ",load_per_core"))
        for step, mean in rows:
            f.write("%d,%r,0,%r,%r,%r%s\n" % (step, float(mean), float(mean), float(mean), wall_per_step * step,
                                               "" if load is None else ",%r" % load))
    if done:
        with open(os.path.join(d, "DONE"), "w") as f:
            f.write("%d\n" % (rows[-1][0] if rows else 0))
    return d


def write_values(root, task, preset, seed, rows, tail=""):
    """rows: [(step, estimate, return)]; writes values.csv as opac_train does
    (10 significant digits, bias = estimate - return, nan printed as nan),
    then `tail` verbatim."""
    d = os.path.join(root, task, preset, "seed%d" % seed)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "values.csv"), "w") as f:
        f.write("step,estimate,return,bias,critic_std,alpha,entropy\n")
        for step, estimate, ret in rows:
            f.write("%d,%s\n" % (step, ",".join("%.10g" % v for v in (estimate, ret, estimate - ret, 1.5, 0.2, -3.0))))
        f.write(tail)
    return os.path.join(d, "values.csv")


class TempDirTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="test_plot_results_")
        self.runs = os.path.join(self.tmp, "runs")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def main_output(self, args):
        """plot_results.main(args) with its output captured: (exit code,
        what it printed, what it wrote to stderr)."""
        with contextlib.redirect_stdout(io.StringIO()) as printed, contextlib.redirect_stderr(io.StringIO()) as err:
            rc = pr.main(args)
        return rc, printed.getvalue(), err.getvalue()

    def cell(self, task="hopper", preset="sac"):
        runs = run_folders.find_runs(self.runs)
        curves, _, notes = run_folders.load_cell(runs[task][preset])
        return cell_summary.summarize(curves), notes


class SummarizeTest(TempDirTest):
    def test_two_seeds_max_and_final(self):
        write_eval(self.runs, "hopper", "sac", 0, [(1, 1), (2, 3), (3, 2)])
        write_eval(self.runs, "hopper", "sac", 1, [(1, 3), (2, 5), (3, 0)])
        s, _ = self.cell()
        self.assertEqual(s["n_seeds"], 2)
        self.assertEqual(s["seeds"], [0, 1])
        self.assertEqual(list(s["steps"]), [1, 2, 3])
        np.testing.assert_allclose(s["mean"], [2, 4, 1])
        np.testing.assert_allclose(s["std"], [1, 1, 1])  # population std of (1,3), (3,5), (2,0)
        self.assertEqual(s["best_step"], 2)
        self.assertAlmostEqual(s["best_mean"], 4.0)
        self.assertAlmostEqual(s["best_std"], 1.0)
        self.assertEqual(s["final_step"], 3)
        self.assertAlmostEqual(s["final_mean"], 1.0)
        self.assertAlmostEqual(s["final_std"], 1.0)
        self.assertFalse(s["truncated"])

    def test_population_std_at_the_maximum(self):
        # seeds 0, 2, 4 at the best step: mean 2, population std sqrt(8/3), not the sample std 2
        s = cell_summary.summarize({0: ([5, 10], [0, 0]), 1: ([5, 10], [2, 1]), 2: ([5, 10], [4, 0])})
        self.assertEqual(s["best_step"], 5)
        self.assertAlmostEqual(s["best_mean"], 2.0)
        self.assertAlmostEqual(s["best_std"], np.sqrt(8.0 / 3.0))

    def test_ties_take_the_first_maximum(self):
        s = cell_summary.summarize({0: ([1, 2, 3], [1000, 1000, 1000])})
        self.assertEqual(s["best_step"], 1)
        self.assertEqual(s["best_std"], 0.0)

    def test_unequal_lengths_are_truncated_to_common_steps(self):
        write_eval(self.runs, "hopper", "sac", 0, [(1, 1), (2, 3), (3, 2)])
        write_eval(self.runs, "hopper", "sac", 1, [(1, 3), (2, 5)], done=False)
        s, notes = self.cell()
        self.assertTrue(s["truncated"])
        self.assertEqual(list(s["steps"]), [1, 2])
        self.assertEqual(s["final_step"], 2)
        self.assertAlmostEqual(s["final_mean"], 4.0)
        self.assertAlmostEqual(s["final_std"], 1.0)
        self.assertEqual(s["seed_last_steps"], {0: 3, 1: 2})
        self.assertEqual(s["dropped"], {0: 1, 1: 0})
        self.assertTrue(any("seed 1 not finished" in n for n in notes))
        text = summary.summary_markdown({("hopper", "sac"): s}, ["hopper"], ["sac"])
        self.assertIn("truncated to the 2 evaluation steps common to all seeds, up to step 2", text)

    def test_only_steps_in_every_seed_count(self):
        # seed 1 lacks step 2, where seed 0 alone would give the maximum
        s = cell_summary.summarize({0: ([1, 2, 3], [1, 100, 2]), 1: ([1, 3], [1, 4])})
        self.assertEqual(list(s["steps"]), [1, 3])
        self.assertEqual(s["best_step"], 3)
        self.assertAlmostEqual(s["best_mean"], 3.0)
        self.assertTrue(s["truncated"])

    def test_no_common_step_and_no_seed(self):
        s = cell_summary.summarize({0: ([1], [5]), 1: ([2], [6])})
        self.assertIsNone(s["best_mean"])
        self.assertIsNone(s["final_step"])
        self.assertEqual(len(s["steps"]), 0)
        empty = cell_summary.summarize({})
        self.assertEqual(empty["n_seeds"], 0)
        self.assertIsNone(empty["best_mean"])

    def test_duplicate_steps_keep_the_last_value(self):
        d = write_eval(self.runs, "hopper", "sac", 0, [(1, 1), (2, 3), (2, 7), (3, 2)])
        steps, means, info = run_folders.read_eval_csv(os.path.join(d, "eval.csv"))
        self.assertEqual(steps, [1, 2, 3])
        self.assertEqual(means, [1.0, 7.0, 2.0])
        self.assertEqual(info["duplicates"], 1)

    def test_cut_short_last_row_is_skipped(self):
        d = write_eval(self.runs, "hopper", "sac", 0, [(1, 1), (2, 3)])
        with open(os.path.join(d, "eval.csv"), "a") as f:
            f.write("3,4")  # a crash in the middle of a line
        steps, means, info = run_folders.read_eval_csv(os.path.join(d, "eval.csv"))
        self.assertEqual(steps, [1, 2])
        self.assertEqual(info["bad_rows"], 1)

    def test_find_runs(self):
        write_eval(self.runs, "hopper", "sac", 0, [(1, 1)])
        write_eval(self.runs, "hopper", "sac", 200, [(1, 1)])
        write_eval(self.runs, "walker2d", "td3", 872, [(1, 1)])
        os.makedirs(os.path.join(self.runs, "hopper", "sac", "not_a_seed"))
        runs = run_folders.find_runs(self.runs)
        self.assertEqual(sorted(runs), ["hopper", "walker2d"])
        self.assertEqual(sorted(runs["hopper"]["sac"]), [0, 200])
        self.assertEqual(list(runs["walker2d"]["td3"]), [872])


class ReadValuesTest(TempDirTest):
    def write(self, text):
        path = os.path.join(self.tmp, "values.csv")
        with open(path, "w") as f:
            f.write(text)
        return path

    def test_columns_and_nan_rows(self):
        path = self.write("step,estimate,return,bias,critic_std,alpha,entropy\n"
                          "1000,12.5,10,2.5,0.25,0.2,-3\n"
                          "2000,nan,nan,nan,nan,0.1,nan\n"
                          "3000,-nan,4,-nan,0.5,0,nan\n"
                          "4000,7.25,8,-0.75,0.125,0,nan\n")
        steps, cols = run_folders.read_values_csv(path)
        self.assertEqual(steps.tolist(), [1000, 2000, 3000, 4000])
        self.assertEqual(sorted(cols), sorted(run_folders.VALUE_COLUMNS[1:]))
        np.testing.assert_array_equal(cols["estimate"], [12.5, np.nan, np.nan, 7.25])
        np.testing.assert_array_equal(cols["return"], [10, np.nan, 4, 8])
        np.testing.assert_array_equal(cols["bias"], [2.5, np.nan, np.nan, -0.75])
        np.testing.assert_array_equal(cols["alpha"], [0.2, 0.1, 0, 0])
        np.testing.assert_array_equal(cols["entropy"], [-3, np.nan, np.nan, np.nan])

    def test_truncated_last_line_is_dropped(self):
        rows = [(1000, 5, 4), (2000, 6, 4)]
        path = write_values(self.runs, "hopper", "sac", 0, rows, tail="3000,7.1,")
        steps, cols = run_folders.read_values_csv(path)
        self.assertEqual(steps.tolist(), [1000, 2000])
        np.testing.assert_allclose(cols["bias"], [1, 2])
        # cut after a whole number of fields: the last one may be cut short, dropped too
        path = write_values(self.runs, "hopper", "sac", 0, rows, tail="3000,7.1,4,3.1,1.5,0.2,-3.0")
        self.assertEqual(run_folders.read_values_csv(path)[0].tolist(), [1000, 2000])

    def test_malformed_row_is_an_error_with_path_and_line(self):
        header = "step,estimate,return,bias,critic_std,alpha,entropy\n"
        good = "1000,5,4,1,1.5,0.2,-3\n"
        for bad in ("2000,5,x,1,1.5,0.2,-3\n", "2000,5,4\n", "2000,5,4,1,1.5,0.2,-3,9\n",
                    "2000.5,5,4,1,1.5,0.2,-3\n", "nan,5,4,1,1.5,0.2,-3\n"):
            path = self.write(header + good + bad + good.replace("1000", "3000"))
            with self.assertRaises(ValueError) as caught:
                run_folders.read_values_csv(path)
            self.assertIn("%s:3:" % path, str(caught.exception), bad)
        # a short last row with its newline was not cut by a crash: an error too
        path = self.write(header + good + "2000,5,4\n")
        with self.assertRaises(ValueError):
            run_folders.read_values_csv(path)
        with self.assertRaises(ValueError):
            run_folders.read_values_csv(self.write("step,mean,std\n1,2,3\n"))  # not a values.csv

    def test_missing_empty_and_header_only_files_have_no_rows(self):
        for path in (os.path.join(self.tmp, "absent.csv"), self.write(""),
                     self.write("step,estimate,return,bias,critic_std,alpha,entropy\n")):
            steps, cols = run_folders.read_values_csv(path)
            self.assertEqual(len(steps), 0, path)
            self.assertEqual(sorted(cols), sorted(run_folders.VALUE_COLUMNS[1:]))
            self.assertTrue(all(len(c) == 0 for c in cols.values()))

    def test_duplicate_steps_keep_the_last_row(self):
        path = write_values(self.runs, "hopper", "sac", 0, [(1000, 5, 4), (2000, 6, 4), (2000, 9, 4), (3000, 1, 1)])
        steps, cols = run_folders.read_values_csv(path)
        self.assertEqual(steps.tolist(), [1000, 2000, 3000])
        np.testing.assert_allclose(cols["estimate"], [5, 9, 1])


class ValueBiasTest(TempDirTest):
    def values(self, task="hopper", preset="sac"):
        cell, notes = run_folders.load_values_cell(run_folders.find_runs(self.runs)[task][preset])
        return cell_summary.summarize_values(cell), notes

    def test_bias_at_the_last_shared_step(self):
        # seed 0 bias 10 and seed 1 bias 20 at step 2000, the last step both have
        write_values(self.runs, "hopper", "sac", 0, [(1000, 4, 2), (2000, 110, 100), (3000, 0, 50)])
        write_values(self.runs, "hopper", "sac", 1, [(1000, 6, 2), (2000, 140, 120)])
        v, _ = self.values()
        self.assertEqual(v["n_seeds"], 2)
        self.assertEqual(v["final_step"], 2000)
        self.assertEqual(list(v["steps"]), [1000, 2000])
        self.assertTrue(v["truncated"])
        self.assertAlmostEqual(v["bias"]["final_mean"], 15.0)
        self.assertAlmostEqual(v["bias"]["final_std"], 5.0)
        self.assertAlmostEqual(v["estimate"]["final_mean"], 125.0)
        self.assertAlmostEqual(v["estimate"]["final_std"], 15.0)
        self.assertAlmostEqual(v["return"]["final_mean"], 110.0)
        self.assertAlmostEqual(v["return"]["final_std"], 10.0)
        np.testing.assert_allclose(v["bias"]["mean"], [3, 15])
        # fewer than 10 common evaluations: all of them; seed means 6 and 12
        self.assertEqual(v["recent_n"], 2)
        self.assertAlmostEqual(v["recent_mean"], 9.0)
        self.assertAlmostEqual(v["recent_std"], 3.0)

    def test_mean_bias_over_the_last_10_evaluations(self):
        # 12 evaluations; bias k for seed 0 and 3k for seed 1 at the k-th (k = 0..11):
        # the last 10 are k = 2..11, mean 6.5 and 19.5
        write_values(self.runs, "hopper", "sac", 0, [(1000 * (k + 1), k, 0) for k in range(12)])
        write_values(self.runs, "hopper", "sac", 1, [(1000 * (k + 1), 100 + 3 * k, 100) for k in range(12)])
        v, _ = self.values()
        self.assertEqual(v["recent_n"], 10)
        self.assertAlmostEqual(v["recent_mean"], 13.0)
        self.assertAlmostEqual(v["recent_std"], 6.5)
        self.assertEqual(v["final_step"], 12000)
        self.assertAlmostEqual(v["bias"]["final_mean"], 22.0)  # 11 and 33

    def test_nan_rows_and_seeds_without_values_are_left_out(self):
        write_values(self.runs, "hopper", "sac", 0, [(1000, 4, 2), (2000, 8, 2)])
        write_values(self.runs, "hopper", "sac", 1, [(1000, 6, 2), (2000, float("nan"), float("nan"))])
        write_eval(self.runs, "hopper", "sac", 2, [(1000, 1), (2000, 1)])  # an older run: no values.csv
        v, notes = self.values()
        self.assertEqual(v["seeds"], [0, 1])
        self.assertEqual(v["final_step"], 1000)
        self.assertAlmostEqual(v["bias"]["final_mean"], 3.0)
        self.assertAlmostEqual(v["bias"]["final_std"], 1.0)
        self.assertIn("seed 1: 1 values.csv row(s) with nan left out", notes)
        self.assertIn("seed 2 has no values.csv rows, left out", notes)

    def run_main(self, *extra):
        out = os.path.join(self.tmp, "out")
        rc, _, _ = self.main_output(["--runs", self.runs, "--out", out] + list(extra))
        self.assertEqual(rc, 0)
        with open(os.path.join(out, "summary.md")) as f:
            return out, f.read()

    def test_summary_table(self):
        # as test_bias_at_the_last_shared_step: biases 2, 10 and 4, 20
        for seed, (first, last) in enumerate([(4, (110, 100)), (6, (140, 120))]):
            write_eval(self.runs, "hopper", "sac", seed, [(1000, 1), (2000, 2)])
            write_values(self.runs, "hopper", "sac", seed, [(1000, first, 2), (2000,) + last])
        write_eval(self.runs, "hopper", "td3", 0, [(1000, 1)])  # no values: not in the table
        write_eval(self.runs, "walker2d", "sac", 0, [(1000, 1)])  # no values: no subsection
        _, text = self.run_main("--no-plots")
        lines = text.splitlines()
        section = lines[lines.index("## Value bias"):lines.index("## Notes")]
        self.assertEqual(section.count("### Hopper"), 1)
        self.assertNotIn("### Walker2d", section)
        self.assertIn("| preset | seeds | step | bias | estimate | return | bias, last 10 |", section)
        self.assertIn("| SAC (`sac`) | 2 | 2000 | 15.00 +- 5.00 | 125.00 +- 15.00 | 110.00 +- 10.00 | "
                      "9.00 +- 3.00 (last 2) |", section)
        self.assertFalse(any(line.startswith("| TD3") for line in section))
        self.assertFalse(any("_bias.png" in line for line in section))  # --no-plots: no figure to name
        _, text = self.run_main()
        self.assertIn("Figure: `hopper_bias.png`", text)
        self.assertNotIn("walker2d_bias.png", text)

    def test_no_values_no_section(self):
        write_eval(self.runs, "hopper", "sac", 0, [(1000, 1)])
        _, text = self.run_main("--no-plots")
        self.assertNotIn("Value bias", text)


class MarkdownTest(TempDirTest):
    def test_tables_and_missing_cell(self):
        write_eval(self.runs, "hopper", "sac", 0, [(1, 1), (2, 3), (3, 2)])
        write_eval(self.runs, "hopper", "sac", 1, [(1, 3), (2, 5), (3, 0)])
        write_eval(self.runs, "walker2d", "td3", 0, [(1, 10), (2, 20)])
        out = os.path.join(self.tmp, "out")
        rc, printed, _ = self.main_output(["--runs", self.runs, "--out", out, "--no-plots"])
        self.assertEqual(rc, 0)
        with open(os.path.join(out, "summary.md")) as f:
            text = f.read()
        self.assertEqual(printed, text)
        lines = text.splitlines()
        table1 = lines[lines.index("## Maximum average return (the paper's Table 1)") + 2:]
        self.assertEqual(table1[0], "| task | SAC (`sac`) | TD3 (`td3`) |")
        self.assertEqual(table1[2], "| Hopper | 4.00 +- 1.00 (at 2) | %s |" % markdown.MISSING)
        self.assertEqual(table1[3], "| Walker2d | %s | 20.00 +- 0.00 (at 2) |" % markdown.MISSING)
        final = lines[lines.index("## Final average return") + 4:]
        self.assertEqual(final[2], "| Hopper | 1.00 +- 1.00 (n=2, step 3) | %s |" % markdown.MISSING)
        # the paper's Table 1 value of each preset, per task
        self.assertIn("| SAC (`sac`) | 4.00 +- 1.00 (at 2) | 1.00 +- 1.00 | 2 | 3 | 3200.85 +- 373.81 |", text)
        self.assertIn("| TD3 (`td3`) | %s | %s | 0 | %s | 2716.47 +- 16.74 |" % ((markdown.MISSING,) * 3), text)
        self.assertIn("- hopper/td3: no runs", text)

    def test_only_a_quiet_machines_run_gives_a_wall_time(self):
        write_eval(self.runs, "hopper", "sac", 0, [(300, 1), (600, 2)], load=1.2)   # quiet
        write_eval(self.runs, "hopper", "sac", 1, [(300, 1), (600, 2)], load=2.1)   # a busy machine
        write_eval(self.runs, "hopper", "sac", 2, [(300, 1), (600, 2)], load=None)  # not recorded
        runs = run_folders.find_runs(self.runs)
        _, walls, _ = run_folders.load_cell(runs["hopper"]["sac"])
        self.assertEqual(walls, {0: 300.0})
        _, _, info = run_folders.read_eval_csv(os.path.join(self.runs, "hopper", "sac", "seed1", "eval.csv"))
        self.assertEqual(info["load_per_core"], 2.1)
        self.assertFalse(info["quiet"])
        self.assertEqual(info["wall_s"], {})

    def test_wall_time_is_the_mean_over_seeds_at_the_last_evaluation(self):
        # seed 0 ends at step 600 after 60 s per 100 steps = 360 s = 6 min;
        # seed 1 at step 600 after 120 s per 100 steps = 12 min: mean 9 min
        write_eval(self.runs, "hopper", "sac", 0, [(300, 1), (600, 2)], wall_per_step=0.6)
        write_eval(self.runs, "hopper", "sac", 1, [(300, 1), (600, 2)], wall_per_step=1.2)
        runs = run_folders.find_runs(self.runs)
        _, walls, _ = run_folders.load_cell(runs["hopper"]["sac"])
        self.assertEqual(walls, {0: 360.0, 1: 720.0})
        out = os.path.join(self.tmp, "out")
        rc, _, _ = self.main_output(["--runs", self.runs, "--out", out, "--no-plots"])
        self.assertEqual(rc, 0)
        with open(os.path.join(out, "summary.md")) as f:
            text = f.read()
        self.assertIn("| 9.0 min (6.0 min to 12.0 min, 2 runs) |", text)

    def test_durations_switch_to_hours_at_two_hours(self):
        self.assertEqual(markdown.fmt_duration(7199), "120.0 min")
        self.assertEqual(markdown.fmt_duration(9000), "2.5 h")
        self.assertEqual(markdown.fmt_walls({}), markdown.MISSING)
        self.assertEqual(markdown.fmt_walls({3: 90.0}), "1.5 min")

    def test_inverted_pendulum_paper_value_has_no_std(self):
        self.assertEqual(markdown.fmt_pm(*published.PAPER_TABLE1["inverted_pendulum"]["sac"]), "1000.00")


class Td3CurveTest(TempDirTest):
    def write_curves(self, task_name, per_seed):
        d = os.path.join(self.tmp, "td3")
        os.makedirs(d, exist_ok=True)
        task = {"Hopper": "hopper", "Walker2d": "walker2d"}[task_name]
        with open(os.path.join(d, "%s.csv" % task), "w") as f:
            f.write("step," + ",".join("seed%d" % i for i in range(len(per_seed))) + "\n")
            for i in range(len(per_seed[0])):
                f.write("%d,%s\n" % (i * 5000, ",".join(repr(float(v[i])) for v in per_seed)))
        return d

    def test_value_at_a_step(self):
        d = self.write_curves("Hopper", [[0, 10, 30, 20], [0, 30, 50, 0]])  # steps 0, 5000, 10000, 15000
        steps, returns = published.load_td3_curves(d, "hopper")
        self.assertEqual(list(steps), [0, 5000, 10000, 15000])
        self.assertEqual(returns.shape, (2, 4))
        v = published.td3_value_at(steps, returns, 10000)
        self.assertEqual(v["step"], 10000)
        self.assertTrue(v["exact"])
        self.assertAlmostEqual(v["mean"], 40.0)
        self.assertAlmostEqual(v["std"], 10.0)
        self.assertEqual(v["n_seeds"], 2)
        # between evaluations: the last point at or before the step
        v = published.td3_value_at(steps, returns, 12000)
        self.assertEqual(v["step"], 10000)
        self.assertFalse(v["exact"])
        self.assertFalse(v["beyond_end"])
        self.assertAlmostEqual(v["mean"], 40.0)
        # the maximum of the mean curve only up to the step
        v = published.td3_value_at(steps, returns, 7000)
        self.assertEqual((v["step"], v["mean"], v["max_mean"], v["max_mean_step"]), (5000, 20.0, 20.0, 5000))
        # past the curve's end: its last point, flagged
        v = published.td3_value_at(steps, returns, 3000000)
        self.assertEqual(v["step"], 15000)
        self.assertTrue(v["beyond_end"])
        self.assertAlmostEqual(v["mean"], 10.0)
        self.assertAlmostEqual(v["max_mean"], 40.0)
        self.assertIsNone(published.td3_value_at(steps, returns, -1))
        self.assertIsNone(published.load_td3_curves(d, "walker2d"))

    def test_report_states_the_step_used(self):
        d = self.write_curves("Hopper", [[0, 10, 30, 20], [0, 30, 50, 0]])
        write_eval(self.runs, "hopper", "sac", 0, [(6000, 1), (12000, 3)])
        s, _ = self.cell()
        text = summary.summary_markdown({("hopper", "sac"): s}, ["hopper"], ["sac"],
                                        td3={"hopper": published.load_td3_curves(d, "hopper")})
        self.assertIn("40.00 +- 10.00 at step 10000, last curve point <= 12000 | 40.00 (at 10000) |", text)

    def test_the_published_curves_match_the_papers_figures(self):
        # The TD3 paper's Hopper curve: mean 659 at 100k, 3391 at 1M, max of the mean curve 3564
        steps, returns = published.load_td3_curves(REFERENCE_CURVES, "hopper")
        self.assertEqual(returns.shape, (10, 201))
        self.assertEqual(int(steps[-1]), 1000000)
        self.assertEqual(round(published.td3_value_at(steps, returns, 100000)["mean"]), 659)
        v = published.td3_value_at(steps, returns, 1000000)
        self.assertEqual(round(v["mean"]), 3391)
        self.assertEqual(round(v["max_mean"]), 3564)
        self.assertIsNone(published.load_td3_curves(REFERENCE_CURVES, "humanoid"))


class PrecisionTest(TempDirTest):
    def setUp(self):
        super().setUp()
        self.runs16 = os.path.join(self.tmp, "runs_bf16")

    def summaries(self):
        s32 = cell_summary.summarize(run_folders.load_cell(run_folders.find_runs(self.runs)["hopper"]["opac_mean"])[0])
        s16 = cell_summary.summarize(
            run_folders.load_cell(run_folders.find_runs(self.runs16)["hopper"]["opac_mean"])[0])
        return s32, s16

    def test_bf16_mean_against_the_fp32_range_at_common_steps(self):
        write_eval(self.runs, "hopper", "opac_mean", 0, [(1000, 10), (2000, 20), (3000, 30), (4000, 40)])
        write_eval(self.runs, "hopper", "opac_mean", 1, [(1000, 14), (2000, 28), (3000, 50), (4000, 44)])
        # bf16 means: 12 (in [10, 14]), 29 (above 28), 30 (in [30, 50]); no step 4000
        write_eval(self.runs16, "hopper", "opac_mean", 0, [(1000, 11), (2000, 29), (3000, 20)])
        write_eval(self.runs16, "hopper", "opac_mean", 1, [(1000, 13), (2000, 29), (3000, 40)])
        c = precision.compare_precisions(*self.summaries())
        self.assertEqual(list(c["steps"]), [1000, 2000, 3000])
        self.assertEqual(list(c["low"]), [10, 20, 30])
        self.assertEqual(list(c["high"]), [14, 28, 50])
        self.assertEqual(list(c["inside"]), [True, False, True])
        self.assertEqual((c["n_inside"], c["n_steps"], c["within"]), (2, 3, False))

    def test_within_when_inside_everywhere_and_no_verdict_without_spread(self):
        write_eval(self.runs, "hopper", "opac_mean", 0, [(1000, 10), (2000, 20)])
        write_eval(self.runs16, "hopper", "opac_mean", 0, [(1000, 10), (2000, 20)])
        c = precision.compare_precisions(*self.summaries())
        self.assertIsNone(c["within"])  # one fp32 seed: no range
        write_eval(self.runs, "hopper", "opac_mean", 1, [(1000, 12), (2000, 30)])
        write_eval(self.runs16, "hopper", "opac_mean", 0, [(1000, 11), (2000, 20)])
        c = precision.compare_precisions(*self.summaries())
        self.assertEqual((c["n_inside"], c["within"]), (2, True))

    def test_precision_md_and_figure(self):
        for seed, (a, b) in enumerate([(10, 20), (14, 28)]):
            write_eval(self.runs, "hopper", "opac_mean", seed, [(1000, a), (2000, b)])
            write_eval(self.runs16, "hopper", "opac_mean", seed, [(1000, a + 1), (2000, b - 1)], wall_per_step=0.25)
        write_eval(self.runs, "hopper", "opac_mean", 872, [(1000, 99), (2000, 99)])  # no bf16 twin: left out
        write_eval(self.runs, "walker2d", "opac_mean", 0, [(1000, 1)])  # fp32 only: no row
        out = os.path.join(self.tmp, "plots")
        rc, _, _ = self.main_output(["--runs", self.runs, "--out", out, "--compare-precision", self.runs16])
        self.assertEqual(rc, 0)
        with open(os.path.join(out, "precision.md")) as f:
            text = f.read()
        self.assertIn("| Hopper | OPAC mean of smaller 2 (`opac_mean`) | fp32 | 2 | 2000 | 24.00 +- 4.00 (at 2000)", text)
        self.assertIn("| bf16 | 2 | 2000 | 23.00 +- 4.00 (at 2000) | 23.00 +- 4.00 |", text)
        self.assertIn("2 of 2 steps", text)
        self.assertIn("bf16 stays within the fp32 seeds' spread (2 of 2 common steps)", text)
        self.assertIn("16.7 min", text)  # fp32 wall time per run: 0.5 s x 2000 steps
        self.assertNotIn("Walker2d", text)
        png = os.path.join(out, "hopper_precision.png")
        with open(png, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        self.assertFalse(os.path.exists(os.path.join(out, "walker2d_precision.png")))

    def test_no_bf16_runs_is_an_error(self):
        write_eval(self.runs, "hopper", "opac_mean", 0, [(1000, 10)])
        rc, _, err = self.main_output(["--runs", self.runs, "--out", os.path.join(self.tmp, "o"), "--no-plots",
                                       "--compare-precision", self.runs16])
        self.assertEqual(rc, 1)
        self.assertIn("no runs under", err)


def write_config(run_dir, **learner):
    """A config.yaml as opac_train writes it, with the learner settings
    `learner` (values written as given) after a trainer section."""
    with open(os.path.join(run_dir, "config.yaml"), "w") as f:
        f.write("# opac run configuration\ncode_version: abc\ntrainer:\n  task: hopper\n  seed: 0\nlearner:\n")
        for key, value in learner.items():
            f.write("  %s: %s\n" % (key, value))


class AblationTest(TempDirTest):
    def setUp(self):
        super().setUp()
        self.ablations = os.path.join(self.tmp, "ablations")

    def test_learner_settings_and_their_changes(self):
        d = write_eval(self.runs, "hopper", "opac_mean", 0, [(1000, 1)])
        write_config(d, preset="opac_mean", actor_target="true", hidden="[256, 256]", seed=0)
        settings = run_folders.read_learner_settings(d)
        self.assertEqual(settings, {"preset": "opac_mean", "actor_target": "true", "hidden": "[256, 256]",
                                    "seed": "0"})  # the trainer's seed and task are not the learner's
        self.assertEqual(run_folders.read_learner_settings(os.path.join(self.tmp, "none")), {})
        variant = dict(settings, actor_target="false", seed="200", threads="1", policy_delay="1")
        del variant["hidden"]
        # hidden is missing from the variant, policy_delay from the default (a
        # later opac_train): neither is compared
        self.assertEqual(run_folders.setting_changes(settings, variant), ["actor_target=false"])

    def test_bias_share_per_seed_over_the_last_evaluations(self):
        # seed 0: 12 evaluations; the last 10 have bias -10 and return 100 -> -0.1
        write_values(self.runs, "hopper", "opac_mean", 0,
                     [(1000 * i, 0.0 if i <= 2 else 90.0, 50.0 if i <= 2 else 100.0) for i in range(1, 13)])
        # seed 1: bias +30 on return 60 -> +0.5
        write_values(self.runs, "hopper", "opac_mean", 1, [(1000 * i, 90.0, 60.0) for i in range(1, 13)])
        values, _ = run_folders.load_values_cell(run_folders.find_runs(self.runs)["hopper"]["opac_mean"])
        shares = ablations.bias_shares(cell_summary.summarize_values(values))
        self.assertAlmostEqual(shares[0], -0.1)
        self.assertAlmostEqual(shares[1], 0.5)

    def test_ablations_md_and_figure(self):
        for seed, final in ((0, 300), (200, 500), (872, 900)):
            d = write_eval(self.runs, "hopper", "opac_mean", seed, [(1000, 100), (2000, final)])
            write_values(self.runs, "hopper", "opac_mean", seed, [(1000, 50, 100), (2000, 80, 100)])
            write_config(d, preset="opac_mean", actor_target="true", policy_delay=2, seed=seed)
        for seed, final in ((0, 700), (200, 1100)):
            d = write_eval(os.path.join(self.ablations, "actor_target_false"), "hopper", "opac_mean", seed,
                           [(1000, 200), (2000, final)])
            write_values(os.path.join(self.ablations, "actor_target_false"), "hopper", "opac_mean", seed,
                         [(1000, 100, 100), (2000, 110, 100)])
            write_config(d, preset="opac_mean", actor_target="false", policy_delay=2, seed=seed)
        out = os.path.join(self.tmp, "plots")
        rc, _, _ = self.main_output(["--runs", self.runs, "--out", out, "--compare-ablations", self.ablations])
        self.assertEqual(rc, 0)
        with open(os.path.join(out, "ablations.md")) as f:
            text = f.read()
        self.assertIn("## Hopper, OPAC mean of smaller 2 (`opac_mean`)", text)
        # the default: only the ablation's seeds (0, 200), not 872
        self.assertIn("| default | — | 0, 200 | 0: 300, 200: 500 | 400.00 +- 100.00 (at 2000) | "
                      "400.00 +- 100.00 (at 2000) | -35.00 +- 0.00 | -35% +- 0% |", text)
        self.assertIn("| actor_target_false | `actor_target=false` | 0, 200 | 0: 700, 200: 1100 | "
                      "900.00 +- 200.00 (at 2000) | 900.00 +- 200.00 (at 2000) | 5.00 +- 0.00 | +5% +- 0% |", text)
        png = os.path.join(out, "hopper_opac_mean_ablations.png")
        with open(png, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")

    def write_unfinished_ablations(self):
        """Default seeds 0 and 200; actor_target_false with seed 0 finished
        and seed 200 stopped at step 1000; policy_delay_1 with its one seed
        stopped."""
        for seed, final in ((0, 300), (200, 500)):
            d = write_eval(self.runs, "hopper", "opac_mean", seed, [(1000, 100), (2000, final)])
            write_config(d, preset="opac_mean", actor_target="true", policy_delay=2, seed=seed)
        variants = ((("actor_target_false", 0), [(1000, 200), (2000, 700)], True),
                    (("actor_target_false", 200), [(1000, 250)], False),
                    (("policy_delay_1", 0), [(1000, 50)], False))
        for (name, seed), rows, done in variants:
            d = write_eval(os.path.join(self.ablations, name), "hopper", "opac_mean", seed, rows, done=done)
            write_config(d, preset="opac_mean", actor_target="true" if name == "policy_delay_1" else "false",
                         policy_delay=1 if name == "policy_delay_1" else 2, seed=seed)

    def ablations_text(self, *extra):
        out = os.path.join(self.tmp, "plots")
        rc, _, err = self.main_output(["--runs", self.runs, "--out", out, "--no-plots",
                                       "--compare-ablations", self.ablations] + list(extra))
        self.assertEqual(rc, 0)
        with open(os.path.join(out, "ablations.md")) as f:
            return f.read(), err

    def test_unfinished_ablation_seeds_are_listed_under_the_table(self):
        self.write_unfinished_ablations()
        text, _ = self.ablations_text()
        # the stopped seed counts, up to its last evaluation, and is named
        self.assertIn("| actor_target_false | `actor_target=false` | 0, 200 | 0: 700, 200: 250 |", text)
        self.assertIn("- actor_target_false: seed 200 not finished (no DONE), last evaluation at step 1000", text)
        self.assertIn("- policy_delay_1: seed 0 not finished (no DONE), last evaluation at step 1000", text)

    def test_finished_only_leaves_out_unfinished_ablation_seeds(self):
        self.write_unfinished_ablations()
        text, _ = self.ablations_text("--finished-only")
        # seed 200 is gone from the variant and so from the default beside it
        self.assertIn("| default | — | 0 | 0: 300 |", text)
        self.assertIn("| actor_target_false | `actor_target=false` | 0 | 0: 700 |", text)
        self.assertIn("- actor_target_false: seed 200 left out: not finished (no DONE)", text)
        # a variant with no finished seed has no row
        self.assertNotIn("| policy_delay_1 |", text)
        self.assertIn("- policy_delay_1: seed 0 left out: not finished (no DONE)", text)

    def test_finished_only_with_no_finished_ablation_is_an_error(self):
        write_eval(self.runs, "hopper", "opac_mean", 0, [(1000, 10)])
        write_eval(os.path.join(self.ablations, "policy_delay_1"), "hopper", "opac_mean", 0, [(1000, 5)], done=False)
        rc, _, err = self.main_output(["--runs", self.runs, "--out", os.path.join(self.tmp, "o"), "--no-plots",
                                       "--compare-ablations", self.ablations, "--finished-only"])
        self.assertEqual(rc, 1)
        self.assertIn("policy_delay_1: seed 0 left out: not finished", err)
        self.assertIn("no ablation runs of the tasks and presets asked for", err)

    def test_no_ablation_runs_is_an_error(self):
        write_eval(self.runs, "hopper", "opac_mean", 0, [(1000, 10)])
        os.makedirs(os.path.join(self.ablations, "empty"))
        rc, _, err = self.main_output(["--runs", self.runs, "--out", os.path.join(self.tmp, "o"), "--no-plots",
                                       "--compare-ablations", self.ablations])
        self.assertEqual(rc, 1)
        self.assertIn("no ablation runs under", err)


class PlotTest(TempDirTest):
    def test_png_is_written(self):
        import matplotlib
        matplotlib.use("Agg")
        write_eval(self.runs, "hopper", "sac", 0, [(1000, 1), (2000, 3), (3000, 2)])
        write_eval(self.runs, "hopper", "sac", 1, [(1000, 3), (2000, 5), (3000, 0)])
        write_eval(self.runs, "hopper", "opac_mean", 0, [(1000, 2), (2000, 6)])
        write_eval(self.runs, "walker2d", "sac", 0, [], done=False)  # no evaluations: no plot
        td3 = os.path.join(self.tmp, "td3")
        os.makedirs(td3)
        for seed in range(2):
            np.save(os.path.join(td3, "TD3_Hopper-v1_%d.npy" % seed), np.arange(201, dtype=np.float64) + seed)
        out = os.path.join(self.tmp, "plots")
        rc, _, _ = self.main_output(["--runs", self.runs, "--out", out, "--td3-curves", td3])
        self.assertEqual(rc, 0)
        png = os.path.join(out, "hopper.png")
        self.assertTrue(os.path.exists(png))
        with open(png, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        self.assertGreater(os.path.getsize(png), 5000)
        self.assertFalse(os.path.exists(os.path.join(out, "walker2d.png")))
        self.assertTrue(os.path.exists(os.path.join(out, "summary.md")))

    def test_bias_png_only_for_tasks_with_values(self):
        for seed in range(2):
            write_eval(self.runs, "hopper", "sac", seed, [(1000, 1), (2000, 3)])
            write_values(self.runs, "hopper", "sac", seed, [(1000, 5 + seed, 4), (2000, 8, 6 - seed)])
        write_eval(self.runs, "hopper", "td3", 0, [(1000, 1), (2000, 3)])
        write_values(self.runs, "hopper", "td3", 0, [(1000, 5, 4), (2000, 8, 6)])  # one seed: a line, no band
        write_eval(self.runs, "walker2d", "sac", 0, [(1000, 1), (2000, 3)])  # eval.csv only
        write_eval(self.runs, "ant", "sac", 0, [(1000, 1)])
        write_values(self.runs, "ant", "sac", 0, [], tail="1000,5,4,")  # only a cut row
        out = os.path.join(self.tmp, "plots")
        rc, _, err = self.main_output(["--runs", self.runs, "--out", out])
        self.assertEqual(rc, 0)
        png = os.path.join(out, "hopper_bias.png")
        self.assertTrue(os.path.exists(png))
        with open(png, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        self.assertGreater(os.path.getsize(png), 5000)
        self.assertIn("wrote %s" % png, err)
        self.assertTrue(os.path.exists(os.path.join(out, "walker2d.png")))
        self.assertFalse(os.path.exists(os.path.join(out, "walker2d_bias.png")))
        self.assertTrue(os.path.exists(os.path.join(out, "ant.png")))
        self.assertFalse(os.path.exists(os.path.join(out, "ant_bias.png")))

    def test_no_runs_is_an_error(self):
        with contextlib.redirect_stderr(io.StringIO()):
            self.assertEqual(pr.main(["--runs", self.runs, "--out", os.path.join(self.tmp, "o")]), 1)



def write_study_config(run_dir, hidden, lr, batch, precision="fp32", actor_target="true"):
    """A config.yaml with the learner block the study reads."""
    with open(os.path.join(run_dir, "config.yaml"), "w") as f:
        f.write("learner:\n  preset: opac_mean\n  obs_dim: 17\n  act_dim: 6\n  hidden: %s\n  num_critics: 3\n"
                "  actor_kind: gaussian\n  actor_target: %s\n  critic_lr: %s\n  actor_lr: %s\n  batch_size: %d\n"
                "  precision: %s\n" % (hidden, actor_target, lr, lr, batch, precision))


SAC_SETTING = ("[256, 256]", "0.00029999999999999997", 256)
TD3_SETTING = ("[400, 300]", "0.001", 100)


class StudyTest(TempDirTest):
    """The settings study on synthetic runs: each run's return is flat at a
    level, so each score is that level and the IQMs are known."""

    def write_setting(self, tree, task, setting, levels, wall_per_step=0.004, actor_target="true"):
        for seed, level in zip((0, 200, 872, 2359, 6574), levels):
            d = write_eval(tree, task, "opac_mean", seed, [(s, level) for s in range(5000, 300001, 5000)],
                           wall_per_step=wall_per_step)
            write_study_config(d, *setting, actor_target=actor_target)

    def study_text(self, *trees):
        out = os.path.join(self.tmp, "out")
        rc, _, err = self.main_output(["--runs", trees[0], "--out", out, "--no-plots", "--td3-curves", REFERENCE_CURVES,
                                       "--compare-ablations", "", "--compare-precision", "", "--study"] + list(trees))
        self.assertEqual(rc, 0, err)
        with open(os.path.join(out, "study.md")) as f:
            return f.read()

    def test_the_higher_iqm_wins_when_the_intervals_are_apart(self):
        ablation = os.path.join(self.tmp, "ablations", "net")
        for task in ("walker2d", "hopper"):
            self.write_setting(self.runs, task, SAC_SETTING, [1000, 1010, 1020, 1030, 1040])
            self.write_setting(ablation, task, TD3_SETTING, [3000, 3010, 3020, 3030, 3040])
        text = self.study_text(self.runs, ablation)
        self.assertIn("**By the rule: TD3 paper (400-300, 1e-3, batch 100)**, because its IQM is higher and the "
                      "intervals do not overlap.", text)
        self.assertNotIn("not complete", text)
        # Walker2d's scores are the levels: the IQM of five (trim 1 at each end) is the middle three's mean.
        self.assertIn("| Walker2d | opac_mean | TD3 paper (400-300, 1e-3, batch 100) | 0, 200, 872, 2359, 6574 | "
                      "3020 [", text)
        self.assertIn("5 of 5 (3000) | 5k |", text)  # every run is at 3000 from its first evaluation
        # every TD3-setting run is above every SAC-setting run on both tasks
        self.assertIn("averaged over the tasks: 1.00 [1.00, 1.00]", text)

    def test_overlapping_intervals_choose_the_cheaper_setting(self):
        ablation = os.path.join(self.tmp, "ablations", "net")
        for task in ("walker2d", "hopper"):
            self.write_setting(self.runs, task, SAC_SETTING, [900, 2000, 3000, 2500, 1500])
            self.write_setting(ablation, task, TD3_SETTING, [1000, 2100, 2900, 2400, 1400])
        text = self.study_text(self.runs, ablation)
        # 100 x (3 x (23.400 + 400.300 + 300.1) + 17.400 + 400.300 + 300.12) = 51.89M against
        # 256 x (3 x (23.256 + 256.256 + 256.1) + 17.256 + 256.256 + 256.12) = 73.73M
        self.assertIn("**By the rule: TD3 paper (400-300, 1e-3, batch 100)**, because the intervals overlap, so the "
                      "cheaper setting wins (51.9M against 73.7M multiply-adds an update).", text)

    def test_the_outcome_goes_into_the_readme_between_its_markers(self):
        ablation = os.path.join(self.tmp, "ablations", "net")
        for task in ("walker2d", "hopper"):
            self.write_setting(self.runs, task, SAC_SETTING, [1000, 1010, 1020, 1030, 1040])
            self.write_setting(ablation, task, TD3_SETTING, [3000, 3010, 3020, 3030, 3040], wall_per_step=0.002)
        readme = os.path.join(self.tmp, "README.md")
        with open(readme, "w") as f:
            f.write("# x\n<!-- results-default:begin -->\nold\n<!-- results-default:end -->\ntail\n")
        out = os.path.join(self.tmp, "out")
        rc, _, err = self.main_output(["--runs", self.runs, "--out", out, "--no-plots", "--td3-curves", REFERENCE_CURVES,
                                       "--compare-ablations", "", "--compare-precision", "", "--headline-into", readme,
                                       "--study", self.runs, ablation])
        self.assertEqual(rc, 0, err)
        with open(readme) as f:
            text = f.read()
        self.assertNotIn("old", text)
        self.assertTrue(text.endswith("<!-- results-default:end -->\ntail\n"))
        self.assertIn("([out/study.md](out/study.md)): **TD3 paper (400-300, 1e-3, batch 100)**. Its IQM is higher",
                      text)
        # Every run is at 3000 from its first evaluation (step 5,000, 10 s at 0.002 s a step).
        self.assertIn("Walker2d at that setting: 5 of 5 seeds reach 3000 by step 300,000, at a median of 5k steps and "
                      "0.2 min", text)
        with open(os.path.join(out, "README.md")) as f:
            self.assertIn("## The default setting", f.read())

    def test_an_incomplete_study_says_so_and_other_changes_do_not_count(self):
        ablation = os.path.join(self.tmp, "ablations", "net")
        other = os.path.join(self.tmp, "ablations", "no_target")
        for task in ("walker2d", "hopper"):
            self.write_setting(self.runs, task, SAC_SETTING, [1000, 1010, 1020])
            self.write_setting(ablation, task, TD3_SETTING, [3000, 3010])
            # an ablation with another change: not part of the study, whatever its setting
            self.write_setting(other, task, SAC_SETTING, [5000, 5000, 5000, 5000, 5000], actor_target="false")
        text = self.study_text(self.runs, ablation, other)
        self.assertIn("The study is not complete", text)
        self.assertIn("| Walker2d | opac_mean | SAC paper (256-256, 3e-4, batch 256) | 0, 200, 872 | 1010 [", text)
        self.assertNotIn("5000 [", text)

    def test_update_cost_counts_the_forward_multiply_adds(self):
        settings = {"hidden": "[4, 3]", "obs_dim": "2", "act_dim": "1", "batch_size": "10", "num_critics": "2",
                    "actor_kind": "deterministic"}
        # critic: 3.4 + 4.3 + 3.1 = 27, twice; actor: 2.4 + 4.3 + 3.1 = 23; times the batch
        self.assertAlmostEqual(rs.update_cost(settings), 10 * (2 * 27 + 23) / 1e6)
        self.assertIsNone(rs.update_cost({"hidden": "[4]"}))


class PrecisionRuleTest(StudyTest):
    """The bf16 rule on synthetic runs whose returns are flat at a level:
    each score is its level, so each IQM (five scores, one trimmed at each
    end) is the mean of the middle three."""

    def rule_text(self, fp32_levels, bf16_levels, task="walker2d", readme=None):
        bf16 = os.path.join(self.tmp, "runs_bf16")
        self.write_setting(self.runs, task, TD3_SETTING, fp32_levels)
        self.write_setting(bf16, task, TD3_SETTING, bf16_levels)
        for seed in (0, 200, 872, 2359, 6574)[:len(bf16_levels)]:
            write_study_config(os.path.join(bf16, task, "opac_mean", "seed%d" % seed), *TD3_SETTING, precision="bf16")
        out = os.path.join(self.tmp, "out")
        rc, _, err = self.main_output(["--runs", self.runs, "--out", out, "--no-plots", "--td3-curves", REFERENCE_CURVES,
                                       "--compare-ablations", "", "--compare-precision", bf16,
                                       "--headline-into", readme or ""])
        self.assertEqual(rc, 0, err)
        with open(os.path.join(out, "precision.md")) as f:
            return f.read()

    def test_close_and_overlapping_passes(self):
        text = self.rule_text([3000, 3010, 3020, 3030, 3040], [2990, 3000, 3010, 3020, 3030])
        self.assertIn("bf16 IQM 3010 [", text)
        self.assertIn("is 100% of fp32's 3020 [", text)  # 3010 / 3020 = 99.7%
        self.assertIn("the intervals overlap. Outcome: bf16 passes, so it becomes the default on CPUs that have it.", text)

    def test_intervals_apart_fail_even_above_the_share(self):
        # 2870 / 3020 = 95%, but every bf16 score is below every fp32 one
        text = self.rule_text([3000, 3010, 3020, 3030, 3040], [2850, 2860, 2870, 2880, 2890])
        self.assertIn("is 95% of fp32's", text)
        self.assertIn("Outcome: bf16 fails (the intervals do not overlap), so plain bf16 does not become the default.", text)

    def test_below_the_share_fails_even_where_the_intervals_overlap(self):
        # 2600 / 3000 = 87%, with scores spread far wider than the gap
        text = self.rule_text([1000, 2000, 3000, 4000, 5000], [800, 1800, 2600, 3400, 4400])
        self.assertIn("bf16 IQM 2600 [", text)
        self.assertIn("is 87% of fp32's 3000 [", text)
        self.assertIn("the intervals overlap. Outcome: bf16 fails (its IQM is below 90% of fp32's), so plain bf16 does not "
                      "become the default.", text)

    def test_fewer_seeds_decide_nothing(self):
        text = self.rule_text([3000, 3010, 3020, 3030, 3040], [3000, 3010])
        self.assertIn("seeds 0, 200: bf16 IQM", text)
        self.assertIn("Outcome: not decided: the rule needs seeds 0, 200, 872, 2359, 6574 in both precisions.", text)

    def test_another_task_does_not_decide(self):
        text = self.rule_text([3000, 3010, 3020, 3030, 3040], [2990, 3000, 3010, 3020, 3030], task="hopper")
        self.assertIn("Outcome: bf16 meets the rule's figures (only Walker2d's `opac_mean` decides the default).", text)
        self.assertNotIn("passes, so it becomes the default", text)

    def test_the_outcome_goes_into_the_readme_with_the_study(self):
        readme = os.path.join(self.tmp, "README.md")
        with open(readme, "w") as f:
            f.write("<!-- results-default:begin -->\n<!-- results-default:end -->\n")
        ablation = os.path.join(self.tmp, "ablations", "net")
        self.write_setting(self.runs, "hopper", TD3_SETTING, [3000, 3010, 3020, 3030, 3040])
        for task in ("walker2d", "hopper"):
            self.write_setting(ablation, task, SAC_SETTING, [1000, 1010, 1020, 1030, 1040])
        bf16 = os.path.join(self.tmp, "runs_bf16")
        self.write_setting(self.runs, "walker2d", TD3_SETTING, [3000, 3010, 3020, 3030, 3040])
        self.write_setting(bf16, "walker2d", TD3_SETTING, [2850, 2860, 2870, 2880, 2890])
        for seed in (0, 200, 872, 2359, 6574):
            write_study_config(os.path.join(bf16, "walker2d", "opac_mean", "seed%d" % seed), *TD3_SETTING,
                               precision="bf16")
        out = os.path.join(self.tmp, "out")
        rc, _, err = self.main_output(["--runs", self.runs, "--out", out, "--no-plots", "--td3-curves", REFERENCE_CURVES,
                                       "--compare-ablations", "", "--compare-precision", bf16, "--headline-into", readme,
                                       "--study", self.runs, ablation])
        self.assertEqual(rc, 0, err)
        with open(readme) as f:
            text = f.read()
        self.assertIn("bf16 at that setting, by the rule fixed before its runs (90% of fp32's IQM and overlapping "
                      "intervals):\n  - Walker2d, `opac_mean` (TD3 paper (400-300, 1e-3, batch 100)), seeds 0, 200, 872, "
                      "2359, 6574: bf16 IQM 2870 [", text)
        self.assertIn("\n- So fp32 stays the default precision.\n<!-- results-default:end -->", text)

    def test_a_bf16_variant_among_the_ablations_is_judged_by_the_rule_too(self):
        readme = os.path.join(self.tmp, "README.md")
        with open(readme, "w") as f:
            f.write("<!-- results-default:begin -->\n<!-- results-default:end -->\n")
        ablations = os.path.join(self.tmp, "ablations")
        for task in ("walker2d", "hopper"):
            self.write_setting(os.path.join(ablations, "net"), task, SAC_SETTING, [1000, 1010, 1020, 1030, 1040])
            self.write_setting(self.runs, task, TD3_SETTING, [3000, 3010, 3020, 3030, 3040])
        bf16 = os.path.join(self.tmp, "runs_bf16")
        edges = os.path.join(ablations, "edges")
        self.write_setting(bf16, "walker2d", TD3_SETTING, [2850, 2860, 2870, 2880, 2890])
        self.write_setting(edges, "walker2d", TD3_SETTING, [2990, 3000, 3010, 3020, 3030])
        for seed in (0, 200, 872, 2359, 6574):
            write_study_config(os.path.join(bf16, "walker2d", "opac_mean", "seed%d" % seed), *TD3_SETTING,
                               precision="bf16")
            d = os.path.join(edges, "walker2d", "opac_mean", "seed%d" % seed)
            write_study_config(d, *TD3_SETTING, precision="bf16")
            with open(os.path.join(d, "config.yaml"), "a") as f:
                f.write("  bf16_fp32_first_layer: true\n  bf16_fp32_critic_output: false\n")
        out = os.path.join(self.tmp, "out")
        rc, _, err = self.main_output(["--runs", self.runs, "--out", out, "--no-plots", "--td3-curves", REFERENCE_CURVES,
                                       "--compare-ablations", ablations, "--compare-precision", bf16,
                                       "--headline-into", readme])
        self.assertEqual(rc, 0, err)
        with open(readme) as f:
            text = f.read()
        self.assertIn("bf16 IQM 2870 [", text)
        self.assertIn(": bf16 (first layer in fp32, edges) IQM 3010 [", text)
        self.assertIn("Outcome: bf16 (first layer in fp32, edges) passes, so it becomes the default on CPUs that have it.",
                      text)
        self.assertIn("\n- So the default precision on CPUs with bf16 is bf16 (first layer in fp32, edges).\n", text)
        # The SAC-setting tree is no bf16 variant.
        self.assertNotIn("net)", text)


def write_launch_timing(root, seed, minutes, step=250000, budget=300000, date=None, preset="opac_mean"):
    """A launch_timing.yaml as time_default_launch.py writes it (of a
    launch with `preset`); minutes None: the seed did not reach 3000
    (stopped at the budget after 20 min)."""
    d = os.path.join(root, "walker2d", preset, "seed%d" % seed)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "launch_timing.yaml"), "w") as f:
        f.write("seed: %d\nthreshold: 3000\nreached: %s\nstep: %d\nmean: 3100.0\nlaunch_s: %.1f\n"
                "trainer_s: 1.0\nstep_budget: %d\ncode_version: abc1234\ncommand: \"roslaunch opac\"\n"
                "machine: \"Test CPU, 2 cores\"\n" % (seed, "false" if minutes is None else "true",
                                                       budget if minutes is None else step,
                                                       60.0 * (20 if minutes is None else minutes), budget))
        if date:
            f.write("date: %s\n" % date)


class LaunchTimingTest(TempDirTest):
    """The timed default launches and the goal, from launch_timing.yaml files."""

    def lines(self, minutes_by_seed):
        root = os.path.join(self.tmp, "default_launch")
        for seed, minutes in minutes_by_seed.items():
            write_launch_timing(root, seed, minutes)
        return rs.launch_timing_lines(rs.read_launch_timings(root), "default_launch")

    def test_four_of_five_within_ten_minutes_meet_the_goal(self):
        lines = self.lines({0: 8.0, 200: 9.0, 872: 9.5, 2359: 12.0, 6574: None})
        self.assertIn("alone on Test CPU, 2 cores; code abc1234; folders under `default_launch`): 4 of 5 seeds reach "
                      "3000 by step 300,000; median time from roslaunch to the first evaluation at 3000: 9.50 min.",
                      lines[0])
        self.assertIn("0: 8.00 min (step 250k); ", lines[0])
        self.assertIn("6574: not by step 300,000 (stopped after 20.00 min).", lines[0])
        self.assertTrue(lines[1].endswith("at a median of at most 10 minutes): met."), lines[1])

    def test_a_slow_median_is_said_plainly(self):
        lines = self.lines({0: 11.0, 200: 12.0, 872: 13.0, 2359: 9.0, 6574: 8.0})
        self.assertTrue(lines[1].endswith("): not met: the median is 11.00 min."), lines[1])

    def test_a_median_just_above_the_bound_is_not_rounded_into_it(self):
        lines = self.lines({0: 5.9, 200: 9.6, 872: 10.05, 2359: 10.2, 6574: None})
        self.assertTrue(lines[1].endswith("): not met: the median is 10.05 min."), lines[1])

    def test_too_few_seeds_reaching_it(self):
        lines = self.lines({0: 5.0, 200: 6.0, 872: None, 2359: None, 6574: None})
        self.assertIn("median time from roslaunch to the first evaluation at 3000: —.", lines[0])
        self.assertTrue(lines[1].endswith("): not met: 2 of 5 reach it and the median is not a time."), lines[1])

    def test_untimed_seeds_leave_the_goal_unmeasured(self):
        lines = self.lines({0: 9.0, 200: 9.0})
        self.assertIn("2 of 2 seeds reach 3000", lines[0])
        self.assertTrue(lines[1].endswith("minutes) is not measured yet: seeds 872, 2359, 6574 were not timed."),
                        lines[1])

    def test_a_set_says_when_it_was_timed(self):
        root = os.path.join(self.tmp, "default_launch")
        write_launch_timing(root, 0, 9.0, date="2026-12-18 11:45")
        write_launch_timing(root, 200, 6.0, date="2026-12-18 09:58")
        lines = rs.launch_timing_lines(rs.read_launch_timings(root), "default_launch")
        self.assertIn("alone on Test CPU, 2 cores, from 2026-12-18 09:58 to 2026-12-18 11:45; code abc1234;", lines[0])

    def test_each_timed_set_is_found_and_reported(self):
        root = os.path.join(self.tmp, "default_launch")
        self.assertEqual(rs.launch_timing_sets(root), [])
        for seed, minutes in {0: 11.0, 200: 12.0, 872: 13.0, 2359: 9.0, 6574: 8.0}.items():
            write_launch_timing(os.path.join(root, "2026-12-18"), seed, minutes)
        for seed, minutes in {0: 7.0, 200: 6.0, 872: 8.0, 2359: 9.0, 6574: 8.5}.items():
            write_launch_timing(os.path.join(root, "2026-12-19"), seed, minutes)
        os.makedirs(os.path.join(root, "notes"))  # a folder that is no set
        self.assertEqual(rs.launch_timing_sets(root),
                         [os.path.join(root, "2026-12-18"), os.path.join(root, "2026-12-19")])
        # A set's own folder is that one set.
        self.assertEqual(rs.launch_timing_sets(os.path.join(root, "2026-12-19")), [os.path.join(root, "2026-12-19")])
        write_eval(self.runs, "hopper", "sac", 0, [(5000, 1.0)])
        readme = os.path.join(self.tmp, "README.md")
        with open(readme, "w") as f:
            f.write("<!-- results-default:begin -->\n<!-- results-default:end -->\n")
        rc, _, err = self.main_output(["--runs", self.runs, "--out", os.path.join(self.tmp, "out"), "--no-plots",
                                       "--compare-ablations", "", "--compare-precision", "", "--headline-into", readme,
                                       "--launch-timings", root])
        self.assertEqual(rc, 0, err)
        # The front README: a short table, a row per set, linking the details.
        with open(readme) as f:
            front = f.read()
        self.assertIn("| [2026-12-18](default_launch/2026-12-18) | ? | 5 of 5 | 11.00 | not met | ? |", front)
        self.assertIn("| [2026-12-19](default_launch/2026-12-19) | ? | 5 of 5 | 8.00 | met | ? |", front)
        self.assertLess(front.index("2026-12-18"), front.index("2026-12-19"))
        self.assertIn("per seed: [results/README.md](out/README.md#the-default-setting)", front)
        # The details, set by set, in results/README.md.
        with open(os.path.join(self.tmp, "out", "README.md")) as f:
            text = f.read()
        first = text.index("folders under `../default_launch/2026-12-18`)")
        second = text.index("folders under `../default_launch/2026-12-19`)")
        self.assertLess(first, second)
        self.assertIn("at a median of at most 10 minutes): not met: the median is 11.00 min.", text[first:second])
        self.assertIn("at a median of at most 10 minutes): met.", text[second:])
        self.assertIn("- Over the 2 timed sets, the goal is met in 1 (`../default_launch/2026-12-19`); their medians "
                      "range from 8.00 to 11.00 min.\n", text)
        # One set alone has no line across sets.
        self.assertIsNone(rs.launch_sets_line([("a", rs.read_launch_timings(os.path.join(root, "2026-12-18")))]))

    def test_the_lines_go_into_the_readme(self):
        write_eval(self.runs, "hopper", "sac", 0, [(5000, 1.0)])
        write_launch_timing(os.path.join(self.tmp, "default_launch"), 0, 9.0)
        readme = os.path.join(self.tmp, "README.md")
        with open(readme, "w") as f:
            f.write("<!-- results-default:begin -->\n<!-- results-default:end -->\n")
        out = os.path.join(self.tmp, "out")
        rc, _, err = self.main_output(["--runs", self.runs, "--out", out, "--no-plots", "--compare-ablations", "",
                                       "--compare-precision", "", "--headline-into", readme])
        self.assertEqual(rc, 0, err)
        with open(readme) as f:
            self.assertIn("| [default_launch](default_launch) | ? | 1 of 1 | — | not measured |", f.read())
        with open(os.path.join(out, "README.md")) as f:
            text = f.read()
        self.assertIn("folders under `../default_launch`): 1 of 1 seeds reach 3000", text)


def write_log(run_dir, command):
    """log.txt as opac_train's driver starts it: a start line, the command."""
    with open(os.path.join(run_dir, "log.txt"), "w") as f:
        f.write("=== 2026-12-18 07:00:00 start: new run (300000 steps)\n=== %s\n" % command)


class ResultsIndexTest(TempDirTest):
    """results/README.md names the runs behind its tables, and what each
    figure shows and whether ./opac plot made it."""

    def index_text(self):
        """The README.md ./opac plot writes of self.runs (no figures, no curves)."""
        out = os.path.join(self.tmp, "out")
        rc, _, _ = self.main_output(["--runs", self.runs, "--out", out, "--no-plots", "--td3-curves", "",
                                     "--headline-into", ""])
        self.assertEqual(rc, 0)
        with open(os.path.join(out, "README.md")) as f:
            return f.read()

    def test_runs_are_listed_with_their_options_and_last_step(self):
        d = write_eval(self.runs, "hopper", "sac", 0, [(5000, 1.0), (10000, 2.0)])
        write_log(d, "/x/opac_train --task hopper --preset sac --seed 0 --steps 300000 --output %s --threads 1 "
                     "--checkpoint-buffer --set batch_size=100" % d)
        write_eval(self.runs, "hopper", "sac", 200, [(5000, 1.0)], done=False)
        text = self.index_text()
        self.assertIn("## Runs", text)
        self.assertIn("| `../runs/hopper/sac` | 0, 200 | 1 | 5,000, 10,000 | "
                      "`--threads 1 --checkpoint-buffer --set batch_size=100` |", text)

    def test_the_trees_of_td7_s_parts_beside_the_runs_are_listed(self):
        write_eval(self.runs, "hopper", "sac", 0, [(5000, 1.0)])
        d = write_eval(os.path.join(self.tmp, "td7_policy_checkpoints"), "hopper", "td7", 0, [(5000, 2.0)])
        write_log(d, "/x/opac_train --task hopper --preset td7 --seed 0 --steps 300000 --output %s "
                     "--set policy_checkpoints=true" % d)
        text = self.index_text()
        self.assertIn("| `../td7_policy_checkpoints/hopper/td7` | 0 | 1 | 5,000 | `--set policy_checkpoints=true` |",
                      text)
        self.assertEqual(text.count("| `../runs/hopper/sac` |"), 1)  # --runs once, though the study reads it too

    def test_the_headline_names_each_cell_s_setting(self):
        rows = [(s, 100.0) for s in range(5000, 300001, 5000)]
        for seed in (0, 200):
            write_study_config(write_eval(self.runs, "hopper", "td3", seed, rows), *TD3_SETTING)
        write_study_config(write_eval(self.runs, "walker2d", "sac", 0, rows), *SAC_SETTING)
        write_study_config(write_eval(self.runs, "walker2d", "sac", 200, rows), *TD3_SETTING)
        text = self.index_text()
        self.assertIn("| Hopper | td3 | TD3 paper (400-300, 1e-3, batch 100) | 2 | 100 [100, 100] |", text)
        self.assertIn("| Walker2d | sac | SAC paper (256-256, 3e-4, batch 256) / TD3 paper (400-300, 1e-3, batch 100) "
                      "| 2 |", text)

    def test_an_ablation_of_an_earlier_day_s_preset_is_compared_with_that_day_s_setting(self):
        new = {"hidden": "[400, 300]", "batch_size": "100", "actor_target": "true"}
        old = {"hidden": "[256, 256]", "batch_size": "256", "actor_target": "true"}
        settings = {"default": new, "sac_paper_network": old,
                    "actor_target_false": dict(old, actor_target="false"),
                    "target_noise_0": dict(new, actor_target="false")}
        # Runs that set actor_target on the preset of their day: against that day's setting.
        self.assertEqual(ablations.baseline_of("actor_target_false", settings, {"actor_target"}), "sac_paper_network")
        # Runs of today's preset with the same change: against the default.
        self.assertEqual(ablations.baseline_of("target_noise_0", settings, {"actor_target"}), "default")
        # Runs that set nothing (an earlier day's preset itself): against the default.
        self.assertEqual(ablations.baseline_of("sac_paper_network", settings, set()), "default")

    def test_a_field_set_against_runs_made_before_it_existed_is_a_change(self):
        # fp32 runs of an earlier day, made before the precision field (no key in their config.yaml)
        old = {"hidden": "[256, 256]", "batch_size": "256"}
        settings = {"default": {"hidden": "[400, 300]", "batch_size": "100", "precision": "fp32"},
                    "sac_paper_network": old, "sac_paper_network_bf16": dict(old, precision="bf16")}
        self.assertEqual(ablations.baseline_of("sac_paper_network_bf16", settings, {"precision"}), "sac_paper_network")
        self.assertEqual(ablations.changes_against(old, settings["sac_paper_network_bf16"], {"precision"}),
                         ["precision=bf16"])
        # A field the runs did not set is not a change, present or not.
        self.assertEqual(ablations.changes_against(old, settings["sac_paper_network_bf16"], set()), [])
        self.assertEqual(ablations.changes_against(old, dict(old, batch_size="100"), {"precision"}), ["batch_size=100"])

    def test_bf16_runs_are_compared_with_fp32_runs_of_their_setting(self):
        rows = [(5000, 1.0), (10000, 2.0)]
        ablations = os.path.join(self.tmp, "ablations")
        bf16 = os.path.join(self.tmp, "runs_bf16")
        write_study_config(write_eval(self.runs, "hopper", "opac_mean", 0, rows), *TD3_SETTING)
        old = write_eval(os.path.join(ablations, "sac_paper_network"), "hopper", "opac_mean", 0, rows)
        write_study_config(old, *SAC_SETTING)
        write_study_config(write_eval(bf16, "hopper", "opac_mean", 0, rows), *SAC_SETTING, precision="bf16")
        args = pr.parse_args(["--runs", self.runs, "--compare-ablations", ablations, "--compare-precision", bf16])
        dirs16 = run_folders.find_runs(bf16)["hopper"]["opac_mean"]
        runs32 = run_folders.find_runs(self.runs)
        trees = run_folders.ablation_trees(args.compare_ablations)
        self.assertEqual(precision.fp32_counterpart(trees, runs32, "hopper", "opac_mean", dirs16), {0: old})
        # Without a run of the same setting, --runs' own.
        shutil.rmtree(ablations)
        self.assertEqual(run_folders.ablation_trees(args.compare_ablations), {})
        self.assertEqual(precision.fp32_counterpart({}, runs32, "hopper", "opac_mean", dirs16),
                         runs32["hopper"]["opac_mean"])

    def test_figures_say_what_they_show(self):
        self.assertIn("runs/walker2d/", results_index.figure_description("walker2d.png", []))
        self.assertIn("value bias", results_index.figure_description("half_cheetah_bias.png", []))
        self.assertIn("ablations/*/half_cheetah/opac_mean/",
                      results_index.figure_description("half_cheetah_opac_mean_ablations.png", []))
        self.assertIn("not by `./opac plot`", results_index.figure_description("hopper_rviz.png", []))

    def test_settings_options_leave_out_the_place_and_length(self):
        command = ["bin", "--task", "t", "--preset", "p", "--seed", "1", "--steps", "9", "--output", "o",
                   "--threads", "1", "--checkpoint-buffer", "--set", "hidden=400,300"]
        self.assertEqual(results_index.settings_options(command),
                         "--threads 1 --checkpoint-buffer --set hidden=400,300")


class CommittedResultsTest(unittest.TestCase):
    """The committed tables are what the plot script makes of the committed
    runs: results/*.md and the front README's headline, regenerated in a
    copy of the committed files of results/ and data/."""

    def committed_copy(self, root):
        listed = subprocess.run(["git", "-C", REPO, "ls-files", "-z", "results", "data", "README.md"],
                                stdout=subprocess.PIPE, check=True).stdout.decode().split("\0")
        files = [f for f in listed if f]
        self.assertTrue(any(f.startswith("results/runs/") for f in files), "no committed runs")
        for f in files:
            os.makedirs(os.path.join(root, os.path.dirname(f)), exist_ok=True)
            shutil.copyfile(os.path.join(REPO, f), os.path.join(root, f))
        return files

    def test_committed_tables_are_generated(self):
        tmp = tempfile.mkdtemp(prefix="test_committed_results_")
        cwd = os.getcwd()
        try:
            files = self.committed_copy(tmp)
            out = os.path.join(tmp, "results")  # written over the copies, then compared with the originals
            os.chdir(tmp)
            with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
                rc = pr.main(["--runs", os.path.join("results", "runs"), "--out", out,
                              "--headline-into", os.path.join(tmp, "README.md"),
                              "--td3-curves", os.path.join(tmp, "data", "td3_paper_curves")])
            self.assertEqual(rc, 0)
            tables = [f for f in files if f.startswith("results/") and f.endswith(".md") and f.count("/") == 1]
            self.assertIn("results/README.md", tables)
            for f in tables:
                with open(os.path.join(REPO, f)) as committed, open(os.path.join(out, os.path.basename(f))) as made:
                    self.assertEqual(committed.read(), made.read(),
                                     "%s differs from what ./opac plot makes of the committed runs" % f)
            with open(os.path.join(REPO, "README.md")) as committed, open(os.path.join(tmp, "README.md")) as made:
                self.assertEqual(committed.read(), made.read(), "README.md's headline table is not the generated one")
        finally:
            os.chdir(cwd)
            shutil.rmtree(tmp, ignore_errors=True)

def write_bf16_config(run_dir, preset):
    """A config.yaml of a run at the run default's precision, one thread."""
    with open(os.path.join(run_dir, "config.yaml"), "w") as f:
        f.write("learner:\n  preset: %s\n  precision: bf16\n  bf16_fp32_first_layer: true\n"
                "  bf16_fp32_critic_output: true\n  threads: 1\n" % preset)


class SaleStudyTest(TempDirTest):
    """sale_study.md and its figure on synthetic runs, each flat at a level
    (so each run's score is its level): the cells, the runs still going,
    the td7 check and the default's rule."""

    SEEDS = (0, 200, 872, 2359, 6574)

    def setUp(self):
        super().setUp()
        self.results = os.path.join(self.tmp, "results")
        # opac_mean at the run default's precision: five seeds at 2000-2040.
        self.write_cell("ablations/bf16_fp32_edges", "opac_mean", [2000, 2010, 2020, 2030, 2040])

    def write_cell(self, tree, preset, levels, task="walker2d", going=None):
        """Finished runs at `levels` (the paper's seeds in order); `going`,
        (seed, last step, level) of a run still going."""
        root = os.path.join(self.results, tree)
        for seed, level in zip(self.SEEDS, levels):
            d = write_eval(root, task, preset, seed, [(s, level) for s in range(5000, 300001, 5000)], load=1.0)
            write_bf16_config(d, preset)
        if going is not None:
            seed, last, level = going
            d = write_eval(root, task, preset, seed, [(s, level) for s in range(5000, last + 1, 5000)], done=False)
            write_bf16_config(d, preset)

    def study(self, plots=False):
        out = os.path.join(self.tmp, "out")
        os.makedirs(out, exist_ok=True)
        sale_study.write_sale_study(out, self.results, {"walker2d": 3000, "hopper": 2000}, task_title, plots=plots)
        with open(os.path.join(out, "sale_study.md")) as f:
            return out, f.read()

    def test_cells_runs_going_the_td7_check_and_an_undecided_default(self):
        self.write_cell("runs_bf16", "td7", [5000, 5200])
        self.write_cell("runs_bf16", "opac_sale", [4000], going=(200, 125000, 900))
        out, text = self.study(plots=True)
        self.assertIn("| Walker2d | td7 | `results/runs_bf16` | bf16_fp32_edges, 1 thread | 0, 200 | 5100 [", text)
        self.assertIn("| 2 of 2 (3000) | 5k |", text)
        self.assertIn("| Walker2d | opac_sale | `results/runs_bf16` | bf16_fp32_edges, 1 thread | 0 | 4000 [4000, 4000] |",
                      text)
        self.assertIn("| seed 200 at 125k (900) |", text)
        self.assertIn("td7 on Walker2d at 300,000 steps: seed 0 5000, seed 200 5200, against 4000 (TD7's paper: 5379). "
                      "Passed.", text)
        self.assertIn("Not decided: opac_sale has 1 of 5 finished Walker2d runs", text)
        # The figure of the task with finished runs, named under the table; none of Hopper.
        png = os.path.join(out, "walker2d_sale_study.png")
        with open(png, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        self.assertIn("Figure: `walker2d_sale_study.png`.", text)
        self.assertFalse(os.path.exists(os.path.join(out, "hopper_sale_study.png")))

    def test_td7_below_the_check_is_to_be_explained(self):
        self.write_cell("runs_bf16", "td7", [4500, 3500])
        _, text = self.study()
        self.assertIn("seed 0 4500, seed 200 3500, against 4000", text)
        # Only the seed below it is named.
        self.assertIn("Below it: seed 200, explained in the dated note before the study counts.", text)
        self.assertNotIn("Figure:", text)  # no plots asked for

    def test_opac_sale_above_with_intervals_apart_leaves_the_launch_to_decide(self):
        self.write_cell("runs_bf16", "opac_sale", [4000, 4010, 4020, 4030, 4040])
        _, text = self.study()
        self.assertIn("opac_sale 4020 [", text)
        self.assertIn("against opac_mean 2020 [", text)
        self.assertIn("above with intervals apart; the timed default launch decides the rest, and until it is timed "
                      "the default stays opac_mean.", text)

    def write_launches(self, name, preset, minutes):
        for seed, m in zip(self.SEEDS, minutes):
            write_launch_timing(os.path.join(self.results, "default_launch", name), seed, m, preset=preset)

    def test_the_timed_launch_decides_the_second_clause_both_ways(self):
        self.write_cell("runs_bf16", "opac_sale", [4000, 4010, 4020, 4030, 4040])
        # opac_mean's sets: the latest complete one is today's (8.6 min); a
        # set of opac_sale missing a seed does not count.
        self.write_launches("2026-12-18", "opac_mean", [10.0, 10.0, 10.0, 10.0, 10.0])
        self.write_launches("2026-12-18c", "opac_mean", [8.0, 8.6, 9.0, 6.0, 8.6])
        self.write_launches("2026-12-19", "opac_sale", [5.0, 5.0, 5.0, 5.0])
        _, text = self.study()
        self.assertIn("the timed default launch decides the rest, and until it is timed the default stays "
                      "opac_mean.", text)
        # Slower than today's: the default stays.
        self.write_launches("2026-12-20", "opac_sale", [9.0, 12.0, 10.0, None, 8.0])
        _, text = self.study()
        self.assertIn("above with intervals apart; its timed default launch (`default_launch/2026-12-20`) has a "
                      "median time to 3000 of 10.00 min, against opac_mean's 8.60 min "
                      "(`default_launch/2026-12-18c`): the second clause does not hold, so the default stays "
                      "opac_mean.", text)
        # As fast as today's: both clauses hold.
        self.write_launches("2026-12-21", "opac_sale", [8.6, 7.0, 8.0, 9.0, 12.0])
        _, text = self.study()
        self.assertIn("its timed default launch (`default_launch/2026-12-21`) has a median time to 3000 of 8.60 min, "
                      "against opac_mean's 8.60 min (`default_launch/2026-12-18c`): both clauses hold, so opac_sale "
                      "is to become the launch default.", text)
        # Half the seeds or more short of 3000: not a time, and the clause fails.
        self.write_launches("2026-12-22", "opac_sale", [None, None, None, 5.0, 5.0])
        _, text = self.study()
        self.assertIn("median time to 3000 of not a time (half the seeds or more did not reach 3000)", text)
        self.assertIn("the second clause does not hold", text)

    def test_opac_sale_within_opac_means_interval_leaves_the_default(self):
        self.write_cell("runs_bf16", "opac_sale", [1500, 2000, 2600, 2100, 1900])
        _, text = self.study()
        self.assertIn("not above with intervals apart, so the default stays opac_mean.", text)

    def test_td7_with_policy_checkpoints_is_its_own_cell_and_paired_seed_by_seed(self):
        self.write_cell("runs_bf16", "td7", [1500, 2500, 3000], task="hopper")
        # With checkpoints: seeds 0 and 200 finished (paired with the study's), 872 going (not paired).
        self.write_cell("td7_policy_checkpoints", "td7", [3400, 2400], task="hopper", going=(872, 60000, 1500))
        _, text = self.study()
        self.assertIn("| Hopper | td7 + policy checkpoints | `results/td7_policy_checkpoints` | bf16_fp32_edges, 1 thread "
                      "| 0, 200 | 2900 [", text)
        self.assertIn("| seed 872 at 60k (1500) |", text)
        self.assertIn("| Hopper | td7 | `results/runs_bf16` |", text)
        self.assertIn("## TD7's policy checkpoints", text)
        self.assertIn("| Hopper | 0 | 1500 | 3400 | 1500 | 3400 |", text)
        self.assertIn("| Hopper | 200 | 2500 | 2400 | 2500 | 2400 |", text)
        self.assertNotIn("| Hopper | 872 |", text)  # still going
        self.assertIn("- Hopper, 2 seeds: the IQM is 2900 [2400, 3400] with checkpoints against 2000 [1500, 2500] "
                      "without, intervals overlapping; higher with them on 1 of 2.", text)
        self.assertNotIn("| Walker2d | 0 |", text)  # no checkpoints runs there

    def test_checkpoints_intervals_apart_are_said(self):
        self.write_cell("runs_bf16", "td7", [1500, 1510], task="hopper")
        self.write_cell("td7_policy_checkpoints", "td7", [3400, 3410], task="hopper")
        _, text = self.study()
        self.assertIn("without, intervals apart; higher with them on 2 of 2.", text)

    def test_no_checkpoints_section_without_a_pair(self):
        self.write_cell("runs_bf16", "td7", [5000])
        self.write_cell("td7_policy_checkpoints", "td7", [3400], task="hopper")
        _, text = self.study()
        self.assertNotIn("## TD7's policy checkpoints", text)
        self.assertIn("| Hopper | td7 + policy checkpoints |", text)

    def test_front_readme_lines_between_their_markers(self):
        self.write_cell("runs_bf16", "td7", [5000, 5200], task="hopper", going=(872, 60000, 1500))
        self.write_cell("runs", "sac", [3000, 3100])  # fp32: in sale_study.md, not in the front's table
        out = os.path.join(self.tmp, "out")
        os.makedirs(out)
        front = sale_study.write_sale_study(out, self.results, {"walker2d": 3000, "hopper": 2000}, task_title,
                                            plots=False)
        readme = os.path.join(self.tmp, "README.md")
        with open(readme, "w") as f:
            f.write("# x\n\n<!-- results-sale:begin -->\nold\n<!-- results-sale:end -->\n\nafter\n")
        self.assertEqual(results_index.write_front_readme(readme, [], [], front), 0)
        with open(readme) as f:
            text = f.read()
        self.assertNotIn("\nold\n", text)
        self.assertTrue(text.endswith("<!-- results-sale:end -->\n\nafter\n"))
        self.assertIn("| Walker2d | opac_mean | 5 | 2020 [", text)
        self.assertIn("| Hopper | td7 | 2 | 5100 [", text)
        self.assertIn("| 2 of 2 (2000) | 5k | seed 872 at 60k (1500) |", text)
        self.assertNotIn("| sac |", text)
        self.assertIn("- The td7 check: Not yet made: no finished td7 run on Walker2d.", text)
        self.assertIn("- The launch default: Not decided: opac_sale has 0 of 5 finished Walker2d runs", text)
        self.assertIn("[results/sale_study.md](results/sale_study.md)", text)
        with open(os.path.join(out, "sale_study.md")) as f:
            self.assertIn("| Walker2d | sac | `results/runs` |", f.read())


if __name__ == "__main__":
    unittest.main()
