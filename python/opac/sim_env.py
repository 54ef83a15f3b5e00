"""SimEnv: Gymnasium's Env API over a running mujoco_sim node in lockstep mode.

    env = opac.SimEnv("train")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

reset() calls the sim's `reset` service; step() publishes one `command` and
waits for the observation of the next control step. The sim must run in
lockstep mode and nobody else may command it meanwhile. SimEnv subclasses
gymnasium.Env when gymnasium can be imported (its spaces are then
gymnasium.spaces.Box), and has the same methods and attributes without it.
"""
import collections
import threading
import time
import warnings

import numpy as np
import rospy
from std_msgs.msg import Float64MultiArray

from opac.errors import NodeTimeoutError, SimError
from opac.msg import Observation
from opac.ros_node import start_client, wait_for_service
from opac.srv import GetTaskInfo, Reset

try:
    import gymnasium
    from gymnasium.spaces import Box
    _EnvBase = gymnasium.Env
except ImportError:
    from opac.spaces import Box
    _EnvBase = object

_MAX_SEED = 2**64 - 1  # the sim's seeds are uint64


class _CommandSubscribers(rospy.SubscribeListener):
    """Tells a condition when the sim subscribes to our commands."""

    def __init__(self, condition):
        super().__init__()
        self._condition = condition

    def peer_subscribe(self, topic_name, topic_publish, peer_publish):
        with self._condition:
            self._condition.notify_all()


def _checked_seed(seed):
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= _MAX_SEED:
        raise ValueError("seed must be an integer in [0, 2**64 - 1] or None, got %r" % (seed,))
    return int(seed)


