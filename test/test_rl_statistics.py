#!/usr/bin/python3
"""Tests of scripts/rl_statistics.py on synthetic scores whose answers are
known in closed form. Plain unittest (catkin_add_nosetests runs it)."""
import os
import sys
import unittest

sys.dont_write_bytecode = True  # leave no __pycache__ in scripts/
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scripts"))

import numpy as np  # noqa: E402

import rl_statistics as st  # noqa: E402


class ScoreTest(unittest.TestCase):
    def test_score_is_the_mean_over_the_last_50000_steps(self):
        steps = np.arange(5000, 300001, 5000)
        # returns = step: the mean of 255,000 ... 300,000 (ten evaluations)
        self.assertAlmostEqual(st.run_score(steps, steps.astype(float)), 277500.0)
        self.assertEqual(list(st.score_steps(steps)), list(range(255000, 300001, 5000)))

    def test_a_run_shorter_than_the_window_averages_all_of_it(self):
        self.assertAlmostEqual(st.run_score([5000, 10000], [1.0, 3.0]), 2.0)
        self.assertIsNone(st.run_score([], []))


class IqmTest(unittest.TestCase):
    def test_iqm_is_the_mean_of_the_middle_half(self):
        self.assertAlmostEqual(st.iqm([8, 1, 7, 2, 6, 3, 5, 4]), 4.5)  # mean of 3, 4, 5, 6

    def test_one_outlier_in_four_is_cut(self):
        self.assertAlmostEqual(st.iqm([0.0, 10.0, 10.0, 10.0]), 10.0)
        self.assertAlmostEqual(st.iqm([10.0, 10.0, 10.0, 1e9]), 10.0)

    def test_no_scores_is_an_error(self):
        with self.assertRaises(ValueError):
            st.iqm([])


class BootstrapTest(unittest.TestCase):
    def test_one_run_per_task_has_no_spread(self):
        point, (lo, hi) = st.iqm_with_interval([[3.0], [5.0]], resamples=200)
        self.assertAlmostEqual(point, 4.0)
        self.assertEqual((lo, hi), (4.0, 4.0))

    def test_two_runs_resample_to_their_four_outcomes(self):
        # Resampling {0, 1} twice with replacement: means 0, 0.5, 0.5, 1 with
        # probabilities 1/4, 1/2, 1/4 (the IQM of two runs is their mean).
        dist = st.stratified_bootstrap(lambda d: d[0][0].mean(axis=1), [([0.0, 1.0],)], resamples=10000)
        self.assertEqual(sorted(set(dist.tolist())), [0.0, 0.5, 1.0])
        self.assertAlmostEqual(float(np.mean(dist == 0.0)), 0.25, delta=0.02)
        self.assertAlmostEqual(float(np.mean(dist == 0.5)), 0.50, delta=0.02)
        self.assertEqual(st.percentile_interval(dist), (0.0, 1.0))

    def test_resampling_stays_within_each_task(self):
        # Task A's runs are all 0, task B's all 10: every resample keeps five
        # of each, so the mean of the pooled runs is always 5.
        dist = st.stratified_bootstrap(lambda d: np.hstack([t[0] for t in d]).mean(axis=1),
                                       [([0.0] * 5,), ([10.0] * 5,)], resamples=500)
        self.assertTrue(np.all(dist == 5.0))

    def test_the_same_runs_give_the_same_interval(self):
        scores = [[1.0, 4.0, 2.0, 8.0, 5.0], [3.0, 3.5, 9.0, 1.0, 2.0]]
        self.assertEqual(st.iqm_with_interval(scores, resamples=2000), st.iqm_with_interval(scores, resamples=2000))
        point, (lo, hi) = st.iqm_with_interval(scores, resamples=2000)
        self.assertLessEqual(lo, point)
        self.assertLessEqual(point, hi)
        self.assertLess(lo, hi)

    def test_the_interval_of_a_mean_matches_the_normal_approximation(self):
        # 400 standard normal scores: the bootstrap interval of their mean is
        # the sample mean +- 1.96 s / sqrt(n) to within a few per cent.
        x = np.random.default_rng(7).standard_normal(400)
        dist = st.stratified_bootstrap(lambda d: d[0][0].mean(axis=1), [(x,)], resamples=10000)
        lo, hi = st.percentile_interval(dist)
        half = 1.96 * x.std(ddof=1) / np.sqrt(len(x))
        self.assertAlmostEqual(lo, x.mean() - half, delta=0.1 * half)
        self.assertAlmostEqual(hi, x.mean() + half, delta=0.1 * half)


