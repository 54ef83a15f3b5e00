// opac_agent: see include/opac/ros/agent_node.hpp, and for its parameters
// include/opac/ros/agent_node_config.hpp.
#include <ros/ros.h>

#include <memory>

#include "opac/ros/agent_node.hpp"
#include "opac/util/line_buffered_stdio.hpp"
#include "opac/util/stop_signals.hpp"

int main(int argc, char** argv) {
  opac::line_buffer_stdio();
  // SIGINT (roslaunch's Ctrl-C) and SIGTERM: stop after the current step, a
  // final checkpoint, exit 0; a second signal exits at once.
  opac::StopSignals signals("opac_agent");
  ros::init(argc, argv, "opac_agent", ros::init_options::NoSigintHandler);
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
  signals.on_stop([&agent](int signal) {
    ROS_INFO("opac_agent: %s: stopping after this step, then a final checkpoint (a second signal exits at once)",
             opac::signal_name(signal).c_str());
    agent->stop_and_checkpoint();
    ros::shutdown();
  });
  ros::waitForShutdown();
  agent.reset();
  return 0;
}
