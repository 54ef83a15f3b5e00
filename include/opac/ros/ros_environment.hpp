// An Environment whose episodes run on a mujoco_sim node in lockstep over
// topics: reset() calls the sim's `reset` service, step() publishes one
// `command` and waits for the observation of the next step. Its
// observations arrive on a callback queue of its own, drained at once by a
// thread of its own (so that a flood from elsewhere on the topic cannot
// push the sim's messages out of the queue), and a trainer thread and an
// evaluation thread can each drive their own sim.
//
// Every observation is checked before it is used: it must come from the sim
// node itself (GetTaskInfo's `node`), have obs_dim finite values and a finite
// reward, and be the next step of the current episode. Anything else is
// refused, counted (rejected()) and logged, and never reaches the trainer.
// A sim running as a nodelet names its manager, the node of every nodelet in
// that process: observations from any other node are still refused.
//
// A sim that goes away mid-episode (its node died; roslaunch may respawn
// it) is noticed within about kLossPollS of the step that waits on it: step()
// throws EnvironmentInterrupted, and the next reset() waits up to the
// timeout for the sim to come back, checks it runs the same task, and goes
// on from a fresh episode.
#pragma once

#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <std_msgs/Float64MultiArray.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <deque>
#include <string>
#include <vector>

#include "opac/Observation.h"
#include "opac/sim/environment.hpp"

namespace opac {

// Observations refused, by reason (counted since the environment started).
struct RejectedObservations {
  uint64_t wrong_publisher = 0;  // not from the sim node
  uint64_t bad_size = 0;         // not obs_dim values
  uint64_t non_finite = 0;       // NaN or Inf in the observation or reward, or both end flags
  uint64_t out_of_sequence = 0;  // another episode or not the next step
  uint64_t total() const { return wrong_publisher + bad_size + non_finite + out_of_sequence; }
};

class RosEnvironment : public Environment {
 public:
  static constexpr double kLossPollS = 0.02;
  // roscpp's queue of the subscription; observations are checked as they
  // are delivered (inline_callback_queue.hpp), so it holds at most one.
  static constexpr uint32_t kObservationQueue = 1000;
  // A step not answered this long is asked again: the subscription is made
  // anew and the sim's latched last observation comes once more (should a
  // connection have lost it).
  static constexpr double kResubscribeS = 0.5;

  // Waits up to timeout_s for the sim in `sim_namespace` (its services and
  // topics) and reads its task info; throws std::runtime_error if it does not
  // come up or does not run in lockstep mode.
  RosEnvironment(const ros::NodeHandle& parent, const std::string& sim_namespace, double timeout_s);
  ~RosEnvironment() override;

  const EnvironmentInfo& info() const override { return info_; }
  const std::vector<double>& reset(uint64_t seed) override;
  // Throws std::runtime_error when the sim refuses the command or does not
  // answer within the timeout.
  StepResult step(const std::vector<double>& action) override;
  const std::vector<double>& observation() const override { return obs_; }
  int steps() const override { return steps_; }

  const std::string& sim_namespace() const { return namespace_; }
  // Safe to read from any thread.
  RejectedObservations rejected() const;
  uint64_t interruptions() const { return interruptions_.load(); }

 private:
  void on_observation(const ros::MessageEvent<opac::Observation const>& event);
  void refuse(std::atomic<uint64_t>& counter, const std::string& why, const std::string& publisher);
  // The next checked observation, or null after `wait`.
  opac::Observation::ConstPtr next_observation(ros::WallDuration wait);
  void clear_inbox();
  void subscribe();
  // The sim's command subscriber left: its node died (or restarted).
  void on_command_disconnect(const ros::SingleSubscriberPublisher& link);
  // Reads the sim's task info; the first call fills info_, later ones
  // (after a restart) check that the sim still runs the same task.
  void read_task_info(double timeout_s);
  void wait_for_connections(double timeout_s);
  bool connected() const;
  // The sim went away: forget the episode and say so.
  [[noreturn]] void lost(const std::string& why);
  // Counts an interruption, once per outage: from the sim's loss until it
  // answers a step again. A sim that goes away between episodes can still
  // answer the reset before its node is gone, and then fail the first step;
  // a late notice of the old sim's leaving can come after the new one is
  // connected. Each is the one outage already counted.
  void count_interruption();

  std::string namespace_;
  double timeout_s_;
  ros::CallbackQueue queue_;
  ros::NodeHandle nh_;
  ros::Publisher command_pub_;
  ros::Subscriber observation_sub_;
  ros::ServiceClient reset_client_;
  ros::ServiceClient info_client_;
  EnvironmentInfo info_;
  std::string sim_node_;  // the only publisher of observations accepted
  std::vector<double> obs_;
  std::unique_ptr<ros::AsyncSpinner> spinner_;  // serves queue_
  std::mutex inbox_mutex_;                       // inbox_ and sim_node_
  std::condition_variable inbox_ready_;
  std::deque<opac::Observation::ConstPtr> inbox_;
  uint32_t episode_ = 0;
  uint32_t rejected_ = 0;
  int steps_ = 0;
  bool started_ = false;
  bool over_ = false;
  bool interrupted_ = false;  // lost mid-episode; the next reset waits for the sim
  std::atomic<bool> sim_gone_{false};  // set from the queue's thread
  std::atomic<uint64_t> interruptions_{0};
  bool outage_counted_ = false;  // counted, and no step answered since
  std::atomic<uint64_t> wrong_publisher_{0}, bad_size_{0}, non_finite_{0}, out_of_sequence_{0};
};

}  // namespace opac
