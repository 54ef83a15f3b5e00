// The checks every Environment makes of an action before it steps.
#include "opac/sim/environment.hpp"

#include <cmath>

namespace opac {

std::string action_problem(const EnvironmentInfo& info, const std::vector<double>& action) {
  if (action.size() != static_cast<size_t>(info.act_dim)) {
    return "the action has " + std::to_string(action.size()) + " values, the task takes " +
           std::to_string(info.act_dim) + " (one per actuator, in [-1, 1])";
  }
  for (size_t i = 0; i < action.size(); ++i) {
    if (std::isfinite(action[i])) continue;
    const std::string actuator = i < info.actuator_names.size() ? " (actuator " + info.actuator_names[i] + ")" : "";
    return "action[" + std::to_string(i) + "]" + actuator + " is " + (std::isnan(action[i]) ? "NaN" : "infinite");
  }
  return "";
}

}  // namespace opac
