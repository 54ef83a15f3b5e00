// The mujoco_sim node: a thin ROS wrapper over one opac::MujocoTask. The
// parameters, topics, services and the two modes are documented at the top of
// src/ros/mujoco_sim_node.cpp. No physics or reward logic lives here: the
// task steps, rewards and terminates; this class converts and publishes.
#pragma once

#include <opac/GetTaskInfo.h>
#include <opac/Observation.h>
#include <opac/Reset.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Float64MultiArray.h>
#include <tf2_msgs/TFMessage.h>
#include <visualization_msgs/MarkerArray.h>

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "opac/sim/mujoco_task.hpp"
#include "opac/util/settings.hpp"

namespace opac {

enum class SimMode { kLockstep, kRealtime };

const char* to_string(SimMode mode);

// The node's private parameters, with their defaults.
struct SimNodeConfig {
  std::string task = "walker2d";
  std::string model_path;  // empty: the task's shipped model
  SimMode mode = SimMode::kLockstep;
  double realtime_factor = 1.0;
  uint64_t seed = 0;
  int episode_limit = 0;
  bool publish_clock = false;
  bool publish_tf = true;
  bool publish_markers = true;
  double visual_rate = 50.0;  // Hz of simulated time
  double marker_rate = 2.0;   // Hz of simulated time
  std::string frame_prefix;
  std::string world_frame = "world";
  bool auto_reset = true;  // realtime only
  bool randomize = false;  // the spec's randomisation (a training sim)

  // The one description of every parameter (name, member, parser, range,
  // help): reading, validation, the warning about unknown ones and the docs'
  // table all come from it.
  static const SettingTable<SimNodeConfig>& settings();
};

// Reads the private parameters (missing ones take their defaults) and
// validates them. Throws std::invalid_argument naming the parameter, its
// value and what is allowed, on a wrong type or an invalid value. The task
// name and model are checked when the task is made (MujocoSimNode).
SimNodeConfig read_sim_node_config(const ros::NodeHandle& private_nh);
void validate_sim_node_config(const SimNodeConfig& config);

class MujocoSimNode {
 public:
  // Reads the parameters from `private_nh`, makes the task, advertises the
  // topics and services relative to `nh`, and starts episode 1 with `seed`.
  // Throws std::invalid_argument (bad parameter, unknown task) or
  // std::runtime_error (model cannot be loaded); main logs it as ROS_FATAL
  // and exits non-zero.
  MujocoSimNode(ros::NodeHandle nh, ros::NodeHandle private_nh);

  ~MujocoSimNode();

  MujocoSimNode(const MujocoSimNode&) = delete;
  MujocoSimNode& operator=(const MujocoSimNode&) = delete;

  const SimNodeConfig& config() const { return config_; }
  const MujocoTask& task() const { return *task_; }
  const opac::Observation& observation() const { return obs_msg_; }

 private:
  void on_command(const std_msgs::Float64MultiArray::ConstPtr& msg);
  void on_effort_command(const std_msgs::Float64MultiArray::ConstPtr& msg);
  void handle_command(const std::vector<double>& action);
  bool on_reset(opac::Reset::Request& req, opac::Reset::Response& res);
  bool on_get_task_info(opac::GetTaskInfo::Request& req, opac::GetTaskInfo::Response& res);
  void on_realtime_timer(const ros::WallTimerEvent& event);

  // Starts an episode: the simulated time goes on from the last episode's.
  void start_episode(uint64_t seed);
  // One control step with `action` (already validated), then publishing.
  void step(const std::vector<double>& action);
  // Counts a refused command and republishes the current observation.
  void reject();
  // Publishes a fresh copy of obs_msg_ on `observation`.
  void publish_observation();

  double sim_time() const;
  void publish_clock(const ros::Time& stamp);
  // joint_states and tf at most visual_rate (always when `force`), markers
  // at most marker_rate (always when `force_markers`).
  void publish_scene(const ros::Time& stamp, bool force, bool force_markers);

  SimNodeConfig config_;
  // Held by every callback: commands run in the thread that delivers them,
  // the services and the timer on the node's spinner.
  std::mutex mutex_;
  std::unique_ptr<MujocoTask> task_;
  ros::NodeHandle nh_;

  ros::Publisher obs_pub_;
  ros::Publisher joint_pub_;
  ros::Publisher tf_pub_;
  ros::Publisher marker_pub_;
  ros::Publisher clock_pub_;
  ros::Subscriber command_sub_, effort_command_sub_;
  ros::ServiceServer reset_srv_;
  ros::ServiceServer info_srv_;
  ros::WallTimer realtime_timer_;

  // Messages reused step after step.
  opac::Observation obs_msg_;
  sensor_msgs::JointState joint_msg_;
  tf2_msgs::TFMessage tf_msg_;
  visualization_msgs::MarkerArray marker_msg_;
  rosgraph_msgs::Clock clock_msg_;

  // Simulated time of earlier episodes: stamps and /clock never go back.
  double time_offset_ = 0.0;
  bool any_episode_ = false;
  double visual_period_ = 0.0;
  double marker_period_ = 0.0;
  double last_visual_ = 0.0;
  double last_markers_ = 0.0;

  // Realtime mode: the held command and the wall-clock accounting.
  std::vector<double> held_action_;
  ros::WallTime realtime_origin_;
  int64_t realtime_steps_ = 0;
};

}  // namespace opac
