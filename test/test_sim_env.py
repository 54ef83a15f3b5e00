#!/usr/bin/python3
"""rostest of opac.SimEnv against lockstep mujoco_sim nodes (test/sim_env.test).

  Spaces          shapes, bounds, dtype and sample() of the task's spaces
  InProcess       the first observation and 100 steps (half_cheetah), and a
                  walker2d episode to its termination, equal the in-process
                  task's for the same seed and actions, bit for bit
                  (opac_print_trajectory prints those)
  BadActions      wrong shapes, NaN, Inf and non-numbers raise ValueError
                  and reach no sim
  Episodes        truncation at the episode limit, stepping an ended episode
                  or before reset, seeds, bad seeds and options
  NoAnswer        a sim that is not there, and one that never answers a
                  step, raise NodeTimeoutError; a realtime sim is refused
  Example         examples/balance_inverted_pendulum.py balances for 1000 steps
"""
import os
import subprocess
import sys
import time
import unittest

import numpy as np
import rospkg
import rospy
import rostest

from built_binaries import binary
from std_msgs.msg import Float64MultiArray

import opac
from opac.msg import Observation
from opac.srv import GetTaskInfo, GetTaskInfoResponse, Reset, ResetResponse

TIMEOUT = 30.0  # seconds for any one sim to come up or answer


def in_process_trajectory(task, seed, actions, episode_limit=1000):
    """(first observation, [(reward, terminated, truncated, observation)]) of the in-process task."""
    helper = binary("opac_print_trajectory")
    lines = "".join(" ".join(repr(float(x)) for x in a) + "\n" for a in actions)
    out = subprocess.run([helper, task, str(seed), str(episode_limit)], input=lines, capture_output=True,
                         text=True, check=True, timeout=60).stdout.splitlines()
    first = out[0].split()
    assert first[0] == "reset", out[0]
    steps = []
    for line in out[1:]:
        f = line.split()
        steps.append((float(f[1]), f[2] == "1", f[3] == "1", [float(x) for x in f[4:]]))
    return [float(x) for x in first[1:]], steps


def sim_trajectory(env, seed, actions):
    """The same through SimEnv, until the episode ends or the actions run out."""
    obs, _ = env.reset(seed=seed)
    steps = []
    for a in actions:
        o, reward, terminated, truncated, _ = env.step(a)
        steps.append((reward, terminated, truncated, o.tolist()))
        if terminated or truncated:
            break
    return obs.tolist(), steps


class MuteSim:
    """A sim in `namespace` that comes up (services, topics) but never answers a command."""

    def __init__(self, namespace, obs_dim=17, act_dim=6):
        self.obs_dim = obs_dim
        self.act_dim = act_dim
        self.observation = rospy.Publisher(namespace + "/observation", Observation, queue_size=10, latch=True)
        self.observation.publish(Observation(episode=1, observation=[0.0] * obs_dim))
        self.commands = rospy.Subscriber(namespace + "/command", Float64MultiArray, lambda msg: None)
        self.info = rospy.Service(namespace + "/get_task_info", GetTaskInfo, self.on_info)
        self.reset = rospy.Service(namespace + "/reset", Reset, self.on_reset)

    def on_info(self, _):
        return GetTaskInfoResponse(success=True, task="mute", obs_dim=self.obs_dim, act_dim=self.act_dim,
                                   actuator_names=["a%d" % i for i in range(self.act_dim)], dt=0.05,
                                   episode_limit=1000, mode="lockstep")

    def on_reset(self, _):
        return ResetResponse(success=True, observation=Observation(episode=1, observation=[0.0] * self.obs_dim))

    def close(self):
        self.observation.unregister()
        self.commands.unregister()
        self.info.shutdown()
        self.reset.shutdown()


class SimEnvTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.cheetah = opac.SimEnv("cheetah", timeout=TIMEOUT)

    # ---- Spaces -------------------------------------------------------------
    def test_spaces_describe_the_task(self):
        env = self.cheetah
        self.assertEqual(env.task, "half_cheetah")
        self.assertEqual(env.dt, 0.05)
        self.assertEqual(env.episode_limit, 1000)
        self.assertEqual(len(env.actuator_names), 6)
        obs, act = env.observation_space, env.action_space
        self.assertEqual(obs.shape, (17,))
        self.assertEqual(act.shape, (6,))
        self.assertEqual(obs.dtype, np.float64)
        self.assertEqual(act.dtype, np.float64)
        self.assertTrue(np.all(act.low == -1.0) and np.all(act.high == 1.0))
        self.assertTrue(np.all(np.isneginf(obs.low)) and np.all(np.isposinf(obs.high)))
        for _ in range(20):
            a = act.sample()
            self.assertEqual(a.shape, (6,))
            self.assertTrue(np.all(a >= -1.0) and np.all(a <= 1.0))
            self.assertTrue(act.contains(a))
        o, _ = env.reset(seed=0)
        self.assertEqual(o.shape, (17,))
        self.assertEqual(o.dtype, np.float64)
        self.assertTrue(obs.contains(o))

    # ---- InProcess ----------------------------------------------------------
    def test_first_observation_and_100_steps_equal_the_in_process_task(self):
        actions = np.random.default_rng(1).uniform(-1, 1, size=(100, 6))
        first, steps = sim_trajectory(self.cheetah, 12345, actions)
        want_first, want_steps = in_process_trajectory("half_cheetah", 12345, actions)
        self.assertEqual(first, want_first)
        self.assertEqual(len(steps), 100)
        self.assertEqual(len(want_steps), 100)
        for k, (got, want) in enumerate(zip(steps, want_steps)):
            self.assertEqual(got, want, "step %d" % (k + 1))
        self.assertFalse(any(s[1] or s[2] for s in steps))

    def test_a_walker_episode_terminates_where_the_in_process_task_does(self):
        with opac.SimEnv("walker", timeout=TIMEOUT) as env:
            actions = np.random.default_rng(2).uniform(-1, 1, size=(1000, 6))
            first, steps = sim_trajectory(env, 7, actions)
        want_first, want_steps = in_process_trajectory("walker2d", 7, actions)
        self.assertEqual(first, want_first)
        self.assertEqual(steps, want_steps)
        self.assertTrue(steps[-1][1], "random actions did not make the walker fall in 1000 steps")
        self.assertFalse(steps[-1][2])

    # ---- BadActions ---------------------------------------------------------
    def test_bad_actions_raise_value_error_and_are_not_sent(self):
        env = self.cheetah
        _, info = env.reset(seed=4)
        rejected = info["rejected_commands"]
        bad = {
            "too short": [0.0] * 5,
            "too long": [0.0] * 7,
            "two-dimensional": [[0.0] * 6],
            "a scalar": 0.5,
            "None": None,
            "words": ["left"] * 6,
            "NaN": [0.0, 0.0, float("nan"), 0.0, 0.0, 0.0],
            "Inf": [0.0, 0.0, 0.0, float("inf"), 0.0, 0.0],
            "-Inf": np.array([-np.inf, 0, 0, 0, 0, 0]),
        }
        for what, action in bad.items():
            with self.assertRaises(ValueError, msg=what) as raised:
                env.step(action)
            self.assertTrue(str(raised.exception), what)
        with self.assertRaisesRegex(ValueError, "shape"):
            env.step([0.0] * 5)
        with self.assertRaisesRegex(ValueError, r"\[2\].*NaN|\[2\].*nan"):
            env.step([0.0, 0.0, float("nan"), 0.0, 0.0, 0.0])
        # The sim saw none of them: its first step comes next, and it refused nothing.
        _, _, _, _, info = env.step(np.zeros(6))
        self.assertEqual(info["step"], 1)
        self.assertEqual(info["rejected_commands"], rejected)

    # ---- Episodes -----------------------------------------------------------
    def test_truncation_comes_at_the_episode_limit(self):
        with opac.SimEnv("short", timeout=TIMEOUT) as env:
            self.assertEqual(env.episode_limit, 20)
            with self.assertRaisesRegex(opac.SimError, "reset"):
                env.step(np.zeros(6))
            env.reset(seed=1)
            for k in range(1, 20):
                _, _, terminated, truncated, info = env.step(np.zeros(6))
                self.assertEqual(info["step"], k)
                self.assertFalse(terminated or truncated, "step %d" % k)
            _, _, terminated, truncated, info = env.step(np.zeros(6))
            self.assertEqual(info["step"], 20)
            self.assertTrue(truncated)
            self.assertFalse(terminated)
            with self.assertRaisesRegex(opac.SimError, "reset"):
                env.step(np.zeros(6))
            _, info = env.reset()
            self.assertEqual(env.step(np.zeros(6))[4]["step"], 1)

    def test_a_seed_repeats_its_episodes(self):
        env = self.cheetah

        def starts():
            return [env.reset(seed=9)[0]] + [env.reset()[0] for _ in range(2)]

        a, b = starts(), starts()
        for x, y in zip(a, b):
            self.assertEqual(x.tolist(), y.tolist())
        self.assertNotEqual(a[0].tolist(), a[1].tolist())
        self.assertNotEqual(a[1].tolist(), a[2].tolist())
        self.assertEqual(env.reset(seed=9)[1]["seed"], 9)

    def test_bad_seeds_and_options_raise_value_error(self):
        env = self.cheetah
        obs, _ = env.reset(seed=3)
        for seed in (-1, 2**64, 1.5, "3", True):
            with self.assertRaises(ValueError, msg=repr(seed)):
                env.reset(seed=seed)
        with self.assertRaisesRegex(ValueError, "options"):
            env.reset(seed=3, options={"noise": 0.1})
        # The episode that was running goes on.
        self.assertEqual(env.step(np.zeros(6))[4]["step"], 1)
        self.assertEqual(env.reset(seed=3, options={})[0].tolist(), obs.tolist())

    # ---- NoAnswer -----------------------------------------------------------
    def test_a_sim_that_is_not_there_times_out(self):
        start = time.monotonic()
        with self.assertRaisesRegex(opac.NodeTimeoutError, "/nobody"):
            opac.SimEnv("/nobody", timeout=0.5)
        self.assertLess(time.monotonic() - start, TIMEOUT)

    def test_a_sim_that_does_not_answer_a_step_times_out(self):
        mute = MuteSim("/mute")
        try:
            env = opac.SimEnv("/mute", timeout=1.0)
            env.reset(seed=0)
            with self.assertRaisesRegex(opac.NodeTimeoutError, "/mute.*step 1"):
                env.step(np.zeros(6))
            self.assertTrue(issubclass(opac.NodeTimeoutError, TimeoutError))
            env.close()
        finally:
            mute.close()

    def test_a_realtime_sim_is_refused(self):
        with self.assertRaisesRegex(opac.SimError, "realtime"):
            opac.SimEnv("realtime", timeout=TIMEOUT)

    # ---- Example ------------------------------------------------------------
    def test_the_pendulum_example_balances(self):
        script = os.path.join(rospkg.RosPack().get_path("opac"), "examples", "balance_inverted_pendulum.py")
        run = subprocess.run([sys.executable, script, "--ns", "/pendulum", "--episodes", "2"], capture_output=True,
                             text=True, timeout=120)
        self.assertEqual(run.returncode, 0, run.stderr)
        episodes = [line for line in run.stdout.splitlines() if line.startswith("episode")]
        self.assertEqual(len(episodes), 2, run.stdout)
        for line in episodes:
            self.assertIn("1000 steps", line)


if __name__ == "__main__":
    rospy.init_node("test_sim_env")
    rostest.rosrun("opac", "sim_env", SimEnvTest)
