"""The one rospy node of a Python process that uses the opac package."""
import rosgraph
import rospy

from opac.errors import NodeTimeoutError


def ensure_node(name="opac_python"):
    """Initialises an anonymous rospy node unless the process has one.

    Signals are left to Python (Ctrl-C raises KeyboardInterrupt), as a
    script expects. Raises NodeTimeoutError when no ROS master answers,
    rather than waiting for one forever.
    """
    if rospy.core.is_initialized():
        return
    if not rosgraph.is_master_online():
        raise NodeTimeoutError("no ROS master answers at %s (start roscore, or roslaunch a launch file)"
                               % rosgraph.get_master_uri())
    rospy.init_node(name, anonymous=True, disable_signals=True)


def start_client(namespace, timeout):
    """What every client does first: checks `timeout` (seconds, > 0), makes
    sure of the node, and resolves `namespace`. Returns (namespace, timeout)."""
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not timeout > 0:
        raise ValueError("timeout must be a positive number of seconds, got %r" % (timeout,))
    ensure_node()
    return rospy.resolve_name(namespace), float(timeout)


def wait_for_service(name, timeout, what):
    """Waits for service `name`; raises NodeTimeoutError naming `what`."""
    try:
        rospy.wait_for_service(name, timeout=timeout)
    except rospy.ROSException:
        raise NodeTimeoutError("no %s answers at %s within %g s" % (what, name, timeout)) from None
