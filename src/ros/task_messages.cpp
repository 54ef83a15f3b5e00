#include "opac/ros/task_messages.hpp"

#include <algorithm>

namespace opac {

void to_message(const EnvironmentInfo& info, opac::GetTaskInfo::Response& res) {
  res.task = info.name;
  res.spec_hash = info.spec_hash;
  res.spec_file = info.spec_file;
  res.spec = info.spec_text;
  res.obs_dim = static_cast<uint32_t>(info.obs_dim);
  res.act_dim = static_cast<uint32_t>(info.act_dim);
  res.ctrl_low = info.ctrl_low;
  res.ctrl_high = info.ctrl_high;
  res.joint_names = info.joint_names;
  res.actuator_names = info.actuator_names;
  res.dt = info.dt;
  res.episode_limit = static_cast<uint32_t>(info.episode_limit);
}

EnvironmentInfo from_message(const opac::GetTaskInfo::Response& r) {
  EnvironmentInfo info;
  info.name = r.task;
  info.obs_dim = static_cast<int>(r.obs_dim);
  info.act_dim = static_cast<int>(r.act_dim);
  info.ctrl_low = r.ctrl_low;
  info.ctrl_high = r.ctrl_high;
  info.joint_names = r.joint_names;
  info.actuator_names = r.actuator_names;
  info.dt = r.dt;
  info.episode_limit = static_cast<int>(r.episode_limit);
  info.spec_hash = r.spec_hash;
  info.spec_file = r.spec_file;
  info.spec_text = r.spec;
  return info;
}

void set_reset(opac::Observation& msg, const ros::Time& stamp, const std::vector<double>& obs) {
  set_step(msg, stamp, 0, StepResult{}, obs);
}

void set_step(opac::Observation& msg, const ros::Time& stamp, uint32_t step, const StepResult& r,
              const std::vector<double>& obs) {
  msg.header.stamp = stamp;
  msg.step = step;
  msg.reward = r.reward;
  msg.terminal = r.terminal;
  msg.truncated = r.truncated;
  std::copy(obs.begin(), obs.end(), msg.observation.begin());
}

StepResult step_result(const opac::Observation& msg) {
  StepResult r;
  r.reward = msg.reward;
  r.terminal = msg.terminal;
  r.truncated = msg.truncated;
  return r;
}

}  // namespace opac
