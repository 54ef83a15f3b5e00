// Reads the learner's and the trainer's fields from the ROS parameter server
// (what the launch files load from config/*.yaml): every field the core
// knows, under <ns>/learner/<field> and <ns>/trainer/<field>, is applied on
// top of the preset's defaults. A parameter of the wrong type or value, or
// an unknown field under those namespaces, throws std::invalid_argument
// naming it.
#pragma once

#include <ros/ros.h>

#include "opac/rl/learner_config.hpp"
#include "opac/rl/trainer.hpp"

namespace opac {

void apply_learner_params(const ros::NodeHandle& nh, LearnerConfig& config);
void apply_trainer_params(const ros::NodeHandle& nh, TrainerConfig& config);

}  // namespace opac
