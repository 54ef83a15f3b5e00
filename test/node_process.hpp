#pragma once
// The process behind a ROS node, for rostests that signal or kill it.

#include <ros/ros.h>
#include <xmlrpcpp/XmlRpc.h>

#include <string>

namespace opac_test {

// The process id of a node, from its own XML-RPC server (getPid); 0 if it
// is not registered or does not answer.
inline int pid_of(const std::string& node) {
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  args[1] = node;
  if (!ros::master::execute("lookupNode", args, result, payload, false)) return 0;
  const std::string uri = payload;
  // http://host:port/
  const size_t host_at = uri.find("//") + 2, port_at = uri.find(':', host_at), end = uri.find('/', port_at);
  if (host_at < 2 || port_at == std::string::npos) return 0;
  XmlRpc::XmlRpcClient client(uri.substr(host_at, port_at - host_at).c_str(),
                              std::stoi(uri.substr(port_at + 1, end - port_at - 1)), "/");
  XmlRpc::XmlRpcValue pid_args, pid_result;
  pid_args[0] = ros::this_node::getName();
  if (!client.execute("getPid", pid_args, pid_result) || pid_result.getType() != XmlRpc::XmlRpcValue::TypeArray ||
      pid_result.size() < 3 || static_cast<int>(pid_result[0]) != 1) {
    return 0;
  }
  return static_cast<int>(pid_result[2]);
}

}  // namespace opac_test
