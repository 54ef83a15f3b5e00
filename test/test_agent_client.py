#!/usr/bin/python3
"""rostest of opac.AgentClient and opac_cli against running agents (test/agent_client.test).

Two agents of one configuration and seed, but for total_steps: /opac_a
(1,000,000, so that it trains on while opac_cli, slow to start, pauses it)
and /opac_b (4000), each over its own lockstep inverted_pendulum sims. The
cases run in the order of their numbers and build on each other:

  01  the status before training: state idle
  02  refusals raise AgentError with the node's message and change nothing
  03  /opac_a trains, is refused a load ("call /opac_a/pause first"), pauses
      (state paused, all state kept) and continues to step 1500
  04  /opac_b trains 1500 steps without a pause: both runs are bit-identical
      (evaluations, losses, counters, eval.csv)
  05  a paused agent loads a checkpoint
  06  opac_cli: status, evaluate, save, load, train, watch, pause, and its
      exit status on refusals (1), bad usage (2) and when no agent answers (3)
  07  /opac_b trains to the end: state finished, and a further train is refused
"""
import csv
import os
import re
import shutil
import subprocess
import unittest

import rospy
import rostest

import opac

TIMEOUT = 60.0         # seconds for the agents to come up or a status to come
TRAIN_TIMEOUT = 300.0  # seconds for a training run of this file
TOTAL_A = 1000000      # as agent_client.test sets total_steps
TOTAL_B = 4000
PAUSE_AT_MOST = 1500   # the first run's length


def eval_rows(path):
    """eval.csv without its wall times: (step, mean, std, min, max) per row."""
    with open(path) as f:
        return [(r["step"], r["mean"], r["std"], r["min"], r["max"]) for r in csv.DictReader(f)]


def same_run_fields(s):
    """The fields of a status that a bit-identical run reproduces."""
    return (s.step, s.episode, s.updates, s.last_episode_return, s.last_episode_length, s.alpha, s.critic_loss,
            s.actor_loss, s.last_evaluation_step, s.last_evaluation_mean, s.last_evaluation_std)


def cli(*args):
    """rosrun opac opac_cli ARGS: (exit status, stdout, stderr)."""
    run = subprocess.run(["rosrun", "opac", "opac_cli"] + list(args), stdin=subprocess.DEVNULL,
                         capture_output=True, text=True, timeout=TRAIN_TIMEOUT)
    # rosrun's own search warns about the workspace link inside the checkout.
    stderr = "\n".join(line for line in run.stderr.splitlines() if not line.startswith("find: "))
    return run.returncode, run.stdout, stderr


class AgentClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.a = opac.AgentClient("/opac_a", timeout=TIMEOUT)
        cls.b = opac.AgentClient("/opac_b", timeout=TIMEOUT)
        cls.log_root = rospy.get_param("~log_root")
        # The agents' shared checkpoint folder (~checkpoint_dir): the only
        # place their services save to and load from.
        cls.dir = os.path.join(cls.log_root, "checkpoints")
        os.makedirs(cls.dir, exist_ok=True)
        cls.checkpoint_b = None

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir, ignore_errors=True)

    def fresh_status(self, agent):
        return agent.wait_for_status(lambda s: True, since=rospy.Time.now(), timeout=TIMEOUT)

    # -------------------------------------------------------------------------
    def test_01_status_before_training(self):
        for agent, total in ((self.a, TOTAL_A), (self.b, TOTAL_B)):
            s = agent.status()
            self.assertEqual(s.task, "inverted_pendulum")
            self.assertEqual(s.preset, "opac_mean")
            self.assertEqual(s.state, "idle")
            self.assertFalse(s.training)
            self.assertEqual(s.step, 0)
            self.assertEqual(s.total_steps, total)

    def test_02_refusals_raise_agent_error_and_change_nothing(self):
        with self.assertRaisesRegex(opac.AgentError, "nothing to pause.*idle") as e:
            self.a.pause()
        self.assertEqual(e.exception.service, "/opac_a/pause")
        with self.assertRaisesRegex(opac.AgentError, "exceeds"):
            self.a.train(TOTAL_A + 1)
        with self.assertRaisesRegex(opac.AgentError, r"episodes must be in \[1, 10000\]"):
            self.a.evaluate(10001)
        missing = os.path.join(self.dir, "missing.bin")
        with self.assertRaisesRegex(opac.AgentError, "missing.bin"):
            self.a.load(missing)
        # Bad arguments are refused before anything is sent.
        for bad in (-1, 1.5, "10", True):
            with self.assertRaises(ValueError, msg=repr(bad)):
                self.a.train(bad)
        with self.assertRaises(ValueError):
            self.a.evaluate(0)
        with self.assertRaises(ValueError):
            self.a.load("")
        with self.assertRaisesRegex(opac.NodeTimeoutError, "/nobody/train"):
            opac.AgentClient("/nobody", timeout=0.5).train(1)
        s = self.fresh_status(self.a)
        self.assertEqual((s.state, s.step), ("idle", 0))

    def test_03_pause_stops_training_and_train_continues(self):
        self.assertIn("to step %d" % PAUSE_AT_MOST, self.a.train(PAUSE_AT_MOST))
        with self.assertRaisesRegex(opac.AgentError, "call /opac_a/pause first"):
            self.a.load(os.path.join(self.dir, "any.bin"))
        with self.assertRaisesRegex(opac.AgentError, "already training.*/opac_a/pause"):
            self.a.train(10)
        message = self.a.pause()
        paused_at = int(re.search(r"paused at step (\d+)", message).group(1))
        self.assertLess(paused_at, PAUSE_AT_MOST, message)
        self.assertIn("/opac_a/train continues", message)

        s = self.fresh_status(self.a)
        self.assertEqual(s.state, "paused")
        self.assertFalse(s.training)
        self.assertEqual(s.step, paused_at)
        with self.assertRaisesRegex(opac.AgentError, "nothing to pause.*paused"):
            self.a.pause()
        # Evaluating and saving leave the paused run alone.
        self.assertEqual(len(self.a.evaluate(2).returns), 2)
        self.assertTrue(os.path.exists(self.a.save(os.path.join(self.dir, "paused.bin"))))
        self.assertEqual(same_run_fields(self.fresh_status(self.a)), same_run_fields(s))

        self.a.train(PAUSE_AT_MOST - paused_at)
        s = self.a.wait_until_stopped(timeout=TRAIN_TIMEOUT)
        self.assertEqual((s.state, s.step), ("idle", PAUSE_AT_MOST))

    def test_04_a_paused_and_resumed_run_equals_an_unpaused_one(self):
        self.b.train(PAUSE_AT_MOST)
        sb = self.b.wait_until_stopped(timeout=TRAIN_TIMEOUT)
        sa = self.fresh_status(self.a)
        self.assertEqual(sb.step, PAUSE_AT_MOST)
        self.assertEqual(same_run_fields(sa), same_run_fields(sb))
        self.assertGreater(sa.updates, 0)
        ea, eb = self.a.evaluate(5), self.b.evaluate(5)
        self.assertEqual(ea.returns, eb.returns)
        self.assertEqual(ea.lengths, eb.lengths)
        rows_a = eval_rows(os.path.join(self.log_root, "opac_a", "eval.csv"))
        rows_b = eval_rows(os.path.join(self.log_root, "opac_b", "eval.csv"))
        self.assertEqual([r[0] for r in rows_a], ["500", "1000", "1500"])
        self.assertEqual(rows_a, rows_b)
        # The policy to deploy: the best of those evaluations (the earliest of ties) and its best.bin.
        means = [float(r[1]) for r in rows_a]
        step, mean, path = self.a.best()
        self.assertEqual(step, int(rows_a[means.index(max(means))][0]))
        self.assertAlmostEqual(mean, max(means), places=5)
        self.assertEqual(os.path.basename(path), "best.bin")
        self.assertEqual(os.path.realpath(os.path.dirname(path)), os.path.realpath(os.path.join(self.log_root, "opac_a")))
        self.assertTrue(os.path.exists(path))
        type(self).checkpoint_b = self.b.save(os.path.join(self.dir, "b1500.bin"))

    def test_05_a_paused_agent_loads_a_checkpoint(self):
        self.assertIsNotNone(self.checkpoint_b, "needs test_04")
        self.b.train(0)
        self.b.pause()
        self.assertEqual(self.fresh_status(self.b).state, "paused")
        self.assertIn("step %d" % PAUSE_AT_MOST, self.b.load(self.checkpoint_b))
        s = self.fresh_status(self.b)
        self.assertEqual((s.state, s.step), ("idle", PAUSE_AT_MOST))

    def test_06_the_command_line(self):
        rc, out, err = cli("--ns", "/opac_a", "status")
        self.assertEqual(rc, 0, err)
        self.assertIn("/opac_a: inverted_pendulum opac_mean, idle", out)
        self.assertIn("step %d of %d" % (PAUSE_AT_MOST, TOTAL_A), out)

        rc, out, err = cli("--ns", "/opac_a", "evaluate", "2")
        self.assertEqual(rc, 0, err)
        self.assertRegex(out, r"returns: \S+ \S+\n")
        self.assertIn("over 2 episodes", out)

        for args, says in ((["pause"], "nothing to pause"), (["train", str(TOTAL_A + 1)], "exceeds"),
                           (["load", os.path.join(self.dir, "missing.bin")], "missing.bin")):
            rc, out, err = cli("--ns", "/opac_a", *args)
            self.assertEqual(rc, 1, args)
            self.assertIn(says, err)
            self.assertIn("refused by /opac_a/", err)
        rc, _, err = cli("--ns", "/opac_a", "evaluate", "0")
        self.assertEqual(rc, 2, err)
        rc, _, err = cli("--ns", "/nobody", "--timeout", "0.5", "status")
        self.assertEqual(rc, 3)
        self.assertIn("/nobody", err)

        path = os.path.join(self.dir, "cli.bin")
        rc, out, err = cli("--ns", "/opac_a", "save", path, "--replay-buffer")
        self.assertEqual((rc, out), (0, "saved %s\n" % path), err)
        rc, out, err = cli("--ns", "/opac_a", "load", path)
        self.assertEqual(rc, 0, err)
        self.assertIn("step %d" % PAUSE_AT_MOST, out)

        rc, out, err = cli("--ns", "/opac_a", "train", "100")
        self.assertEqual(rc, 0, err)
        self.assertIn("to step %d" % (PAUSE_AT_MOST + 100), out)
        rc, out, err = cli("--ns", "/opac_a", "watch", "--until-stopped")
        self.assertEqual(rc, 0, err)
        lines = out.splitlines()
        self.assertTrue(lines, "watch printed nothing")
        self.assertRegex(lines[-1], r"^idle \| step %d/%d" % (PAUSE_AT_MOST + 100, TOTAL_A))

        # A run to total_steps outlasts the commands below by far.
        rc, out, err = cli("--ns", "/opac_a", "train", "0")
        self.assertEqual(rc, 0, err)
        self.a.wait_for_status(lambda s: s.state == "training", since=rospy.Time.now())
        for args, says in ((["train", "10"], "already training"), (["load", path], "call /opac_a/pause first")):
            rc, out, err = cli("--ns", "/opac_a", *args)
            self.assertEqual(rc, 1, args)
            self.assertIn(says, err)
        rc, out, err = cli("--ns", "/opac_a", "pause")
        self.assertEqual(rc, 0, err)
        self.assertIn("paused at step", out)
        rc, out, err = cli("--ns", "/opac_a", "status")
        self.assertIn("/opac_a: inverted_pendulum opac_mean, paused", out)

    def test_07_training_to_the_end_finishes_the_run(self):
        self.b.train(0)
        s = self.b.wait_until_stopped(timeout=TRAIN_TIMEOUT)
        self.assertEqual((s.state, s.step), ("finished", TOTAL_B))
        with self.assertRaisesRegex(opac.AgentError, "complete"):
            self.b.train(1)
        with self.assertRaisesRegex(opac.AgentError, "nothing to pause.*finished"):
            self.b.pause()
        rc, out, err = cli("--ns", "/opac_b", "train", "1")
        self.assertEqual(rc, 1)
        self.assertIn("complete", err)


if __name__ == "__main__":
    rospy.init_node("test_agent_client")
    log_root = rospy.get_param("~log_root")
    rostest.rosrun("opac", "agent_client", AgentClientTest)  # exits 1 if a case failed
    # The agents' logs stay for a failed run to be looked into.
    if log_root.startswith("/tmp/opac_agent_client_test"):
        shutil.rmtree(log_root, ignore_errors=True)
