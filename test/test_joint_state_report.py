"""scripts/joint_state_report.py: the period, noise and latency it reads from joint states, on series of known
noise and lag."""
import importlib.util
import math
import os
import random
import unittest

_path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts", "joint_state_report.py")
_spec = importlib.util.spec_from_file_location("joint_state_report", _path)
jsr = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(jsr)


class JointStateReport(unittest.TestCase):
    def test_period_and_jitter(self):
        rng = random.Random(1)
        stamps = [0.01 * i + rng.uniform(-0.001, 0.001) for i in range(500)]
        mean, std, longest = jsr.period_stats(stamps)
        self.assertAlmostEqual(mean, 0.01, delta=1e-5)
        self.assertGreater(std, 0.0005)
        self.assertLess(std, 0.0013)
        self.assertLess(longest, 0.0121)
        self.assertRaises(ValueError, jsr.period_stats, [1.0])

    def test_noise_of_a_smooth_motion(self):
        rng = random.Random(2)
        for sigma in (0.001, 0.01):
            q = [0.5 * math.sin(0.02 * i) + rng.gauss(0, sigma) for i in range(4000)]
            self.assertAlmostEqual(jsr.position_noise(q), sigma, delta=0.05 * sigma)
        # A smooth motion alone reads as (almost) no noise.
        self.assertLess(jsr.position_noise([0.5 * math.sin(0.02 * i) for i in range(4000)]), 1e-4)

    def test_the_lag_of_a_delayed_response(self):
        rng = random.Random(3)
        command = [rng.uniform(-1, 1) for _ in range(1000)]
        for lag in (0, 1, 3):
            response = [0.0] * lag + [2 * c + rng.gauss(0, 0.3) for c in command[:len(command) - lag]]
            found, r = jsr.best_lag(command, response, 6)
            self.assertEqual(found, lag)
            self.assertGreater(r, 0.9)

    def test_the_report_of_an_effort_robot(self):
        """A simulated joint: 100 Hz, encoder noise 1e-4, the torque acting two periods after its command."""
        rng = random.Random(4)
        dt, lag = 0.01, 2
        commands = [(i * dt, [rng.uniform(-1, 1)]) for i in range(2000)]
        q, v, states = 0.0, 0.0, []
        for i in range(2000):
            torque = commands[i - lag][1][0] if i >= lag else 0.0
            states.append((i * dt + 0.0005, i * dt, ["hinge"], [q + rng.gauss(0, 1e-4)]))
            v = 0.98 * v + torque * dt
            q += v * dt
        text = jsr.report(states, commands, None, "effort", 6)
        self.assertIn("period 10.00 ms", text)
        self.assertIn("age on arrival (record time - header stamp): mean 0.50 ms", text)
        self.assertIn("latency: %d to %d" % (lag, lag), text)
        self.assertIn("hinge: position noise 0.0001", text)


if __name__ == "__main__":
    unittest.main()
