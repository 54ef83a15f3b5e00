#!/usr/bin/python3
"""rostest: opac_policy runs a trained policy as a controller (test/policy_node.test).

setUpClass trains InvertedPendulum in lockstep with opac_train (20,000
steps, small networks) and reads its last evaluation. Then:
  - PolicyDrivesTheRealtimeSim: opac_policy reads the realtime sim's
    joint_states and sends effort commands; an episode's return is near
    the lockstep evaluation (capped at the sim's 300-step episodes) and far
    above the return under zero commands. An episode whose steps stalled
    past the policy's stale bound (another test had the CPU) is run again,
    up to five times; the last is judged either way.
  - Nodelet: opac/PolicyNodelet in a manager of the test's drives from a
    joint state and reports on /diagnostics as the node does.
  - ModelFromRobotDescription: a sim whose spec's model is
    `param:robot_description` runs the URDF of that parameter with the
    spec's actuators.
  - Watchdog: a second opac_policy on the test's own topics. When the joint
    states stop, the first zero goes out within a control period of the last
    state's turning stale (3 periods after its receipt, by the node's clock)
    and /diagnostics reports ERROR; fresh states resume the policy (OK); the
    same state with its joints in another order gives the same first
    command after a stale spell; a NaN state and a state lacking a
    joint, sent while the policy drives, give zeros at once (within a period
    of their receipt, by the node's clock) and from then on, with their own
    reason (not "old") on /diagnostics. The reorder and bad-state cases
    follow the order of the command stream and the node's own clock, not
    the delivery's timing, so a loaded machine cannot fail them.
  - PositionMode: a policy of position servos (test/data/servo_arm.yaml,
    briefly trained) sends nothing before a first joint state, its targets
    while states come, then, stale or with a NaN, the last measured
    position of each joint: never a zero target.
"""
import csv
import math
import os
import shutil
import subprocess
import tempfile
import threading
import time
import unittest

import rospy
import rostest

from built_binaries import binary
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from opac.msg import Observation
from opac.srv import GetTaskInfo, Reset

PERIOD = 0.04       # InvertedPendulum's control period (frame skip 2 x 0.02 s)
EPISODE_LIMIT = 300  # policy_node.test's
TIMEOUT = 60.0
SERVO_PERIOD = 0.02  # test/data/servo_arm.yaml's control period
DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")
STALE_PERIODS = 3    # opac_policy's default: older joint states get the safe command
DISTURBED_TRIES = 5  # realtime episodes the machine may disturb before one is judged anyway



def wait_until(condition, timeout=TIMEOUT, step=0.005):
    end = time.monotonic() + timeout
    while time.monotonic() < end and not rospy.is_shutdown():
        if condition():
            return True
        time.sleep(step)
    return condition()


class Recorder:
    """Messages of a topic with their receipt times (monotonic)."""

    def __init__(self, topic, kind):
        self.lock = threading.Lock()
        self.items = []
        self.sub = rospy.Subscriber(topic, kind, self._on, queue_size=1000, tcp_nodelay=True)

    def _on(self, msg):
        with self.lock:
            self.items.append((time.monotonic(), msg))

    def since(self, t):
        with self.lock:
            return [(s, m) for s, m in self.items if s >= t]

    def last(self):
        with self.lock:
            return self.items[-1] if self.items else (None, None)


def policy_statuses(recorder, name, since=float("-inf")):
    """(receipt time, status) of opac_policy node `name` received since `since`, oldest first."""
    with recorder.lock:
        return [(s, st) for s, array in recorder.items if s >= since
                for st in array.status if st.name == "opac_policy: " + name]


def policy_status(recorder, name):
    """The newest diagnostic status of opac_policy node `name`, with its receipt time."""
    statuses = policy_statuses(recorder, name)
    return statuses[-1] if statuses else (None, None)


class PolicyNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_policy_node")
        cls.dir = tempfile.mkdtemp(prefix="opac_policy_test_")
        run = os.path.join(cls.dir, "run")
        subprocess.run([binary("opac_train"), "--task", "inverted_pendulum", "--preset", "sac", "--seed", "0",
                        "--steps", "20000", "--random-steps", "1000", "--eval-interval", "5000",
                        "--eval-episodes", "5", "--value-episodes", "0", "--threads", "1",
                        "--set", "hidden=64,64", "--output", run],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=240)
        with open(os.path.join(run, "eval.csv")) as f:
            cls.lockstep_mean = float(list(csv.DictReader(f))[-1]["mean"])
        cls.checkpoint = os.path.join(run, "checkpoint.bin")
        if not os.path.exists(cls.checkpoint):
            names = sorted(n for n in os.listdir(run) if n.endswith(".bin"))
            cls.checkpoint = os.path.join(run, names[-1])
        # A policy of position servos (its command: joint targets), briefly trained.
        servo = os.path.join(cls.dir, "servo")
        subprocess.run([binary("opac_train"), "--task", os.path.join(DATA, "servo_arm.yaml"), "--preset", "sac",
                        "--steps", "1500", "--random-steps", "1000", "--eval-interval", "0", "--value-episodes", "0",
                        "--threads", "1", "--set", "hidden=16,16", "--output", servo],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)
        cls.servo_checkpoint = os.path.join(servo, "checkpoint.bin")
        cls.diagnostics = Recorder("/diagnostics", DiagnosticArray)
        cls.processes = []

    @classmethod
    def tearDownClass(cls):
        for p in cls.processes:
            if p.poll() is None:
                p.terminate()
                p.wait(timeout=20)
        shutil.rmtree(cls.dir, ignore_errors=True)

    def start_policy(self, name, *remaps, checkpoint=None):
        p = subprocess.Popen([binary("opac_policy"), "__name:=" + name,
                              "_checkpoint:=" + (checkpoint or self.checkpoint)] + list(remaps))
        self.processes.append(p)
        return p

    def episode_return(self, seed):
        """Resets the realtime sim and sums the rewards of that episode:
        (return, steps, the longest wait in seconds between two of its steps'
        observations here)."""
        observations = Recorder("/rt/observation", Observation)
        rospy.wait_for_service("/rt/reset", timeout=TIMEOUT)
        start = rospy.ServiceProxy("/rt/reset", Reset)(seed=seed)
        self.assertTrue(start.success, start.message)
        episode = start.observation.episode

        def ended():
            return any(m.episode == episode and (m.terminal or m.truncated) for _, m in observations.since(0))

        self.assertTrue(wait_until(ended, timeout=EPISODE_LIMIT * PERIOD * 3 + 10), "the episode did not end")
        mine = [(t, m) for t, m in observations.since(0) if m.episode == episode and m.step > 0]
        observations.sub.unregister()
        steps = {m.step: m.reward for _, m in mine}
        times = sorted(t for t, _ in mine)
        longest = max((b - a for a, b in zip(times, times[1:])), default=0.0)
        return sum(steps.values()), len(steps), longest

    def test_policy_drives_the_realtime_sim_near_its_lockstep_return(self):
        policy = self.start_policy("policy_rt", "joint_states:=/rt/joint_states", "command:=/rt/effort_command")
        self.assertTrue(wait_until(lambda: policy_status(self.diagnostics, "/policy_rt")[1] is not None),
                        "no diagnostics from opac_policy")
        expected = min(float(EPISODE_LIMIT), self.lockstep_mean)
        # Real time on a machine that runs other tests at once: an episode
        # whose stream of steps stalled for longer than the policy's stale
        # bound (the sim, the policy or this test kept from the CPU) measured
        # the machine, not the policy, and is run again from the same start,
        # up to DISTURBED_TRIES times. The last episode is judged either way.
        for _ in range(DISTURBED_TRIES):
            driven, steps, longest = self.episode_return(seed=5)
            if longest <= STALE_PERIODS * PERIOD:
                break
        status = policy_status(self.diagnostics, "/policy_rt")[1]
        self.assertEqual(status.level, DiagnosticStatus.OK, status.message)
        policy.terminate()
        policy.wait(timeout=20)
        # The same episode start with zero commands (the sim holds the last one).
        zero = rospy.Publisher("/rt/effort_command", Float64MultiArray, queue_size=1, latch=True)
        self.assertTrue(wait_until(lambda: zero.get_num_connections() > 0))
        zero.publish(Float64MultiArray(data=[0.0]))
        unforced = self.episode_return(seed=5)[0]
        print("lockstep evaluation %.1f, realtime with opac_policy %.1f over %d steps, zero commands %.1f"
              % (self.lockstep_mean, driven, steps, unforced))
        self.assertGreaterEqual(driven, 0.8 * expected)
        self.assertGreater(driven, 1.5 * unforced)

    def test_nodelet_drives_as_the_node_does(self):
        manager = subprocess.Popen(["rosrun", "nodelet", "nodelet", "manager", "__name:=policy_manager"])
        self.processes.append(manager)
        rospy.set_param("/policy_nl/checkpoint", self.checkpoint)
        loader = subprocess.Popen(["rosrun", "nodelet", "nodelet", "load", "opac/PolicyNodelet", "/policy_manager",
                                   "__name:=policy_nl", "joint_states:=/nl/joint_states", "command:=/nl/command"])
        self.processes.append(loader)
        commands = Recorder("/nl/command", Float64MultiArray)
        states = rospy.Publisher("/nl/joint_states", JointState, queue_size=10)
        self.assertTrue(wait_until(lambda: states.get_num_connections() > 0 and commands.last()[1] is not None),
                        "the nodelet sends nothing")
        t = time.monotonic()
        driven = False
        while not driven and time.monotonic() < t + TIMEOUT:
            states.publish(JointState(name=["slider", "hinge"], position=[0.05, -0.04], velocity=[0.2, -0.3]))
            time.sleep(PERIOD)  # the publisher's rate
            st = policy_status(self.diagnostics, "/policy_nl")[1]
            driven = st is not None and st.level == DiagnosticStatus.OK and commands.last()[1].data[0] != 0.0
        self.assertTrue(driven)
        loader.terminate()
        loader.wait(timeout=20)

    def test_model_from_robot_description(self):
        rospy.wait_for_service("/arm/get_task_info", timeout=TIMEOUT)
        info = rospy.ServiceProxy("/arm/get_task_info", GetTaskInfo)()
        self.assertTrue(info.success)
        self.assertEqual(info.task, "reach")
        self.assertEqual(list(info.actuator_names), ["shoulder", "elbow"])
        # The ranges from the URDF's effort limits (1 and 0.5 N m, gear 1).
        self.assertEqual(list(info.ctrl_high), [1.0, 0.5])
        self.assertEqual(info.obs_dim, 2 + 2 + 3 + 3)
        self.assertEqual(len(info.spec_hash), 16)

    def test_watchdog_reorder_and_errors(self):
        self.start_policy("policy_wd", "joint_states:=/fake/joint_states", "command:=/fake/command")
        commands = Recorder("/fake/command", Float64MultiArray)
        states = rospy.Publisher("/fake/joint_states", JointState, queue_size=10, tcp_nodelay=True)
        self.assertTrue(wait_until(lambda: states.get_num_connections() > 0 and commands.last()[1] is not None))

        def send(names, position, velocity):
            states.publish(JointState(name=names, position=position, velocity=velocity))

        def status():
            return policy_status(self.diagnostics, "/policy_wd")

        # Fresh states at the control period: the policy drives (OK).
        for k in range(15):
            send(["slider", "hinge"], [0.01 * k, 0.02], [0.0, 0.1])
            last_sent = time.monotonic()
            time.sleep(PERIOD)  # the publisher's rate
        ok = status()[1]
        self.assertTrue(ok is not None and ok.level == DiagnosticStatus.OK, ok)
        # Stopped: zeros, and ERROR. The node sent its first safe command
        # within one control period (and 30 ms for its scheduling) of the
        # last state's turning stale, 3 periods after its receipt; the age
        # is the node's own, in the status it published at that change.
        self.assertTrue(wait_until(lambda: any(m.data[0] == 0.0 for _, m in commands.since(last_sent))))
        self.assertTrue(wait_until(lambda: status()[1].level == DiagnosticStatus.ERROR))
        self.assertIn("old", status()[1].message)
        first_error = next(st for t, st in policy_statuses(self.diagnostics, "/policy_wd", last_sent)
                           if st.level == DiagnosticStatus.ERROR)
        age = float(next(kv.value for kv in first_error.values if kv.key == "joint state age (s)"))
        self.assertGreater(age, STALE_PERIODS * PERIOD)
        self.assertLessEqual(age, (STALE_PERIODS + 1) * PERIOD + 0.03)
        # Fresh states again: the policy resumes by itself.
        resumed = time.monotonic()
        for k in range(5):
            send(["slider", "hinge"], [0.0, 0.03], [0.0, 0.0])
            time.sleep(PERIOD)  # the publisher's rate
        self.assertTrue(wait_until(lambda: status()[1].level == DiagnosticStatus.OK and status()[0] > resumed))
        self.assertTrue(any(m.data[0] != 0.0 for _, m in commands.since(resumed)))

        # The same state in the other joint order gives the same command.
        # Commands reach us in the order they were sent, so once a safe
        # command has come after the last state, the first policy command
        # after it answers the next state, with the previous action at zero.
        def first_command_after_stale(names, position, velocity):
            t = time.monotonic()
            self.assertTrue(wait_until(lambda: any(m.data[0] == 0.0 for _, m in commands.since(t))))
            stale = min(s for s, m in commands.since(t) if m.data[0] == 0.0)
            send(names, position, velocity)
            self.assertTrue(wait_until(lambda: any(m.data[0] != 0.0 for _, m in commands.since(stale))))
            return next(m.data[0] for _, m in commands.since(stale) if m.data[0] != 0.0)

        a = first_command_after_stale(["slider", "hinge"], [0.05, -0.04], [0.2, -0.3])
        b = first_command_after_stale(["hinge", "slider"], [-0.04, 0.05], [-0.3, 0.2])
        self.assertEqual(a, b)

        # A NaN, and a state without the hinge: zeros, and why. The policy
        # drives on a good state first; a publisher then sends the bad one at
        # its rate. The reason on /diagnostics is the bad state's (not "old"),
        # and from the first zero on, every command is zero.
        for names, position, why in ((["slider", "hinge"], [0.0, float("nan")], "not finite"),
                                     (["slider"], [0.0], "lacks joint(s) hinge")):
            good = time.monotonic()
            while not any(m.data[0] != 0.0 for _, m in commands.since(good)) and time.monotonic() < good + TIMEOUT:
                send(["slider", "hinge"], [0.05, -0.04], [0.2, -0.3])
                time.sleep(PERIOD)  # the publisher's rate
            self.assertTrue(any(m.data[0] != 0.0 for _, m in commands.since(good)))
            t = time.monotonic()
            reported = False
            while not reported and time.monotonic() < t + TIMEOUT:
                send(names, position, [0.0] * len(names))
                time.sleep(PERIOD)  # the publisher's rate
                reported = status()[0] > t and status()[1].level == DiagnosticStatus.ERROR and why in status()[1].message
            self.assertTrue(reported, status()[1].message)
            # At once: the node's first safe command for the bad state went
            # out within a control period (and 30 ms for its scheduling) of
            # that state's receipt, by the node's own clock (the age in the
            # status it published at the change).
            first_bad = next(st for _, st in policy_statuses(self.diagnostics, "/policy_wd", t)
                             if st.level == DiagnosticStatus.ERROR and why in st.message)
            age = float(next(kv.value for kv in first_bad.values if kv.key == "joint state age (s)"))
            self.assertLessEqual(age, PERIOD + 0.03)
            for _ in range(3):  # the bad state keeps coming
                send(names, position, [0.0] * len(names))
                time.sleep(PERIOD)
            after = [m.data[0] for _, m in commands.since(t)]
            self.assertIn(0.0, after)
            first_zero = after.index(0.0)
            self.assertEqual(after[first_zero:], [0.0] * (len(after) - first_zero))

    def test_position_mode_holds_the_last_measured_position(self):
        """A policy of position servos: nothing before a first joint state, the policy's targets while states come,
        and then the last measured positions (never zero targets) while they are stale or bad."""
        commands = Recorder("/servo/command", Float64MultiArray)
        self.start_policy("policy_servo", "joint_states:=/servo/joint_states", "command:=/servo/command",
                          checkpoint=self.servo_checkpoint)
        states = rospy.Publisher("/servo/joint_states", JointState, queue_size=10, tcp_nodelay=True)

        def status():
            return policy_status(self.diagnostics, "/policy_servo")

        # Waiting for a first state, it reports and sends nothing at all.
        self.assertTrue(wait_until(lambda: status()[1] is not None and states.get_num_connections() > 0))
        self.assertTrue(wait_until(lambda: len(policy_statuses(self.diagnostics, "/policy_servo")) >= 2))
        self.assertIsNone(commands.last()[1])

        def send(position):
            states.publish(JointState(name=["shoulder", "elbow"], position=position, velocity=[0.0, 0.0]))

        started = time.monotonic()
        while status()[1].level != DiagnosticStatus.OK and time.monotonic() < started + TIMEOUT:
            send([0.3, -0.2])
            time.sleep(SERVO_PERIOD)  # the publisher's rate
        self.assertEqual(status()[1].level, DiagnosticStatus.OK, status()[1].message)
        for _ in range(5):
            send([0.3, -0.2])
            time.sleep(SERVO_PERIOD)
        policy_commands = [list(m.data) for _, m in commands.since(started)]
        self.assertTrue(policy_commands)
        # Stale: the safe command holds the last measured positions.
        stopped = time.monotonic()
        self.assertTrue(wait_until(lambda: status()[1].level == DiagnosticStatus.ERROR))
        self.assertTrue(wait_until(lambda: any(list(m.data) == [0.3, -0.2] for _, m in commands.since(stopped))))
        held = [list(m.data) for t, m in commands.since(stopped) if list(m.data) == [0.3, -0.2]]
        self.assertTrue(held)
        self.assertNotIn([0.0, 0.0], [list(m.data) for _, m in commands.since(stopped)])
        # A NaN elbow: the elbow holds its last finite position, the shoulder its new one.
        bad = time.monotonic()
        reported = False
        while not reported and time.monotonic() < bad + TIMEOUT:
            send([0.1, float("nan")])
            time.sleep(SERVO_PERIOD)
            reported = status()[0] > bad and "not finite" in status()[1].message
        self.assertTrue(reported, status()[1].message)
        self.assertTrue(wait_until(lambda: any(list(m.data) == [0.1, -0.2] for _, m in commands.since(bad))))
        self.assertNotIn([0.0, 0.0], [list(m.data) for _, m in commands.since(started)])


if __name__ == "__main__":
    rostest.rosrun("opac", "policy_node", PolicyNodeTest)
