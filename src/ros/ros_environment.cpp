#include "opac/ros/ros_environment.hpp"

#include <cmath>
#include <stdexcept>

#include "opac/GetTaskInfo.h"
#include "opac/Reset.h"

namespace opac {

RosEnvironment::RosEnvironment(const ros::NodeHandle& parent, const std::string& sim_namespace, double timeout_s)
    : namespace_(sim_namespace), timeout_s_(timeout_s), nh_(parent, sim_namespace) {
  nh_.setCallbackQueue(&queue_);
  reset_client_ = nh_.serviceClient<opac::Reset>("reset", true);
  info_client_ = nh_.serviceClient<opac::GetTaskInfo>("get_task_info");
  if (!ros::service::waitForService(nh_.resolveName("get_task_info"), ros::Duration(timeout_s)) ||
      !ros::service::waitForService(nh_.resolveName("reset"), ros::Duration(timeout_s))) {
    throw std::runtime_error("no mujoco_sim answers in namespace '" + nh_.getNamespace() + "' within " +
                             std::to_string(timeout_s) + " s");
  }
  opac::GetTaskInfo srv;
  if (!info_client_.call(srv) || !srv.response.success) {
    throw std::runtime_error("the sim in '" + nh_.getNamespace() + "' did not give its task info");
  }
  const auto& r = srv.response;
  if (r.mode != "lockstep") {
    throw std::runtime_error("the sim in '" + nh_.getNamespace() + "' runs in " + r.mode +
                             " mode; training and evaluation need lockstep");
  }
  info_.name = r.task;
  info_.obs_dim = static_cast<int>(r.obs_dim);
  info_.act_dim = static_cast<int>(r.act_dim);
  info_.ctrl_low = r.ctrl_low;
  info_.ctrl_high = r.ctrl_high;
  info_.joint_names = r.joint_names;
  info_.actuator_names = r.actuator_names;
  info_.dt = r.dt;
  info_.episode_limit = static_cast<int>(r.episode_limit);
  obs_.assign(info_.obs_dim, 0.0);
  command_.data.assign(info_.act_dim, 0.0);

  command_pub_ = nh_.advertise<std_msgs::Float64MultiArray>("command", 1);
  observation_sub_ = nh_.subscribe("observation", 8, &RosEnvironment::on_observation, this,
                                   ros::TransportHints().tcpNoDelay());
  wait_for_connections(timeout_s);
}

void RosEnvironment::wait_for_connections(double timeout_s) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (command_pub_.getNumSubscribers() == 0 || observation_sub_.getNumPublishers() == 0) {
    if (ros::WallTime::now() > deadline || !ros::ok()) {
      throw std::runtime_error("the sim in '" + nh_.getNamespace() + "' did not connect to command/observation");
    }
    queue_.callAvailable(ros::WallDuration(0.01));
  }
}

void RosEnvironment::on_observation(const opac::Observation::ConstPtr& msg) { inbox_.push_back(msg); }

const std::vector<double>& RosEnvironment::reset(uint64_t seed) {
  opac::Reset srv;
  srv.request.seed = seed;
  if (!reset_client_.call(srv)) {
    // A persistent connection may have dropped: retry once on a new one.
    reset_client_ = nh_.serviceClient<opac::Reset>("reset", true);
    if (!reset_client_.call(srv)) throw std::runtime_error("the sim in '" + nh_.getNamespace() + "' did not reset");
  }
  if (!srv.response.success) {
    throw std::runtime_error("the sim in '" + nh_.getNamespace() + "' refused reset: " + srv.response.message);
  }
  const auto& o = srv.response.observation;
  if (o.observation.size() != static_cast<size_t>(info_.obs_dim)) {
    throw std::runtime_error("the sim's observation has " + std::to_string(o.observation.size()) + " values, expected " +
                             std::to_string(info_.obs_dim));
  }
  obs_ = o.observation;
  episode_ = o.episode;
  rejected_ = o.rejected_commands;
  steps_ = 0;
  started_ = true;
  over_ = false;
  inbox_.clear();
  return obs_;
}

StepResult RosEnvironment::step(const std::vector<double>& action) {
  if (action.size() != static_cast<size_t>(info_.act_dim)) {
    throw std::invalid_argument("action has " + std::to_string(action.size()) + " values, the task takes " +
                                std::to_string(info_.act_dim));
  }
  for (double a : action) {
    if (!std::isfinite(a)) throw std::invalid_argument("action holds NaN or Inf");
  }
  if (!started_) throw std::logic_error("step before reset");
  if (over_) throw std::logic_error("the episode is over; call reset first");
  command_.data = action;
  command_pub_.publish(command_);

  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s_);
  for (;;) {
    while (!inbox_.empty()) {
      const opac::Observation::ConstPtr msg = inbox_.front();
      inbox_.pop_front();
      if (msg->episode != episode_) continue;
      if (msg->step == static_cast<uint32_t>(steps_ + 1)) {
        obs_ = msg->observation;
        rejected_ = msg->rejected_commands;
        ++steps_;
        StepResult result;
        result.reward = msg->reward;
        result.terminal = msg->terminal;
        result.truncated = msg->truncated;
        over_ = result.done();
        return result;
      }
      if (msg->step == static_cast<uint32_t>(steps_) && msg->rejected_commands > rejected_) {
        rejected_ = msg->rejected_commands;
        throw std::runtime_error("the sim in '" + nh_.getNamespace() + "' refused the command");
      }
    }
    const ros::WallDuration left = deadline - ros::WallTime::now();
    if (left <= ros::WallDuration(0) || !ros::ok()) {
      throw std::runtime_error("no observation from the sim in '" + nh_.getNamespace() + "' within " +
                               std::to_string(timeout_s_) + " s");
    }
    queue_.callAvailable(left);
  }
}

}  // namespace opac
