// Conversions between the task's core types and its messages, both ways, in
// one place: EnvironmentInfo and opac/GetTaskInfo (what a sim answers and
// its clients read), a step or reset and opac/Observation (what a sim
// publishes and RosEnvironment turns back into a StepResult).
#pragma once

#include <opac/GetTaskInfo.h>
#include <opac/Observation.h>
#include <ros/time.h>

#include <cstdint>
#include <string>
#include <vector>

#include "opac/sim/environment.hpp"

namespace opac {

// The task's part of a GetTaskInfo answer (success, message, mode and node
// are the sim's own).
void to_message(const EnvironmentInfo& info, opac::GetTaskInfo::Response& response);
// The task a GetTaskInfo answer describes.
EnvironmentInfo from_message(const opac::GetTaskInfo::Response& response);

// `msg` after a reset (step 0, no reward) or after step `step` with
// `result`, at `stamp`, with the task's observation `obs` (of the size the
// message already holds); the episode and the rejected-command counter are
// the sim's and stay.
void set_reset(opac::Observation& msg, const ros::Time& stamp, const std::vector<double>& obs);
void set_step(opac::Observation& msg, const ros::Time& stamp, uint32_t step, const StepResult& result,
              const std::vector<double>& obs);
// The step's result an observation message carries.
StepResult step_result(const opac::Observation& msg);

}  // namespace opac
