// opac_policy: a trained policy as a ROS controller (see
// src/ros/policy_node.cpp for its topics, include/opac/ros/policy_node_config.hpp
// for its parameters).
#include <ros/ros.h>

#include <cstdlib>
#include <exception>

#include "opac/ros/policy_node.hpp"
#include "opac/util/line_buffered_stdio.hpp"

int main(int argc, char** argv) {
  opac::line_buffer_stdio();
  ros::init(argc, argv, "opac_policy");
  // Outside the try: the last NodeHandle's end shuts ROS down, and with it
  // the logging the catch needs.
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  try {
    opac::PolicyNode node{nh, pnh};
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("opac_policy: %s", e.what());
    ros::shutdown();
    return EXIT_FAILURE;
  }
  return EXIT_SUCCESS;
}