class SimEnv(_EnvBase):
    """One mujoco_sim node (in lockstep mode) as a Gymnasium environment.

    namespace: the sim's namespace ("train" for the node train/sim of
        train.launch), resolved like any ROS name.
    timeout: seconds to wait for the sim: to come up here, and to answer
        each reset and step; NodeTimeoutError after that.

    Observations are float64 arrays of the task's observation vector;
    actions float64 arrays in [-1, 1], one value per actuator (values
    outside are clipped by the sim). Attributes beside the spaces: task,
    dt, episode_limit, joint_names, actuator_names, namespace.
    """

    metadata = {"render_modes": []}
    render_mode = None
    spec = None

    def __init__(self, namespace="train", timeout=30.0):
        self.namespace, self._timeout = start_client(namespace, timeout)
        info_name = self.namespace + "/get_task_info"
        wait_for_service(info_name, self._timeout, "mujoco_sim")
        info = rospy.ServiceProxy(info_name, GetTaskInfo)()
        if info.mode != "lockstep":
            raise SimError("the sim in %s runs in %s mode; SimEnv needs one in lockstep mode (~mode lockstep)"
                           % (self.namespace, info.mode))
        self.task_info = info
        self.task = info.task
        self.dt = info.dt
        self.episode_limit = info.episode_limit
        self.joint_names = list(info.joint_names)
        self.actuator_names = list(info.actuator_names)
        self.observation_space = Box(low=-np.inf, high=np.inf, shape=(info.obs_dim,), dtype=np.float64)
        self.action_space = Box(low=-1.0, high=1.0, shape=(info.act_dim,), dtype=np.float64)

        self._condition = threading.Condition()
        self._inbox = collections.deque()
        self._episode = None  # the sim's episode number once reset() ran
        self._steps = 0
        self._rejected = 0
        self._over = False
        self._seeds = None  # draws the episode seeds of reset(seed=None)

        wait_for_service(self.namespace + "/reset", self._timeout, "mujoco_sim")
        self._reset = rospy.ServiceProxy(self.namespace + "/reset", Reset, persistent=True)
        with warnings.catch_warnings():
            # No queue: publish() writes to the socket at once, the fastest
            # lockstep round trip (rospy warns about it).
            warnings.simplefilter("ignore")
            self._command = rospy.Publisher(self.namespace + "/command", Float64MultiArray, queue_size=None,
                                            tcp_nodelay=True, subscriber_listener=_CommandSubscribers(self._condition))
        self._observations = rospy.Subscriber(self.namespace + "/observation", Observation, self._on_observation,
                                              queue_size=100, tcp_nodelay=True)
        self._wait_for_connections()

    # ---- Gymnasium's API ------------------------------------------------
    def reset(self, seed=None, options=None):
        """Starts an episode; returns (observation, info).

        seed: the sim's reset seed for this episode (an integer >= 0); the
        following reset(seed=None) calls draw their seeds from a generator
        seeded with it, so a seeded sequence of episodes repeats. Without
        any seed the generator starts from fresh entropy. options: None or
        an empty dict (SimEnv has no options).
        info: episode (the sim's episode number), seed, sim_time,
        rejected_commands (the sim's count of refused commands).
        """
        if options:
            raise ValueError("SimEnv.reset takes no options, got %r" % (options,))
        if seed is not None:
            seed = _checked_seed(seed)
            self._seeds = np.random.default_rng(seed)
        else:
            if self._seeds is None:
                self._seeds = np.random.default_rng()
            seed = int(self._seeds.integers(0, 2**63))
        if _EnvBase is not object:
            super().reset(seed=seed)
        o = self._call_reset(seed)
        if len(o.observation) != self.observation_space.shape[0]:
            raise SimError("the sim in %s sent %d observation values, its task %s has %d"
                           % (self.namespace, len(o.observation), self.task, self.observation_space.shape[0]))
        with self._condition:
            self._inbox.clear()
            self._episode = o.episode
            self._steps = 0
            self._rejected = o.rejected_commands
            self._over = False
        info = {"episode": o.episode, "seed": seed, "sim_time": o.header.stamp.to_sec(),
                "rejected_commands": o.rejected_commands}
        return np.array(o.observation, dtype=np.float64), info

    def step(self, action):
        """One control step; returns (observation, reward, terminated, truncated, info).

        Raises ValueError for an action of the wrong shape or with NaN or
        Inf (nothing is sent), SimError before reset(), after the episode
        ended and when the sim refuses the command, NodeTimeoutError when
        the sim does not answer. info: episode, step, sim_time,
        rejected_commands.
        """
        command = self._checked_action(action)
        if self._episode is None:
            raise SimError("call reset() before step()")
        if self._over:
            raise SimError("episode %d of %s ended at step %d; call reset() to start the next"
                           % (self._episode, self.namespace, self._steps))
        self._command.publish(Float64MultiArray(data=command))
        o = self._wait_for_step()
        self._steps += 1
        self._rejected = o.rejected_commands
        self._over = o.terminal or o.truncated
        info = {"episode": o.episode, "step": o.step, "sim_time": o.header.stamp.to_sec(),
                "rejected_commands": o.rejected_commands}
        return np.array(o.observation, dtype=np.float64), float(o.reward), bool(o.terminal), bool(o.truncated), info

    def render(self):
        """The sim draws itself: its tf and markers, in rviz. Returns None."""
        return None

    def close(self):
        self._observations.unregister()
        self._command.unregister()
        self._reset.close()

    @property
    def unwrapped(self):
        return self

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __repr__(self):
        return "SimEnv(%s: %s)" % (self.namespace, self.task)

    # ---- the plumbing -----------------------------------------------------
    def _checked_action(self, action):
        shape = self.action_space.shape
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise ValueError("action must be %d numbers: %s" % (shape[0], e)) from None
        if a.shape != shape:
            raise ValueError("action has shape %s; task %s takes shape %s (one value per actuator: %s)"
                             % (a.shape, self.task, shape, ", ".join(self.actuator_names)))
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise ValueError("action value [%d] (actuator %s) is %s; nothing was sent"
                             % (bad[0], self.actuator_names[bad[0]], a[bad[0]]))
        return a.tolist()

    def _on_observation(self, msg):
        with self._condition:
            self._inbox.append(msg)
            self._condition.notify_all()

    def _wait(self, ready, deadline, what):
        """Waits on the condition (held) until ready(); NodeTimeoutError at the deadline."""
        while not ready():
            left = deadline - time.monotonic()
            if left <= 0 or rospy.is_shutdown():
                raise NodeTimeoutError("the sim in %s did not %s within %g s" % (self.namespace, what, self._timeout))
            self._condition.wait(left)

    def _wait_for_connections(self):
        # The observation topic is latched: its first message proves the
        # connection; the listener says when the sim took our commands.
        deadline = time.monotonic() + self._timeout
        with self._condition:
            self._wait(lambda: self._inbox and self._command.get_num_connections() > 0, deadline,
                       "connect to %s/command and %s/observation" % (self.namespace, self.namespace))

    def _wait_for_step(self):
        deadline = time.monotonic() + self._timeout
        reply = []

        def arrived():
            while self._inbox and not reply:
                msg = self._inbox.popleft()
                if msg.episode != self._episode:
                    continue
                if msg.step == self._steps + 1:
                    reply.append(msg)
                elif msg.step == self._steps and msg.rejected_commands > self._rejected:
                    self._rejected = msg.rejected_commands
                    raise SimError("the sim in %s refused the command (see its log)" % self.namespace)
            return bool(reply)

        with self._condition:
            self._wait(arrived, deadline, "answer step %d of episode %d" % (self._steps + 1, self._episode))
        return reply[0]

    def _call_reset(self, seed):
        try:
            response = self._reset(seed)
        except (rospy.ServiceException, OSError):
            # A persistent connection may have dropped: retry once on a new one.
            self._reset.close()
            wait_for_service(self.namespace + "/reset", self._timeout, "mujoco_sim")
            self._reset = rospy.ServiceProxy(self.namespace + "/reset", Reset, persistent=True)
            try:
                response = self._reset(seed)
            except (rospy.ServiceException, OSError) as e:
                raise SimError("the sim in %s did not reset: %s" % (self.namespace, e)) from None
        if not response.success:
            raise SimError("the sim in %s refused reset: %s" % (self.namespace, response.message))
        return response.observation
