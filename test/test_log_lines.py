#!/usr/bin/python3
"""rostest: the nodes' log lines reach a pipe as they are written (test/log_lines.test).

Written into a pipe, stdout is block-buffered unless the process says
otherwise: a line would wait there for kilobytes more. The tests start the
nodes with their stdout on pipes and expect each line while the node is
still running:
  - the node executables: the sims' start-up lines, the agent's start-up
    line, and the agent's progress lines of a short training run;
  - the training launch, as `./opac train ... | tee` runs it, once with the
    sims and the agent as nodelets in `nodelet`'s own manager executable
    (the default) and once as processes: a progress line arrives through
    the pipe while the launch runs.
"""
import os
import selectors
import shutil
import signal
import subprocess
import time
import unittest

import rospy
import rostest

from built_binaries import binary

import opac

TIMEOUT = 60.0  # seconds for a node to come up or a line to arrive



class PipedProcess:
    """A command started with its stdout (and stderr) on a pipe, read line by line."""

    def __init__(self, command):
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, bufsize=0)
        self.selector = selectors.DefaultSelector()
        self.selector.register(self.process.stdout, selectors.EVENT_READ)
        self.pending = b""
        self.lines = []

    def wait_for_line(self, part, timeout=TIMEOUT):
        """The first line (from the start) that contains `part`; None if none comes in time."""
        deadline = time.monotonic() + timeout
        seen = 0
        while True:
            for line in self.lines[seen:]:
                if part in line:
                    return line
            seen = len(self.lines)
            left = deadline - time.monotonic()
            if left <= 0 or not self.selector.select(left):
                return None
            chunk = os.read(self.process.stdout.fileno(), 65536)
            if not chunk:
                return None  # the node exited
            self.pending += chunk
            *complete, self.pending = self.pending.split(b"\n")
            self.lines.extend(line.decode(errors="replace") for line in complete)

    def stop(self):
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=TIMEOUT)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.selector.close()
        self.process.stdout.close()


def PipedNode(name, *args):
    """One of the package's node executables on a pipe."""
    return PipedProcess([binary(name)] + list(args))


class LogLinesTest(unittest.TestCase):
    def test_sim_and_agent_lines_arrive_through_a_pipe_while_they_run(self):
        nodes = []
        log_dir = "/tmp/opac_test_log_lines_%d" % os.getpid()
        try:
            for ns in ("pipe_train", "pipe_eval"):
                sim = PipedNode("mujoco_sim", "__ns:=" + ns, "__name:=sim", "_task:=inverted_pendulum",
                                "_publish_tf:=false", "_publish_markers:=false")
                nodes.append(sim)
                line = sim.wait_for_line("mujoco_sim: task inverted_pendulum")
                self.assertIsNotNone(line, "no start-up line from the sim in %s: %r" % (ns, sim.lines))
                self.assertIsNone(sim.process.poll())

            rospy.set_param("/pipe_agent/learner", {"hidden": [32, 32], "batch_size": 32})
            rospy.set_param("/pipe_agent/trainer", {"random_steps": 100, "total_steps": 400, "eval_interval": 0,
                                                    "progress_interval_s": 0.2})
            agent = PipedNode("opac_agent", "__name:=pipe_agent", "_task:=inverted_pendulum",
                              "_train_namespace:=/pipe_train", "_eval_namespace:=/pipe_eval",
                              "_service_namespace:=/pipe", "_log_dir:=" + log_dir)
            nodes.append(agent)
            line = agent.wait_for_line("opac_agent: opac_mean on inverted_pendulum")
            self.assertIsNotNone(line, "no start-up line from the agent: %r" % agent.lines)

            opac.AgentClient("/pipe", timeout=TIMEOUT).train(300)
            # The last progress line of the run, written when train() ends.
            line = agent.wait_for_line("step 300/400")
            self.assertIsNotNone(line, "no progress line from the agent: %r" % agent.lines)
            self.assertIsNone(agent.process.poll())
        finally:
            for node in reversed(nodes):
                node.stop()
            shutil.rmtree(log_dir, ignore_errors=True)


class LaunchThroughAPipeTest(unittest.TestCase):
    """train.launch on InvertedPendulum with its output on a pipe: the
    agent's first progress line (written every progress_interval_s, 5 s)
    must come through while the launch still runs."""

    def progress_line_through_a_pipe(self, nodelets):
        log_dir = "/tmp/opac_test_launch_pipe_%d_%s" % (os.getpid(), nodelets)
        launch = PipedProcess(["roslaunch", "opac", "train.launch", "task:=inverted_pendulum",
                               "nodelets:=%s" % nodelets, "log_dir:=" + log_dir])
        try:
            line = launch.wait_for_line(" steps/s | ")
            self.assertIsNotNone(line, "no progress line came through the pipe (nodelets:=%s): %r"
                                 % (nodelets, launch.lines[-20:]))
            self.assertIsNone(launch.process.poll(), "the launch ended before its progress line came")
        finally:
            launch.stop()
            shutil.rmtree(log_dir, ignore_errors=True)

    def test_nodelets_progress_line_arrives_while_the_launch_runs(self):
        self.progress_line_through_a_pipe("true")

    def test_processes_progress_line_arrives_while_the_launch_runs(self):
        self.progress_line_through_a_pipe("false")


class AllLogLinesTests(LogLinesTest, LaunchThroughAPipeTest):
    """Both classes' tests in one rostest run (one result file)."""


if __name__ == "__main__":
    rospy.init_node("test_log_lines")
    rostest.rosrun("opac", "log_lines", AllLogLinesTests)
