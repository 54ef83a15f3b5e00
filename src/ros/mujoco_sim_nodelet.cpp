// opac/MujocoSimNodelet: the mujoco_sim node (opac::MujocoSimNode, same
// parameters, topics and services; see src/ros/mujoco_sim_node.cpp) as a
// nodelet. In a manager beside the agent, commands and observations pass
// between them as pointers, without serialisation.
//
// Its callbacks run on the nodelet's single-threaded queue, served by the
// manager's worker threads, one at a time as in the mujoco_sim process. The
// agent nodelet takes none of those threads (see agent_nodelet.cpp), so a
// sim's commands are answered however long the agent's services block.
//
// A bad parameter or a model that cannot be loaded fails the load: the
// manager logs it and `nodelet load` exits non-zero, as mujoco_sim does.
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include <exception>
#include <memory>

#include "opac/ros/mujoco_sim_node.hpp"

namespace opac {

class MujocoSimNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    try {
      node_ = std::make_unique<MujocoSimNode>(getNodeHandle(), getPrivateNodeHandle());
    } catch (const std::exception& e) {
      NODELET_FATAL("mujoco_sim: %s", e.what());
      throw;
    }
  }

  std::unique_ptr<MujocoSimNode> node_;
};

}  // namespace opac

PLUGINLIB_EXPORT_CLASS(opac::MujocoSimNodelet, nodelet::Nodelet)
