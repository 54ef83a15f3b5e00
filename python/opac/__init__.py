"""Python clients of the opac ROS nodes.

    import opac
    env = opac.SimEnv("train")          # Gymnasium's Env API over a lockstep mujoco_sim
    agent = opac.AgentClient("/opac")   # the opac_agent node's services and status

The generated message and service modules live beside this package:
``from opac.msg import Status``, ``from opac.srv import Train``.
"""
from opac.errors import AgentError, NodeTimeoutError, OpacError, SimError
from opac.sim_env import SimEnv
from opac.agent_client import AgentClient, Evaluation

__all__ = ["AgentClient", "AgentError", "Evaluation", "NodeTimeoutError", "OpacError", "SimEnv", "SimError"]
