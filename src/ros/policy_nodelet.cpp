// opac/PolicyNodelet: opac_policy (opac::PolicyNode, same parameters and
// topics; see src/ros/policy_node.cpp) as a nodelet, on a callback queue and
// a thread of its own so that nothing else in the manager delays its ticks.
#include <pluginlib/class_list_macros.hpp>

#include "opac/ros/nodelet_threads.hpp"
#include "opac/ros/policy_node.hpp"

namespace opac {

constexpr char kPolicyName[] = "opac_policy";
class PolicyNodelet : public NodeOnOwnThread<PolicyNode, kPolicyName> {};

}  // namespace opac

PLUGINLIB_EXPORT_CLASS(opac::PolicyNodelet, nodelet::Nodelet)
