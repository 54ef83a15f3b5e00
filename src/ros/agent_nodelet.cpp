// opac/AgentNodelet: the opac_agent node (opac::AgentNode, same parameters,
// services and topics; see src/ros/agent_node.cpp) as a nodelet. In a
// manager beside its sims, commands and observations pass between them as
// pointers, without serialisation.
//
// The agent runs on nothing of the manager's:
//   - its services, timers and status have a callback queue of their own,
//     served by AgentNode::kServiceThreads threads (as in opac_agent), so an
//     evaluation that blocks for seconds holds none of the manager's worker
//     threads (the sims have a thread each: see mujoco_sim_nodelet.cpp);
//   - its observations arrive on its RosEnvironments' queues and threads;
//   - it starts on a thread of its own: AgentNode waits for its sims, which
//     the manager, one load at a time, may only load after this one.
// If it cannot start (a bad parameter, a sim that does not come up), it logs
// the reason with ROS_FATAL and shuts its manager down, as opac_agent exits.
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>

#include <exception>
#include <memory>
#include <thread>

#include "opac/ros/agent_node.hpp"
#include "opac/ros/nodelet_threads.hpp"

namespace opac {

class AgentNodelet : public nodelet::Nodelet {
 public:
  // The manager unloads its nodelets when it stops (roslaunch's Ctrl-C is a
  // SIGINT to the manager): training stops after the current step and the
  // final checkpoint is written, as opac_agent does on SIGINT.
  ~AgentNodelet() override {
    if (starter_.joinable()) starter_.join();
    if (node_) node_->stop_and_checkpoint();
    threads_.stop();  // then: no callback runs on a node half destroyed
    node_.reset();
  }

 private:
  void onInit() override {
    // The manager is nodelet's own executable, which leaves stdout
    // block-buffered on a pipe: our log lines would wait there until exit.
    line_buffer_stdio();
    const ros::NodeHandle nh = threads_.on_queue(getNodeHandle()), pnh = threads_.on_queue(getPrivateNodeHandle());
    threads_.start(AgentNode::kServiceThreads);
    starter_ = std::thread([this, nh, pnh] {
      try {
        node_ = std::make_unique<AgentNode>(nh, pnh);
      } catch (const std::exception& e) {
        NODELET_FATAL("opac_agent: %s", e.what());
        ros::requestShutdown();
      }
    });
  }

  NodeletThreads threads_;
  std::unique_ptr<AgentNode> node_;
  std::thread starter_;
};

}  // namespace opac

PLUGINLIB_EXPORT_CLASS(opac::AgentNodelet, nodelet::Nodelet)
