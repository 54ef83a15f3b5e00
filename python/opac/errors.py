"""The exceptions of the opac Python package."""


class OpacError(Exception):
    """Base of the errors the opac package raises."""


class NodeTimeoutError(OpacError, TimeoutError):
    """A node (or the ROS master) did not answer within the timeout."""


class SimError(OpacError, RuntimeError):
    """A mujoco_sim node refused a request, or cannot serve as an environment."""


class AgentError(OpacError, RuntimeError):
    """The opac_agent node refused a request; the message is the node's."""

    def __init__(self, service, message):
        super().__init__(message)
        self.service = service
        self.message = message
