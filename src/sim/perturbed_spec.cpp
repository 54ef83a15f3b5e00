#include "opac/sim/perturbed_spec.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace opac {
namespace {

YAML::Node flow_pair(double a, double b) {
  YAML::Node n(YAML::NodeType::Sequence);
  n.push_back(a);
  n.push_back(b);
  return n;
}

YAML::Node term(const std::string& name) {
  YAML::Node t(YAML::NodeType::Map);
  t["term"] = name;
  return t;
}

}  // namespace

const std::vector<std::string>& perturbation_axes() {
  static const std::vector<std::string> axes = {"mass", "friction", "latency", "noise", "push"};
  return axes;
}

double nominal_value(const std::string& axis) { return axis == "mass" || axis == "friction" ? 1.0 : 0.0; }

std::vector<Perturbation> default_robustness_grid() {
  std::vector<Perturbation> grid = {{"nominal", 0}};
  for (const char* axis : {"mass", "friction"})
    for (int k = 0; k <= 8; ++k)
      if (k != 4) grid.push_back({axis, 0.5 + 0.125 * k});
  for (int k = 1; k <= 3; ++k) grid.push_back({"latency", static_cast<double>(k)});
  for (double s : {0.01, 0.02, 0.05, 0.1}) grid.push_back({"noise", s});
  for (double v : {0.25, 0.5, 1.0, 2.0}) grid.push_back({"push", v});
  return grid;
}

TaskSpec perturbed_spec(const TaskSpec& spec, const Perturbation& p, const std::string& base_body) {
  const double v = p.value;
  if (!std::isfinite(v)) throw std::invalid_argument("a perturbation's value must be finite");
  YAML::Node root = YAML::Load(spec.text);
  root.remove("randomize");
  YAML::Node randomize(YAML::NodeType::Sequence);
  if (p.axis == "mass" || p.axis == "friction") {
    // Every body's mass, or every geom's friction, scaled by v.
    if (!(v >= 0)) throw std::invalid_argument("a " + p.axis + " scale must not be negative");
    const bool mass = p.axis == "mass";
    YAML::Node t = term(mass ? "body_mass" : "friction");
    t[mass ? "bodies" : "geoms"] = "all";
    t["scale"] = flow_pair(v, v);
    randomize.push_back(t);
  } else if (p.axis == "latency") {
    if (!(v >= 0) || v != std::floor(v) || v > 100) throw std::invalid_argument("a latency is 0 to 100 whole control periods");
    YAML::Node t = term("action_latency");
    YAML::Node periods(YAML::NodeType::Sequence);
    periods.push_back(static_cast<int>(v));
    periods.push_back(static_cast<int>(v));
    t["periods"] = periods;
    randomize.push_back(t);
  } else if (p.axis == "push") {
    if (!(v >= 0)) throw std::invalid_argument("a push's size must not be negative");
    if (v > 0) {
      YAML::Node t = term("push");
      t["body"] = base_body;
      YAML::Node size(YAML::NodeType::Sequence);
      for (int k = 0; k < 3; ++k) size.push_back(v);
      t["velocity"] = size;
      t["interval"] = 2.0;
      randomize.push_back(t);
    }
  } else if (p.axis == "noise") {
    if (!(v >= 0)) throw std::invalid_argument("a noise's std must not be negative");
  } else if (p.axis != "nominal") {
    throw std::invalid_argument("unknown perturbation '" + p.axis + "' (nominal, mass, friction, latency, noise, push)");
  }
  if (randomize.size() > 0) root["randomize"] = randomize;
  YAML::Node observation = root["observation"];
  if (observation.IsSequence()) {
    for (size_t i = 0; i < observation.size(); ++i) {
      YAML::Node t = observation[i];
      if (!t.IsMap()) continue;
      t.remove("noise");
      if (p.axis == "noise" && v > 0 && t["term"].IsDefined() && t["term"].as<std::string>() != "history") {
        t["noise"]["normal"] = v;
      }
    }
  }
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << root;
  return task_spec_from_text(std::string(out.c_str()) + "\n", spec.file);
}

}  // namespace opac
