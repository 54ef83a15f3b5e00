// opac_policy: a trained policy as a ROS controller, from a checkpoint's
// policy and the checkpoint's task spec (opac/deployment/policy_controller.hpp).
//
// Parameters (private, ~name): PolicyNodeConfig::settings()
// (policy_node_config.cpp) describes each, once; docs/ros_api.md's table is
// generated from it. ~checkpoint is required. An invalid parameter (wrong
// type or value, a safe_command or target_frames of the wrong length for the
// checkpoint's task, a safe value outside its actuator's control range, an
// empty world_frame, a frame starting with '/'), a checkpoint that cannot be
// read or a task a robot cannot run is logged with ROS_FATAL and the node
// exits with status 1. Unknown private parameters are warned about.
//
// Topics (relative: remap them onto a robot's):
//   joint_states  (subscribed) sensor_msgs/JointState: every hinge and slide
//                 joint of the model by name, in any order; velocities may
//                 be left out (taken as zero)
//   command       std_msgs/Float64MultiArray, one value per actuator in the
//                 spec's order, in the actuators' units, clamped to their
//                 control ranges: the message of ros_control's
//                 JointGroupEffortController for motors, and of its
//                 JointGroupPositionController (joint targets) for a spec
//                 of position actuators (remap to <controller>/command).
//                 In position mode the safe command holds each joint at its
//                 last measured position, never a zero target, and nothing
//                 is sent before a first joint state has measured them
//   /diagnostics  diagnostic_msgs/DiagnosticArray, status "opac_policy:
//                 <node>": OK while the policy drives, ERROR while the safe
//                 command is sent and why; once a second and at each change
//
// It runs at the spec's control period. A joint state is answered at once
// unless a command went out less than 0.9 periods before (so a faster state
// stream is decimated to the control period, and a stream at the control
// period is answered state by state, as lockstep training did); a
// steady-clock timer at the control period covers the rest. It sends the
// policy's command for the newest joint state, or the safe command when that
// state is older than stale_periods periods, has a NaN or infinite value,
// lacks a joint, or the tf it needs is missing; it resumes by itself when
// fresh, usable states return (the previous action of the observation
// starts again from zero).
#include "opac/ros/policy_node.hpp"

#include <diagnostic_msgs/DiagnosticStatus.h>
#include <geometry_msgs/TransformStamped.h>

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "opac/ros/config_params.hpp"
#include "opac/ros/policy_node_config.hpp"
#include "opac/ros/ros_task.hpp"

