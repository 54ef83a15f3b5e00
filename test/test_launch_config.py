#!/usr/bin/python3
"""rostest: train.launch and opac_train train the same thing (test/launch_config.test).

The learner's settings belong to the preset and the trainer's to the code
(include/opac/training/run_defaults.hpp); config/algorithms.yaml and the launch
files only override them. For each preset the test launches the training of
InvertedPendulum and waits for the agent's config.yaml (written when
training starts), then asks opac_train --print-config for the same task,
preset, seed and folder: the two must be the same, setting for setting.
Both also take a task spec's path (the example arm's) in place of a name.
"""
import os
import shutil
import signal
import subprocess
import time
import unittest

import rospy
import rostest

from built_binaries import binary

TIMEOUT = 60.0



def run_sections(text):
    """The trainer: and learner: sections of a config.yaml (without its
    comment and code_version lines)."""
    lines = text.splitlines()
    start = lines.index("trainer:")
    return "\n".join(lines[start:]) + "\n"


def complete_config(path):
    """config.yaml's text once both sections are whole (its last setting is
    the learner's threads), else None."""
    try:
        with open(path) as f:
            text = f.read()
    except OSError:
        return None
    return text if "\nlearner:\n" in text and text.rstrip("\n").splitlines()[-1].startswith("  threads:") else None


class LaunchConfigTest(unittest.TestCase):
    def launch_config(self, preset, log_dir, task="inverted_pendulum", extra=()):
        launch = subprocess.Popen(["roslaunch", "opac", "train.launch", "task:=" + task,
                                   "algorithm:=" + preset, "seed:=3", "nodelets:=false", "log_dir:=" + log_dir] + list(extra),
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            deadline = time.monotonic() + TIMEOUT
            text = None
            while text is None and time.monotonic() < deadline and launch.poll() is None:
                text = complete_config(os.path.join(log_dir, "config.yaml"))
                if text is None:
                    time.sleep(0.1)  # a file, not a topic: nothing to wait on but its content
            self.assertIsNotNone(text, "train.launch (%s) wrote no config.yaml in %s" % (preset, log_dir))
            return run_sections(text)
        finally:
            if launch.poll() is None:
                launch.send_signal(signal.SIGINT)
                try:
                    launch.wait(timeout=TIMEOUT)
                except subprocess.TimeoutExpired:
                    launch.kill()
                    launch.wait()

    def check_preset(self, preset, task="inverted_pendulum", name="inverted_pendulum", launch_args=(),
                     train_args=(), steps=1000000):
        log_dir = "/tmp/opac_test_launch_config_%d_%s" % (os.getpid(), preset)
        try:
            launched = self.launch_config(preset, log_dir, task, launch_args)
            printed = subprocess.run([binary("opac_train"), "--task", task, "--preset", preset,
                                      "--seed", "3", "--output", log_dir, "--print-config"] + list(train_args),
                                     stdout=subprocess.PIPE, check=True, timeout=TIMEOUT).stdout.decode()
            self.assertEqual(launched, printed)
            self.assertIn("  preset: %s\n" % preset, printed)
            self.assertIn("  task: %s\n" % name, printed)
            # InvertedPendulum's paper budget, and any other task's, unless given.
            self.assertIn("  total_steps: %d\n" % steps, printed)
        finally:
            shutil.rmtree(log_dir, ignore_errors=True)

    def test_opac_mean_is_the_same_from_the_launch_file_and_opac_train(self):
        self.check_preset("opac_mean")

    def test_td3_is_the_same_from_the_launch_file_and_opac_train(self):
        self.check_preset("td3")

    def test_a_spec_path_is_the_same_from_the_launch_file_and_opac_train(self):
        package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        self.check_preset("sac", os.path.join(package, "examples", "reacher_arm", "reach.yaml"), "reach")

    def test_the_step_budget_and_value_horizon_of_the_launch_file(self):
        package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        self.check_preset("sac", os.path.join(package, "examples", "reacher_arm", "reach.yaml"), "reach",
                          ["steps:=60000", "value_horizon:=100"], ["--steps", "60000", "--value-horizon", "100"],
                          steps=60000)

    def test_evaluate_launch_names_its_bag_after_the_task(self):
        package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        home = os.environ["HOME"]
        for task, bag in (("walker2d", "opac_walker2d.bag"),
                          (os.path.join(package, "examples", "reacher_arm", "reach.yaml"), "opac_reach.bag")):
            args = subprocess.run(["roslaunch", "--args", "/record", "opac", "evaluate.launch", "task:=" + task,
                                   "checkpoint:=/nowhere.bin", "record:=true"],
                                  stdout=subprocess.PIPE, check=True, timeout=TIMEOUT).stdout.decode()
            self.assertIn(" -O %s " % os.path.join(home, bag), args)


if __name__ == "__main__":
    rospy.init_node("test_launch_config")
    rostest.rosrun("opac", "launch_config", LaunchConfigTest)
