// A callback queue and threads of a nodelet's own, in place of its
// manager's: the nodelets of this package run their node on one (see
// src/ros/mujoco_sim_nodelet.cpp and agent_nodelet.cpp for why).
#pragma once

#include <ros/callback_queue.h>
#include <ros/ros.h>

#include <memory>

namespace opac {

class NodeletThreads {
 public:
  NodeletThreads() = default;
  NodeletThreads(const NodeletThreads&) = delete;
  NodeletThreads& operator=(const NodeletThreads&) = delete;
  ~NodeletThreads() { stop(); }

  // A copy of `handle` whose callbacks go to this queue.
  ros::NodeHandle on_queue(ros::NodeHandle handle) {
    handle.setCallbackQueue(&queue_);
    return handle;
  }
  // Starts `threads` threads serving the queue.
  void start(int threads) {
    spinner_ = std::make_unique<ros::AsyncSpinner>(threads, &queue_);
    spinner_->start();
  }
  // Stops them, waiting for the callbacks under way; none runs after.
  void stop() {
    if (spinner_) spinner_->stop();
  }

 private:
  ros::CallbackQueue queue_;
  std::unique_ptr<ros::AsyncSpinner> spinner_;
};

}  // namespace opac
