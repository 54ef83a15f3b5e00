"""AgentClient: the opac_agent node's services and status topic from Python.

    agent = opac.AgentClient("/opac")
    agent.train(20000)
    agent.pause()
    result = agent.evaluate(20)       # result.returns, .lengths, .mean, .std
    agent.save("/tmp/walker.bin")
    agent.load("/tmp/walker.bin")
    agent.status().state              # the latest opac/Status message

Every call waits for its service (up to `timeout`) and raises AgentError
with the node's message when the node refuses.
"""
import threading
import time
from typing import List, NamedTuple

import rospy
from std_srvs.srv import Trigger

from opac.errors import AgentError, NodeTimeoutError
from opac.msg import Status
from opac.ros_node import start_client, wait_for_service
from opac.srv import Evaluate, LoadCheckpoint, SaveCheckpoint, Train


class Evaluation(NamedTuple):
    """The answer of /opac/evaluate: one return and length per episode."""

    returns: List[float]
    lengths: List[int]
    mean: float
    std: float
    message: str


def _checked_count(name, value, low):
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError("%s must be an integer >= %d, got %r" % (name, low, value))
    return value


class AgentClient:
    """A client of one opac_agent node.

    namespace: the agent's ~service_namespace ("/opac" by default).
    timeout: seconds to wait for a service to come up, or for a first
        status; NodeTimeoutError after that. A call that has reached the
        node waits for its answer (an evaluation takes a while).
    """

    def __init__(self, namespace="/opac", timeout=10.0):
        self.namespace, self._timeout = start_client(namespace, timeout)
        self._condition = threading.Condition()
        self._status = None
        self._status_sub = rospy.Subscriber(self.namespace + "/status", Status, self._on_status, queue_size=10)

    # ---- the services -----------------------------------------------------
    def train(self, steps=0):
        """Starts or continues training for `steps` steps (0: to total_steps); returns the node's message."""
        return self._call("train", Train, _checked_count("steps", steps, 0)).message

    def pause(self):
        """Stops training after its current step, keeping all its state; returns the node's message.

        Returns once training has stopped; train() continues from there.
        """
        return self._call("pause", Trigger).message

    def evaluate(self, episodes):
        """Runs `episodes` deterministic evaluation episodes of the current policy; returns an Evaluation."""
        r = self._call("evaluate", Evaluate, _checked_count("episodes", episodes, 1))
        return Evaluation(list(r.returns), list(r.lengths), r.mean, r.std, r.message)

    def save(self, path="", include_replay_buffer=False):
        """Writes a checkpoint to `path` ("" = the run's default); returns the path written."""
        if not isinstance(path, str):
            raise ValueError("path must be a string, got %r" % (path,))
        return self._call("save_checkpoint", SaveCheckpoint, path, bool(include_replay_buffer)).path

    def load(self, path):
        """Loads a checkpoint (refused while training: pause() first); returns the node's message."""
        if not isinstance(path, str) or not path:
            raise ValueError("path must be a non-empty string, got %r" % (path,))
        return self._call("load_checkpoint", LoadCheckpoint, path).message

    def best(self, timeout=None):
        """The policy to deploy: (step, mean, path) of the best periodic evaluation so far.

        `path` is its checkpoint (best.bin in the log folder; "" until one is
        written), which load(), opac_policy and `./opac robustness` take.
        None before the first periodic evaluation.
        """
        s = self.status(timeout)
        if s.best_evaluation_step == 0:
            return None
        return (s.best_evaluation_step, s.best_evaluation_mean, s.best_checkpoint)

    # ---- the status topic -------------------------------------------------
    def status(self, timeout=None):
        """The latest opac/Status; waits up to `timeout` (default: the client's) for a first one."""
        return self.wait_for_status(lambda s: True, since=None, timeout=timeout)

    def wait_for_status(self, condition, since=None, timeout=None):
        """The first status for which condition(status) holds, stamped at or after `since` (a rospy.Time).

        Raises NodeTimeoutError after `timeout` seconds (None: the client's
        timeout).
        """
        timeout = self._timeout if timeout is None else timeout
        deadline = time.monotonic() + timeout

        def ready():
            s = self._status
            return s is not None and (since is None or s.header.stamp >= since) and condition(s)

        with self._condition:
            while not ready():
                left = deadline - time.monotonic()
                if left <= 0 or rospy.is_shutdown():
                    raise NodeTimeoutError("no matching status on %s/status within %g s" % (self.namespace, timeout))
                self._condition.wait(left)
            return self._status

    def wait_until_stopped(self, timeout=None):
        """Waits for a status, published from now on, whose state is not training; returns it."""
        return self.wait_for_status(lambda s: s.state != "training", since=rospy.Time.now(), timeout=timeout)

    def close(self):
        self._status_sub.unregister()

    # ---- the plumbing -----------------------------------------------------
    def _on_status(self, msg):
        with self._condition:
            self._status = msg
            self._condition.notify_all()

    def _call(self, service, service_class, *request):
        name = self.namespace + "/" + service
        wait_for_service(name, self._timeout, "opac_agent")
        try:
            response = rospy.ServiceProxy(name, service_class)(*request)
        except rospy.ServiceException as e:
            raise AgentError(name, "%s failed: %s" % (name, e)) from None
        if not response.success:
            raise AgentError(name, response.message)
        return response
