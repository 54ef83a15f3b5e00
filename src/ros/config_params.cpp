#include "opac/ros/config_params.hpp"

#include <algorithm>
#include <set>
#include <sstream>
#include <stdexcept>

namespace opac {

std::string param_text(XmlRpc::XmlRpcValue& v, const std::string& name) {
  std::ostringstream o;
  o.precision(17);
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return static_cast<bool>(v) ? "true" : "false";
    case XmlRpc::XmlRpcValue::TypeInt:
      return std::to_string(static_cast<int>(v));
    case XmlRpc::XmlRpcValue::TypeDouble:
      o << static_cast<double>(v);
      return o.str();
    case XmlRpc::XmlRpcValue::TypeString:
      return static_cast<std::string>(v);
    case XmlRpc::XmlRpcValue::TypeArray:
      for (int i = 0; i < v.size(); ++i) {
        if (i) o << ",";
        o << param_text(v[i], name);
      }
      return o.str();
    default:
      throw std::invalid_argument("parameter " + name + " has a type opac cannot read");
  }
}

namespace {

template <typename Config>
void apply(const ros::NodeHandle& nh, const std::string& group, Config& config) {
  XmlRpc::XmlRpcValue values;
  if (!nh.getParam(group, values)) return;
  const std::string where = nh.resolveName(group);
  if (values.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
    throw std::invalid_argument("parameter " + where + " must be a dictionary of fields");
  }
  for (auto& [key, value] : values) config.set(key, param_text(value, where + "/" + key));
}

}  // namespace

void apply_learner_params(const ros::NodeHandle& nh, LearnerConfig& config) { apply(nh, "learner", config); }

void apply_trainer_params(const ros::NodeHandle& nh, TrainerConfig& config) { apply(nh, "trainer", config); }

std::vector<std::string> unknown_params(const std::vector<std::string>& all, const std::string& ns,
                                        const std::vector<std::string>& known) {
  const std::string prefix = ns + "/";
  std::set<std::string> unknown;
  for (const std::string& full : all) {
    if (full.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string name = full.substr(prefix.size(), full.find('/', prefix.size()) - prefix.size());
    if (std::find(known.begin(), known.end(), name) == known.end()) unknown.insert(name);
  }
  return {unknown.begin(), unknown.end()};
}

void warn_unknown_params(const ros::NodeHandle& private_nh, const std::vector<std::string>& known,
                         const std::string& node) {
  std::vector<std::string> all;
  if (!ros::param::getParamNames(all)) return;
  for (const std::string& name : unknown_params(all, private_nh.getNamespace(), known)) {
    ROS_WARN("%s: unknown parameter ~%s is ignored", node.c_str(), name.c_str());
  }
}

void check_frame_param(const std::string& name, const std::string& frame, bool may_be_empty) {
  if (frame.empty() && !may_be_empty) {
    throw std::invalid_argument("parameter ~" + name + " is empty; it must name a frame");
  }
  if (!frame.empty() && frame[0] == '/') {
    throw std::invalid_argument("parameter ~" + name + " is '" + frame + "'; tf2 frames do not start with '/'");
  }
}

}  // namespace opac
