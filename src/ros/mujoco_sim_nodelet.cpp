// opac/MujocoSimNodelet: the mujoco_sim node (opac::MujocoSimNode, same
// parameters, topics and services; see src/ros/mujoco_sim_node.cpp) as a
// nodelet. In a manager beside the agent, commands and observations pass
// between them as pointers, without serialisation.
//
// Its commands are handled in the thread that delivers them (the agent's
// publish, in the same manager: see inline_callback_queue.hpp), so a step
// costs no thread hand-over. Its services and realtime timer run on a
// callback queue and a thread of its own rather than on the manager's
// worker threads, so nothing else loaded into the manager, nor the agent's
// blocking services, can keep them waiting.
//
// A bad parameter or a model that cannot be loaded fails the load: the
// manager logs it and `nodelet load` exits non-zero, as mujoco_sim does.
#include <pluginlib/class_list_macros.hpp>

#include "opac/ros/mujoco_sim_node.hpp"
#include "opac/ros/nodelet_threads.hpp"

namespace opac {

constexpr char kMujocoSimName[] = "mujoco_sim";
class MujocoSimNodelet : public NodeOnOwnThread<MujocoSimNode, kMujocoSimName> {};

}  // namespace opac

PLUGINLIB_EXPORT_CLASS(opac::MujocoSimNodelet, nodelet::Nodelet)
