// opac_agent: see include/opac/ros/agent_node.hpp and the parameter table at
// the top of src/ros/agent_node.cpp.
#include <ros/ros.h>

#include <memory>

#include "opac/ros/agent_node.hpp"

int main(int argc, char** argv) {
  ros::init(argc, argv, "opac_agent");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  // Services (an evaluation can take a while), timers and status run on
  // their own threads, beside the training thread.
  ros::AsyncSpinner spinner(opac::AgentNode::kServiceThreads);
  spinner.start();
  std::unique_ptr<opac::AgentNode> agent;
  try {
    agent = std::make_unique<opac::AgentNode>(nh, pnh);
  } catch (const std::exception& e) {
    ROS_FATAL("opac_agent: %s", e.what());
    return 1;
  }
  ros::waitForShutdown();
  return 0;
}
