// A callback queue and threads of a nodelet's own, in place of its
// manager's: the nodelets of this package run their node on one (see
// src/ros/mujoco_sim_nodelet.cpp and agent_nodelet.cpp for why).
#pragma once

#include <nodelet/nodelet.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>

#include <exception>
#include <memory>

#include "opac/util/line_buffered_stdio.hpp"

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

// A nodelet that runs one `Node` (constructed from its node handles) on a
// queue and a thread of its own. `name` is what its fatal log line starts
// with: a Node that cannot be built (a bad parameter, a model that does not
// load) fails the load, so the manager reports it and `nodelet load` exits
// non-zero, as the node's own executable does.
template <class Node, const char* name>
class NodeOnOwnThread : public nodelet::Nodelet {
 public:
  ~NodeOnOwnThread() override {
    threads_.stop();  // first: no callback runs on a node half destroyed
    node_.reset();
  }

 private:
  void onInit() override {
    // The manager is nodelet's own executable, which leaves stdout
    // block-buffered on a pipe: our log lines would wait there until exit.
    line_buffer_stdio();
    try {
      node_ = std::make_unique<Node>(threads_.on_queue(getNodeHandle()), threads_.on_queue(getPrivateNodeHandle()));
    } catch (const std::exception& e) {
      NODELET_FATAL("%s: %s", name, e.what());
      throw;
    }
    threads_.start(1);
  }

  NodeletThreads threads_;
  std::unique_ptr<Node> node_;
};

}  // namespace opac