namespace opac {
namespace {

double steady_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// ~safe_command for the controller's task: all zero when not given, else one
// value per actuator, each motor's within its control range (a position
// actuator's value is not used: it holds its joint's position).
std::vector<double> safe_command_of(const PolicyNodeConfig& config, const PolicyController& controller) {
  const EnvironmentInfo& info = controller.info();
  if (config.safe_command.empty()) return std::vector<double>(info.act_dim, 0.0);
  const std::vector<double>& safe = config.safe_command;
  if (safe.size() != static_cast<size_t>(info.act_dim)) {
    throw std::invalid_argument("~safe_command is " + PolicyNodeConfig::settings().text(config, "safe_command") +
                                ", " + std::to_string(safe.size()) + " values; it needs " +
                                std::to_string(info.act_dim) + ", one per actuator");
  }
  for (int i = 0; i < info.act_dim; ++i) {
    if (controller.task().position_actuator_joints()[static_cast<size_t>(i)] >= 0) continue;  // holds its position
    if (!(safe[i] >= info.ctrl_low[i] && safe[i] <= info.ctrl_high[i])) {
      throw std::invalid_argument("~safe_command[" + std::to_string(i) + "] (" + info.actuator_names[i] + ") is " +
                                  std::to_string(safe[i]) + ", outside its control range [" +
                                  std::to_string(info.ctrl_low[i]) + ", " + std::to_string(info.ctrl_high[i]) + "]");
    }
  }
  return safe;
}

// ~target_frames for the controller's task: the targets' names when not
// given, else one frame per target.
std::vector<std::string> target_frames_of(const PolicyNodeConfig& config, const PolicyController& controller) {
  const std::vector<std::string> targets = controller.target_names();
  if (config.target_frames.empty()) return targets;
  if (config.target_frames.size() != targets.size()) {
    throw std::invalid_argument("~target_frames is " + PolicyNodeConfig::settings().text(config, "target_frames") +
                                ", " + std::to_string(config.target_frames.size()) + " frames; it needs " +
                                std::to_string(targets.size()) + ", one tf frame per target of the spec");
  }
  return config.target_frames;
}

}  // namespace

PolicyNode::PolicyNode(ros::NodeHandle nh, ros::NodeHandle pnh) : nh_(nh), pnh_(pnh) {
  const PolicyNodeConfig config = read_policy_node_config(pnh_);
  warn_unknown_params(pnh_, PolicyNodeConfig::settings().names(), "opac_policy");
  checkpoint_ = config.checkpoint;
  CheckpointPolicy cp = read_checkpoint_policy(checkpoint_);
  auto task = make_task_of_node(nh_, cp.spec, config.model_path);
  controller_ = std::make_unique<PolicyController>(std::move(task), std::move(cp.policy));
  const EnvironmentInfo& info = controller_->info();
  period_ = info.dt / config.realtime_factor;

  watchdog_ = std::make_unique<StateWatchdog>(period_, config.stale_periods);
  safe_command_ = safe_command_of(config, *controller_);
  world_frame_ = config.world_frame;
  base_frame_ = config.base_frame.empty() ? controller_->base_body_name() : config.base_frame;
  target_frames_ = target_frames_of(config, *controller_);
  if (controller_->needs_base_pose() || !target_frames_.empty()) {
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh_);
  }

  command_msg_.data.assign(info.act_dim, 0.0);
  command_pub_ = nh_.advertise<std_msgs::Float64MultiArray>("command", 1);
  diagnostics_pub_ = nh_.advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 10);
  state_sub_ = nh_.subscribe("joint_states", 1, &PolicyNode::on_joint_state, this, ros::TransportHints().tcpNoDelay());
  timer_ = nh_.createSteadyTimer(ros::WallDuration(period_), &PolicyNode::on_tick, this);
  ROS_INFO("opac_policy: %s (%s, trained %s) at %.4f s a step; joints: %zu, actuators: %d, stale after %g periods; "
           "topics %s, %s",
           info.name.c_str(), checkpoint_.c_str(), cp.preset.c_str(), period_, controller_->needed_joints().size(),
           info.act_dim, config.stale_periods, state_sub_.getTopic().c_str(), command_pub_.getTopic().c_str());
  if (controller_->has_position_actuators()) {
    ROS_INFO("opac_policy: position actuators: the command is joint targets (JointGroupPositionController); the safe "
             "command holds the last measured positions");
  }
}

void PolicyNode::on_joint_state(const sensor_msgs::JointState::ConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  last_state_ = msg;
  controller_->remember_positions(msg->name, msg->position);
  std::string why;
  for (size_t i = 0; i < msg->position.size() && why.empty(); ++i)
    if (!std::isfinite(msg->position[i])) why = "joint " + (i < msg->name.size() ? msg->name[i] : "?") + " position is not finite";
  for (size_t i = 0; i < msg->velocity.size() && why.empty(); ++i)
    if (!std::isfinite(msg->velocity[i])) why = "joint " + (i < msg->name.size() ? msg->name[i] : "?") + " velocity is not finite";
  const double now = steady_now();
  watchdog_->on_state(now, why.empty(), why);
  if (now - last_sent_ >= 0.9 * period_) drive(now);
}

