// opac_policy: a trained policy as a ROS controller (see
// src/ros/policy_node.cpp for its topics, policy_node_config.hpp for its
// parameters).
#pragma once

#include <diagnostic_msgs/DiagnosticArray.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Float64MultiArray.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "opac/deployment/policy_controller.hpp"
#include "opac/util/state_watchdog.hpp"

namespace opac {

class PolicyNode {
 public:
  // Throws std::runtime_error / std::invalid_argument on a bad parameter, a
  // checkpoint that cannot be read, or a task a robot cannot run.
  PolicyNode(ros::NodeHandle nh, ros::NodeHandle pnh);

 private:
  void on_joint_state(const sensor_msgs::JointState::ConstPtr& msg);
  void on_tick(const ros::SteadyTimerEvent&);
  // Sends the policy's command for the newest state, or the safe command.
  void drive(double now);
  // The robot state from the last joint state and tf; "" or why it cannot.
  std::string robot_state(RobotState& out);
  void publish(const std::vector<double>& command);
  void publish_diagnostics(WatchdogState state, const std::string& why, double now);

  ros::NodeHandle nh_, pnh_;
  std::unique_ptr<PolicyController> controller_;
  std::unique_ptr<StateWatchdog> watchdog_;
  std::vector<double> safe_command_;
  std::vector<double> hold_command_;  // the safe command as sent (position actuators hold)
  std::string world_frame_, base_frame_;
  std::vector<std::string> target_frames_;
  double period_ = 0;
  std::string checkpoint_;

  std::mutex mutex_;
  sensor_msgs::JointState::ConstPtr last_state_;
  WatchdogState last_reported_ = WatchdogState::kWaiting;
  bool reported_once_ = false;
  std::string last_why_;
  double last_sent_ = -1e9;
  double last_diagnostics_ = -1e9;
  uint64_t commands_ = 0, safe_commands_ = 0;

  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Subscriber state_sub_;
  ros::Publisher command_pub_, diagnostics_pub_;
  ros::SteadyTimer timer_;
  std_msgs::Float64MultiArray command_msg_;
};

}  // namespace opac
