// mujoco_sim: one MuJoCo task as a ROS node (see src/ros/mujoco_sim_node.cpp
// for its parameters, topics and services).
#include <ros/ros.h>

#include <cstdlib>
#include <exception>

#include "opac/ros/mujoco_sim_node.hpp"
#include "opac/util/line_buffered_stdio.hpp"

int main(int argc, char** argv) {
  opac::line_buffer_stdio();
  ros::init(argc, argv, "mujoco_sim");
  ros::NodeHandle nh;
  ros::NodeHandle private_nh("~");
  try {
    opac::MujocoSimNode node(nh, private_nh);
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("mujoco_sim: %s", e.what());
    ros::shutdown();
    return EXIT_FAILURE;
  }
  return EXIT_SUCCESS;
}