class ImprovementTest(unittest.TestCase):
    def test_probability_greater_counts_pairs_and_half_ties(self):
        self.assertEqual(st.probability_greater([5, 6], [1, 2, 3]), 1.0)
        self.assertEqual(list(st.probability_greater([[5, 6], [1, 2]], [[1, 2], [5, 6]])), [1.0, 0.0])  # per row
        self.assertEqual(st.probability_greater([1, 2], [5, 6]), 0.0)
        self.assertEqual(st.probability_greater([1, 3], [2]), 0.5)
        self.assertEqual(st.probability_greater([2, 2], [2, 2]), 0.5)
        self.assertAlmostEqual(st.probability_greater([1, 2, 3], [2]), 0.5)  # 0 + 1/2 + 1 over 3

    def test_improvement_is_averaged_over_tasks(self):
        # task 1: x always ahead (1); task 2: x never ahead (0): 0.5 overall.
        p, (lo, hi) = st.probability_of_improvement([[5, 6], [1, 2]], [[1, 2], [5, 6]], resamples=500)
        self.assertEqual(p, 0.5)
        self.assertEqual((lo, hi), (0.5, 0.5))  # each resample keeps each task's order

    def test_overlapping_runs_have_an_interval_around_the_point(self):
        x, y = [[1.0, 4.0, 6.0, 8.0]], [[2.0, 3.0, 5.0, 7.0]]
        p, (lo, hi) = st.probability_of_improvement(x, y, resamples=2000)
        self.assertAlmostEqual(p, 9.0 / 16.0)
        self.assertLess(lo, p)
        self.assertGreater(hi, p)

    def test_different_tasks_are_an_error(self):
        with self.assertRaises(ValueError):
            st.probability_of_improvement([[1.0]], [[1.0], [2.0]])


class ThresholdTest(unittest.TestCase):
    def test_first_reach_is_the_first_evaluation_at_or_above(self):
        steps, returns, walls = [5000, 10000, 15000, 20000], [100, 3000, 2000, 3500], [1.0, 2.0, 3.0, 4.0]
        self.assertEqual(st.first_reach(steps, returns, 3000, walls), (10000, 2.0))
        self.assertEqual(st.first_reach(steps, returns, 3001, walls), (20000, 4.0))
        self.assertEqual(st.first_reach(steps, returns, 4000, walls), (None, None))
        self.assertEqual(st.first_reach(steps, returns, 3000), (10000, None))

    def test_runs_that_never_reach_count_as_latest(self):
        self.assertEqual(st.median_reach([10, None, 30]), 30)
        self.assertEqual(st.median_reach([10, 20, 30, None]), 25.0)
        self.assertIsNone(st.median_reach([10, 20, None, None]))
        self.assertIsNone(st.median_reach([]))

    def test_rounding_down(self):
        self.assertEqual(st.round_down(3335.2, 500), 3000)
        self.assertEqual(st.round_down(1000.0, 500), 1000)


class NormaliserTest(unittest.TestCase):
    def test_the_reference_mean_over_the_same_steps(self):
        ref_steps = [0, 5000, 10000, 15000]
        ref = [[0.0, 10.0, 20.0, 30.0], [0.0, 30.0, 40.0, 50.0]]  # seed means 0, 20, 30, 40
        self.assertAlmostEqual(st.normaliser(ref_steps, ref, [5000, 10000]), 25.0)
        self.assertAlmostEqual(st.normaliser(ref_steps, ref, [12000]), 30.0)  # the point at or before
        self.assertIsNone(st.normaliser(ref_steps, ref, [0]))  # mean 0: nothing to divide by
        self.assertIsNone(st.normaliser([5000], [[1.0]], [0]))  # before the curve


if __name__ == "__main__":
    unittest.main()
