// The opac_agent node: the core's Trainer driving a training sim and an
// evaluation sim (each a mujoco_sim node in its own namespace) over topics,
// with services to train, pause, evaluate, save and load checkpoints, a status
// topic and progress logging. A trained policy runs as a controller in
// opac_policy (policy_node.hpp).
#pragma once

#include <ros/ros.h>
#include <std_srvs/Trigger.h>

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "opac/Evaluate.h"
#include "opac/LoadCheckpoint.h"
#include "opac/Observation.h"
#include "opac/SaveCheckpoint.h"
#include "opac/Train.h"
#include "opac/io/checkpoint_sandbox.hpp"
#include "opac/ros/ros_environment.hpp"
#include "opac/training/trainer.hpp"
#include "opac/sim/task_spec.hpp"

namespace opac {

class AgentNode {
 public:
  // Threads serving the services, timers and status (an evaluation holds
  // its thread for seconds): opac_agent's spinner and the nodelet's.
  static constexpr int kServiceThreads = 4;

  // Reads the parameters (AgentNodeConfig, agent_node_config.hpp), connects
  // to the sims and advertises the services. Throws std::runtime_error /
  // std::invalid_argument on a bad parameter or a sim that does not come up.
  AgentNode(ros::NodeHandle nh, ros::NodeHandle pnh);
  ~AgentNode();

  // For a clean exit (SIGINT, SIGTERM): stops training after the current
  // step and writes a final checkpoint to the run's default path (with the
  // replay buffer when trainer/checkpoint_replay_buffer is set), unless the
  // run diverged, whose last good checkpoint is kept.
  void stop_and_checkpoint();

 private:
  bool on_train(opac::Train::Request& req, opac::Train::Response& res);
  bool on_pause(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  bool on_evaluate(opac::Evaluate::Request& req, opac::Evaluate::Response& res);
  bool on_save(opac::SaveCheckpoint::Request& req, opac::SaveCheckpoint::Response& res);
  bool on_load(opac::LoadCheckpoint::Request& req, opac::LoadCheckpoint::Response& res);
  void publish_status();
  // Starts a training run of `steps` in the worker thread; returns a
  // human-readable answer and whether it started.
  bool start_training(uint64_t steps, std::string& message);
  // Stops the training run after its current step and waits for the worker
  // to end; `lock` holds worker_mutex_.
  void stop_worker(std::unique_lock<std::mutex>& lock);

  ros::NodeHandle nh_, pnh_, services_;
  std::string task_;
  TaskSpec task_spec_;
  std::string preset_;
  std::string log_dir_;
  std::unique_ptr<Environment> train_env_, eval_env_;
  RosEnvironment* train_sim_ = nullptr;  // the same objects as train_env_, eval_env_
  RosEnvironment* eval_sim_ = nullptr;
  std::unique_ptr<Trainer> trainer_;
  std::unique_ptr<CheckpointSandbox> sandbox_;  // where service callers may save and load

  std::mutex worker_mutex_;
  std::condition_variable worker_done_;  // busy_ went false
  std::thread worker_;
  std::atomic<bool> busy_{false};
  std::atomic<bool> paused_{false};  // the last run was stopped by /opac/pause

  ros::ServiceServer train_srv_, pause_srv_, evaluate_srv_, save_srv_, load_srv_;
  ros::Publisher status_pub_;
  ros::WallTimer status_timer_;

};

}  // namespace opac
