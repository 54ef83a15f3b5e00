// opac/PolicyNodelet: opac_policy (opac::PolicyNode, same parameters and
// topics; see src/ros/policy_node.cpp) as a nodelet, on a callback queue and
// a thread of its own so that nothing else in the manager delays its ticks.
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include <exception>
#include <memory>

#include "opac/ros/nodelet_threads.hpp"
#include "opac/ros/policy_node.hpp"
#include "opac/util/line_buffered_stdio.hpp"

namespace opac {

class PolicyNodelet : public nodelet::Nodelet {
 public:
  ~PolicyNodelet() override {
    threads_.stop();
    node_.reset();
  }

 private:
  void onInit() override {
    line_buffer_stdio();
    try {
      node_ = std::make_unique<PolicyNode>(threads_.on_queue(getNodeHandle()), threads_.on_queue(getPrivateNodeHandle()));
    } catch (const std::exception& e) {
      NODELET_FATAL("opac_policy: %s", e.what());
      throw;
    }
    threads_.start(1);
  }

  NodeletThreads threads_;
  std::unique_ptr<PolicyNode> node_;
};

}  // namespace opac

PLUGINLIB_EXPORT_CLASS(opac::PolicyNodelet, nodelet::Nodelet)
