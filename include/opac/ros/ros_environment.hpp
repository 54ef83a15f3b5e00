// An Environment whose episodes run on a mujoco_sim node in lockstep over
// topics: reset() calls the sim's `reset` service, step() publishes one
// `command` and waits for the observation of the next step. Its own
// callback queue is served by the thread that calls step(), so a trainer
// thread and an evaluation thread can each drive their own sim.
#pragma once

#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <std_msgs/Float64MultiArray.h>

#include <deque>
#include <string>
#include <vector>

#include "opac/Observation.h"
#include "opac/sim/environment.hpp"

namespace opac {

class RosEnvironment : public Environment {
 public:
  // Waits up to timeout_s for the sim in `sim_namespace` (its services and
  // topics) and reads its task info; throws std::runtime_error if it does not
  // come up or does not run in lockstep mode.
  RosEnvironment(const ros::NodeHandle& parent, const std::string& sim_namespace, double timeout_s);

  const EnvironmentInfo& info() const override { return info_; }
  const std::vector<double>& reset(uint64_t seed) override;
  // Throws std::runtime_error when the sim refuses the command or does not
  // answer within the timeout.
  StepResult step(const std::vector<double>& action) override;
  const std::vector<double>& observation() const override { return obs_; }
  int steps() const override { return steps_; }

  const std::string& sim_namespace() const { return namespace_; }

 private:
  void on_observation(const opac::Observation::ConstPtr& msg);
  void wait_for_connections(double timeout_s);

  std::string namespace_;
  double timeout_s_;
  ros::CallbackQueue queue_;
  ros::NodeHandle nh_;
  ros::Publisher command_pub_;
  ros::Subscriber observation_sub_;
  ros::ServiceClient reset_client_;
  ros::ServiceClient info_client_;
  EnvironmentInfo info_;
  std::vector<double> obs_;
  std_msgs::Float64MultiArray command_;
  std::deque<opac::Observation::ConstPtr> inbox_;
  uint32_t episode_ = 0;
  uint32_t rejected_ = 0;
  int steps_ = 0;
  bool started_ = false;
  bool over_ = false;
};

}  // namespace opac