std::string PolicyNode::robot_state(RobotState& out) {
  out.names = last_state_->name;
  out.position = last_state_->position;
  out.velocity = last_state_->velocity;
  try {
    if (controller_->needs_base_pose()) {
      const auto t = tf_buffer_->lookupTransform(world_frame_, base_frame_, ros::Time(0));
      const auto& p = t.transform.translation;
      const auto& q = t.transform.rotation;
      out.base_pose = {p.x, p.y, p.z, q.w, q.x, q.y, q.z};
      out.has_base_pose = true;
    }
    out.targets.clear();
    for (const std::string& frame : target_frames_) {
      const auto t = tf_buffer_->lookupTransform(world_frame_, frame, ros::Time(0));
      out.targets.push_back({t.transform.translation.x, t.transform.translation.y, t.transform.translation.z});
    }
  } catch (const tf2::TransformException& e) {
    return std::string("tf: ") + e.what();
  }
  return "";
}

void PolicyNode::on_tick(const ros::SteadyTimerEvent&) {
  std::lock_guard<std::mutex> lock(mutex_);
  const double now = steady_now();
  if (now - last_sent_ >= 0.9 * period_ || watchdog_->check(now) != WatchdogState::kOk) drive(now);
}

void PolicyNode::drive(double now) {
  last_sent_ = now;
  WatchdogState state = watchdog_->check(now);
  std::string why;
  if (state == WatchdogState::kOk) {
    RobotState robot;
    why = robot_state(robot);
    if (why.empty()) {
      try {
        publish(controller_->command(robot));
        ++commands_;
      } catch (const std::invalid_argument& e) {
        why = e.what();
      }
    }
    if (!why.empty()) {
      state = WatchdogState::kBadState;
      watchdog_->on_state(now - watchdog_->age(now), false, why);
    }
  }
  if (state != WatchdogState::kOk) {
    if (!why.empty()) ROS_ERROR_THROTTLE(2.0, "opac_policy: sending the safe command: %s", why.c_str());
    controller_->reset_previous_action();
    // In position mode, nothing until the joints' positions are known.
    if (controller_->safe_command(safe_command_, hold_command_)) {
      publish(hold_command_);
      ++safe_commands_;
    }
  }
  publish_diagnostics(state, why.empty() && state != WatchdogState::kOk ? watchdog_->reason() : why, now);
}

void PolicyNode::publish(const std::vector<double>& command) {
  command_msg_.data = command;
  command_pub_.publish(command_msg_);
}

void PolicyNode::publish_diagnostics(WatchdogState state, const std::string& why, double now) {
  const bool changed = !reported_once_ || state != last_reported_ || why != last_why_;
  last_why_ = why;
  if (!changed && now - last_diagnostics_ < 1.0) return;
  if (changed && reported_once_) {
    if (state == WatchdogState::kOk) {
      ROS_INFO("opac_policy: fresh joint states: the policy drives again");
    } else {
      ROS_WARN("opac_policy: %s", watchdog_->describe(now).c_str());
    }
  }
  reported_once_ = true;
  last_reported_ = state;
  last_diagnostics_ = now;
  diagnostic_msgs::DiagnosticArray array;
  array.header.stamp = ros::Time::now();
  diagnostic_msgs::DiagnosticStatus s;
  s.name = "opac_policy: " + pnh_.getNamespace();  // the node's name, or the nodelet's
  s.hardware_id = controller_->info().name;
  s.level = state == WatchdogState::kOk ? diagnostic_msgs::DiagnosticStatus::OK : diagnostic_msgs::DiagnosticStatus::ERROR;
  s.message = watchdog_->describe(now);
  auto kv = [&](const std::string& k, const std::string& v) {
    diagnostic_msgs::KeyValue x;
    x.key = k;
    x.value = v;
    s.values.push_back(x);
  };
  kv("state", to_string(state));
  kv("checkpoint", checkpoint_);
  kv("policy commands", std::to_string(commands_));
  kv("safe commands", std::to_string(safe_commands_));
  kv("joint state age (s)", std::to_string(watchdog_->age(now)));
  array.status.push_back(s);
  diagnostics_pub_.publish(array);
}

}  // namespace opac
