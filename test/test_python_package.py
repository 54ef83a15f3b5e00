"""The Python package opac without a ROS master (nosetests): it imports beside
the generated opac.msg and opac.srv, its fallback Box, the gymnasium branch
of SimEnv, and the command line's parsing and formatting."""
import math
import os
import subprocess
import sys
import tempfile
import textwrap
import unittest

import numpy as np

import opac
import opac.cli
import opac.sim_env
from opac.msg import Observation, Status
from opac.spaces import Box
from opac.srv import Evaluate, Train

PACKAGE_SOURCE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "python", "opac")


class ImportTest(unittest.TestCase):
    def test_the_package_and_the_generated_modules_import_together(self):
        self.assertTrue(callable(opac.SimEnv))
        self.assertTrue(callable(opac.AgentClient))
        self.assertTrue(issubclass(opac.AgentError, opac.OpacError))
        self.assertTrue(issubclass(opac.NodeTimeoutError, TimeoutError))
        self.assertIn("state", Status.__slots__)
        self.assertIn("rejected_commands", Observation.__slots__)
        self.assertIn("steps", Train._request_class.__slots__)
        self.assertIn("returns", Evaluate._response_class.__slots__)
        # The code is the checkout's, not a copy.
        self.assertEqual(os.path.realpath(os.path.dirname(opac.sim_env.__file__)), os.path.realpath(PACKAGE_SOURCE))


class BoxTest(unittest.TestCase):
    def test_bounded_box(self):
        box = Box(low=-1.0, high=1.0, shape=(3,), dtype=np.float64, seed=4)
        self.assertEqual(box.shape, (3,))
        self.assertEqual(box.dtype, np.float64)
        self.assertEqual(box.low.tolist(), [-1.0] * 3)
        self.assertEqual(box.high.tolist(), [1.0] * 3)
        self.assertTrue(box.is_bounded())
        samples = [box.sample() for _ in range(200)]
        for s in samples:
            self.assertEqual(s.shape, (3,))
            self.assertTrue(box.contains(s))
        self.assertGreater(np.std(samples), 0.3)
        box.seed(4)
        self.assertEqual(box.sample().tolist(), samples[0].tolist())
        self.assertFalse(box.contains([0.0, 0.0]))
        self.assertFalse(box.contains([0.0, 2.0, 0.0]))
        self.assertFalse(box.contains("abc"))
        self.assertIn([0.5, 0.5, 0.5], box)

    def test_unbounded_and_half_bounded_boxes(self):
        box = Box(low=np.array([-np.inf, 0.0, -np.inf]), high=np.array([np.inf, np.inf, 2.0]), shape=(3,), seed=1)
        self.assertFalse(box.is_bounded())
        self.assertFalse(box.is_bounded("below"))
        self.assertFalse(box.is_bounded("above"))
        for _ in range(100):
            s = box.sample()
            self.assertTrue(np.all(np.isfinite(s)))
            self.assertGreaterEqual(s[1], 0.0)
            self.assertLessEqual(s[2], 2.0)
        with self.assertRaises(ValueError):
            box.is_bounded("sideways")

    def test_low_above_high_is_refused(self):
        with self.assertRaises(ValueError):
            Box(low=1.0, high=-1.0, shape=(2,))


class GymnasiumTest(unittest.TestCase):
    """SimEnv subclasses gymnasium.Env, with gymnasium's Box, when gymnasium imports."""

    def run_python(self, code, extra_path=None):
        env = dict(os.environ)
        if extra_path:
            env["PYTHONPATH"] = extra_path + os.pathsep + env.get("PYTHONPATH", "")
        return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=env, capture_output=True,
                              text=True, timeout=60)

    def test_with_gymnasium(self):
        with tempfile.TemporaryDirectory() as stub:
            os.makedirs(os.path.join(stub, "gymnasium"))
            with open(os.path.join(stub, "gymnasium", "__init__.py"), "w") as f:
                f.write("class Env:\n    def reset(self, *, seed=None, options=None):\n        self.seeded = seed\n")
            with open(os.path.join(stub, "gymnasium", "spaces.py"), "w") as f:
                f.write("class Box:\n    def __init__(self, low, high, shape, dtype):\n        self.shape = shape\n")
            run = self.run_python("""
                import gymnasium, gymnasium.spaces, opac, opac.sim_env
                assert issubclass(opac.SimEnv, gymnasium.Env), opac.SimEnv.__mro__
                assert opac.sim_env.Box is gymnasium.spaces.Box
                """, extra_path=stub)
            self.assertEqual(run.returncode, 0, run.stderr)

    def test_without_gymnasium(self):
        try:
            import gymnasium  # noqa: F401
        except ImportError:
            self.assertEqual(opac.SimEnv.__bases__, (object,))
            self.assertIs(opac.sim_env.Box, Box)
        else:
            raise unittest.SkipTest("gymnasium is installed")
        for method in ("reset", "step", "render", "close"):
            self.assertTrue(callable(getattr(opac.SimEnv, method)), method)


class CommandLineTest(unittest.TestCase):
    def parse(self, *argv):
        return opac.cli.parser().parse_args(list(argv))

    def test_parsing(self):
        a = self.parse("--ns", "/other", "train", "500")
        self.assertEqual((a.ns, a.command, a.steps), ("/other", "train", 500))
        self.assertEqual(self.parse("evaluate", "3").episodes, 3)
        self.assertEqual(self.parse("save").path, "")
        self.assertTrue(self.parse("save", "/tmp/x.bin", "--replay-buffer").replay_buffer)
        self.assertTrue(self.parse("watch", "--until-stopped").until_stopped)
        self.assertEqual(self.parse("status").ns, "/opac")

    def test_bad_usage_exits_2(self):
        for argv in (["train", "-1"], ["train", "x"], ["evaluate", "0"], ["load"], ["fly"], []):
            with self.assertRaises(SystemExit) as e, open(os.devnull, "w") as null:
                stderr, sys.stderr = sys.stderr, null
                try:
                    opac.cli.main(["opac_cli"] + argv)
                finally:
                    sys.stderr = stderr
            self.assertEqual(e.exception.code, 2, argv)

    def test_formatting(self):
        self.assertEqual(opac.cli.format_duration(59.4), "59s")
        self.assertEqual(opac.cli.format_duration(61), "1m01s")
        self.assertEqual(opac.cli.format_duration(7260), "2h01m")
        self.assertEqual(opac.cli.format_duration(math.nan), "?")
        s = Status(task="hopper", preset="sac", state="paused", step=1500, total_steps=3000, percent=50.0,
                   episode=12, last_episode_return=310.5, last_episode_length=200, last_evaluation_step=1000,
                   last_evaluation_mean=280.1, last_evaluation_std=20.3)
        line = opac.cli.progress_line(s)
        self.assertTrue(line.startswith("paused | step 1500/3000 (50.0%)"), line)
        self.assertIn("last eval 280.1 +- 20.3 @ 1000", line)
        text = opac.cli.status_text("/opac", s)
        self.assertIn("/opac: hopper sac, paused", text)
        self.assertIn("last evaluation @ 1000: 280.1 +- 20.3", text)
        e = opac.Evaluation([1.0, 3.0], [1, 3], 2.0, 1.0, "ok")
        self.assertIn("mean 2.0 +- 1.0 over 2 episodes", opac.cli.evaluation_text(e))
