#include "spec_model.hpp"

#include <tinyxml2.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include "opac/sim/task_registry.hpp"

namespace opac {
namespace spec {
namespace {

namespace fs = std::filesystem;

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A file in the temporary folder, removed with the object.
class TempFile {
 public:
  explicit TempFile(const std::string& suffix) {
    const char* tmp = std::getenv("TMPDIR");
    std::string tmpl = std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/opac_model_XXXXXX" + suffix;
    const int fd = mkstemps(&tmpl[0], static_cast<int>(suffix.size()));
    if (fd < 0) throw TaskSpecError("cannot create a temporary file for the model in " + tmpl);
    close(fd);
    path_ = tmpl;
  }
  ~TempFile() { std::remove(path_.c_str()); }
  const std::string& path() const { return path_; }
  void write(const std::string& text) const {
    std::ofstream out(path_, std::ios::binary);
    out << text;
    if (!out) throw TaskSpecError("cannot write the temporary model file " + path_);
  }

 private:
  std::string path_;
};

MjModelPtr load_xml(const std::string& path, const std::string& what) {
  std::lock_guard<std::recursive_mutex> lock(xml_mutex());
  char error[1000] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  if (m == nullptr) throw TaskSpecError("cannot load " + what + ": " + error);
  return MjModelPtr(m);
}

std::string xml_text(tinyxml2::XMLDocument& doc) {
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  return printer.CStr();
}

std::string number(double x) {
  std::ostringstream s;
  s.precision(17);
  s << x;
  return s.str();
}

struct UrdfActuator {
  std::string joint;
  bool position = false;  // a position servo (kp, kv); else a motor (gear)
  double gear = 1;
  double kp = 0, kv = 0;
  double low = 0, high = 0;
  double effort = 0;      // the URDF's effort limit (0: none)
};

// A movable URDF joint's limits.
struct UrdfJoint {
  double effort = 0;
  bool has_position_limits = false;
  double lower = 0, upper = 0;
};

// The URDF's joints that can move (not fixed), with their limits.
std::map<std::string, UrdfJoint> urdf_joints(tinyxml2::XMLElement* robot) {
  std::map<std::string, UrdfJoint> out;
  for (auto* j = robot->FirstChildElement("joint"); j != nullptr; j = j->NextSiblingElement("joint")) {
    const char* name = j->Attribute("name");
    const char* type = j->Attribute("type");
    if (name == nullptr || (type != nullptr && std::string(type) == "fixed")) continue;
    UrdfJoint joint;
    if (auto* limit = j->FirstChildElement("limit")) {
      limit->QueryDoubleAttribute("effort", &joint.effort);
      const bool bounded = type != nullptr && (std::string(type) == "revolute" || std::string(type) == "prismatic");
      joint.has_position_limits = bounded && limit->QueryDoubleAttribute("lower", &joint.lower) == tinyxml2::XML_SUCCESS &&
                                  limit->QueryDoubleAttribute("upper", &joint.upper) == tinyxml2::XML_SUCCESS &&
                                  joint.lower < joint.upper;
    }
    out[name] = joint;
  }
  return out;
}

// A position actuator's kp and kv, and its target range (the joint's
// limits unless ctrl_range is given).
void read_position_actuator(const Node& a, const UrdfJoint& joint, UrdfActuator& act) {
  check_keys(a, {"joint", "type", "kp", "kv", "ctrl_range"}, "a position actuator");
  act.position = true;
  act.kp = get_number(a, "kp");
  if (!(act.kp > 0)) fail(a["kp"], "a position actuator's kp must be a positive number");
  act.kv = get_number(a, "kv", 0.0);
  if (!(act.kv >= 0)) fail(a["kv"], "a position actuator's kv must not be negative");
  if (a.has("ctrl_range")) {
    const auto r = get_numbers(a, "ctrl_range", 2);
    act.low = r[0];
    act.high = r[1];
  } else if (joint.has_position_limits) {
    act.low = joint.lower;
    act.high = joint.upper;
  } else {
    fail(a, "joint '" + act.joint + "' has no position limits in the URDF: give the position actuator a ctrl_range "
            "(its targets' range)");
  }
}

std::vector<UrdfActuator> urdf_actuators(const Node& urdf, const std::map<std::string, UrdfJoint>& joints) {
  const Node list = require(urdf, "actuators");
  if (!list.is_sequence() || list.size() == 0) fail(list, "'urdf: actuators' must list the actuated joints");
  std::vector<std::string> names;
  for (const auto& kv : joints) names.push_back(kv.first);
  std::vector<UrdfActuator> out;
  for (size_t i = 0; i < list.size(); ++i) {
    const Node a = list.at(i);
    if (!a.is_map()) fail(a, "an actuator is a map: {joint: NAME, ...}");
    UrdfActuator act;
    act.joint = get_string(a, "joint");
    const auto it = joints.find(act.joint);
    if (it == joints.end()) {
      fail(a["joint"], "unknown joint '" + act.joint + "' in the URDF (its movable joints: " + join(names) + ")");
    }
    act.effort = it->second.effort;
    const std::string type = get_string(a, "type", "motor");
    if (type == "position") {
      read_position_actuator(a, it->second, act);
    } else if (type != "motor") {
      fail(a["type"], "an actuator's type is motor or position, got '" + type + "'");
    } else {
      check_keys(a, {"joint", "type", "gear", "ctrl_range"}, "a motor");
      act.gear = get_number(a, "gear", 1.0);
      if (!(act.gear > 0)) fail(a, "an actuator's gear must be positive");
      if (a.has("ctrl_range")) {
        const auto r = get_numbers(a, "ctrl_range", 2);
        act.low = r[0];
        act.high = r[1];
      } else if (it->second.effort > 0) {
        // The URDF's effort limit is the joint's torque (force) limit; the
        // motor's control times its gear is the torque.
        act.high = it->second.effort / act.gear;
        act.low = -act.high;
      } else {
        fail(a, "joint '" + act.joint + "' has no effort limit in the URDF: give the actuator a ctrl_range");
      }
    }
    if (!(act.low < act.high) || !std::isfinite(act.low) || !std::isfinite(act.high)) {
      fail(a.has("ctrl_range") ? a["ctrl_range"] : a, "an actuator's ctrl_range must be [low, high] of finite numbers with low < high");
    }
    out.push_back(act);
  }
  return out;
}

// A fixed joint from a link called `world` that the URDF does not define,
// as URDFs written for Gazebo or Drake have: the world itself. The joint is
// taken out and its origin becomes the root link's pose.
struct WorldJoint {
  bool found = false;
  std::array<double, 3> xyz{0, 0, 0};
  std::array<double, 4> quat{1, 0, 0, 0};
};

std::array<double, 3> urdf_triple(tinyxml2::XMLElement* origin, const char* attribute) {
  std::array<double, 3> v{0, 0, 0};
  const char* text = origin != nullptr ? origin->Attribute(attribute) : nullptr;
  if (text != nullptr) {
    std::istringstream in(text);
    in >> v[0] >> v[1] >> v[2];
  }
  return v;
}

WorldJoint take_world_joint(tinyxml2::XMLElement* robot, const std::string& what) {
  WorldJoint w;
  for (auto* l = robot->FirstChildElement("link"); l != nullptr; l = l->NextSiblingElement("link")) {
    if (l->Attribute("name") != nullptr && std::string(l->Attribute("name")) == "world") return w;  // a link of its own
  }
  for (auto* j = robot->FirstChildElement("joint"); j != nullptr;) {
    auto* next = j->NextSiblingElement("joint");
    auto* parent = j->FirstChildElement("parent");
    if (parent != nullptr && parent->Attribute("link") != nullptr && std::string(parent->Attribute("link")) == "world") {
      const std::string name = j->Attribute("name") != nullptr ? j->Attribute("name") : "?";
      const std::string type = j->Attribute("type") != nullptr ? j->Attribute("type") : "?";
      if (type != "fixed" || w.found) {
        throw TaskSpecError(what + ": joint '" + name + "' (" + type + ") has the parent link 'world', which the URDF "
                            "does not define; only one fixed joint may attach the robot to the world. Make it the "
                            "one fixed joint to 'world', or define <link name=\"world\"/> (with urdf: base: fixed)");
      }
      auto* origin = j->FirstChildElement("origin");
      w.xyz = urdf_triple(origin, "xyz");
      const std::array<double, 3> rpy = urdf_triple(origin, "rpy");
      const double cr = std::cos(rpy[0] / 2), sr = std::sin(rpy[0] / 2), cp = std::cos(rpy[1] / 2),
                   sp = std::sin(rpy[1] / 2), cy = std::cos(rpy[2] / 2), sy = std::sin(rpy[2] / 2);
      w.quat = {cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                cr * cp * sy - sr * sp * cy};
      w.found = true;
      robot->DeleteChild(j);
    }
    j = next;
  }
  return w;
}

// URDF -> MJCF: the compiler keeps every body, the spec's actuators are
// motors on their joints, a free base gets a free joint, and a floor and a
// light are added when asked for.
MjModelPtr load_urdf(const Node& root, const ModelReference& ref, const std::string& text) {
  const Node urdf = require(root, "urdf");
  check_keys(urdf, {"actuators", "base", "floor"}, "'urdf'");
  const std::string base = get_string(urdf, "base", "fixed");
  if (base != "fixed" && base != "free") fail(urdf["base"], "'base' must be fixed or free");
  const bool floor = get_bool(urdf, "floor", base == "free");
  const std::string what = ref.parameter.empty() ? "URDF '" + ref.path + "'" : "the URDF of parameter " + ref.parameter;

  tinyxml2::XMLDocument doc;
  if (doc.Parse(text.c_str()) != tinyxml2::XML_SUCCESS) throw TaskSpecError("cannot parse " + what + ": " + doc.ErrorStr());
  tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) throw TaskSpecError(what + " has no <robot> element");
  const std::vector<UrdfActuator> actuators = urdf_actuators(urdf, urdf_joints(robot));
  const WorldJoint world_joint = take_world_joint(robot, what);

  // MuJoCo's URDF extension: keep static bodies and visual geoms; meshes
  // relative to the URDF's folder.
  tinyxml2::XMLElement* ext = robot->FirstChildElement("mujoco");
  if (ext == nullptr) ext = robot->InsertNewChildElement("mujoco");
  tinyxml2::XMLElement* compiler = ext->FirstChildElement("compiler");
  if (compiler == nullptr) compiler = ext->InsertNewChildElement("compiler");
  compiler->SetAttribute("fusestatic", "false");
  compiler->SetAttribute("discardvisual", "false");
  if (!ref.path.empty() && compiler->Attribute("meshdir") == nullptr) {
    compiler->SetAttribute("meshdir", fs::absolute(fs::path(ref.path)).parent_path().string().c_str());
  }
  std::lock_guard<std::recursive_mutex> lock(xml_mutex());  // the load and mj_saveLastXML of it
  TempFile urdf_file(".urdf");
  urdf_file.write(xml_text(doc));
  auto first = load_xml(urdf_file.path(), what);

  TempFile mjcf_file(".xml");
  char error[1000] = "";
  if (mj_saveLastXML(mjcf_file.path().c_str(), first.get(), error, sizeof(error)) == 0) {
    throw TaskSpecError("cannot convert " + what + " to MJCF: " + error);
  }
  tinyxml2::XMLDocument mjcf;
  if (mjcf.LoadFile(mjcf_file.path().c_str()) != tinyxml2::XML_SUCCESS) throw TaskSpecError("cannot read back the MJCF of " + what);
  tinyxml2::XMLElement* mujoco = mjcf.FirstChildElement("mujoco");
  tinyxml2::XMLElement* world = mujoco != nullptr ? mujoco->FirstChildElement("worldbody") : nullptr;
  if (world == nullptr) throw TaskSpecError("the MJCF of " + what + " has no worldbody");
  if (world_joint.found) {
    tinyxml2::XMLElement* body = world->FirstChildElement("body");
    if (body == nullptr) throw TaskSpecError(what + ": the link fixed to 'world' has no body");
    body->DeleteAttribute("euler");
    body->DeleteAttribute("axisangle");
    body->DeleteAttribute("xyaxes");
    body->DeleteAttribute("zaxis");
    body->SetAttribute("pos", (number(world_joint.xyz[0]) + " " + number(world_joint.xyz[1]) + " " +
                               number(world_joint.xyz[2])).c_str());
    body->SetAttribute("quat", (number(world_joint.quat[0]) + " " + number(world_joint.quat[1]) + " " +
                                number(world_joint.quat[2]) + " " + number(world_joint.quat[3])).c_str());
  }
  if (base == "free") {
    tinyxml2::XMLElement* body = world->FirstChildElement("body");
    if (body == nullptr) throw TaskSpecError(what + ": a free base needs a root link with children");
    tinyxml2::XMLElement* free = mjcf.NewElement("freejoint");
    free->SetAttribute("name", "base");
    body->InsertFirstChild(free);
  }
  if (floor) {
    tinyxml2::XMLElement* plane = mjcf.NewElement("geom");
    plane->SetAttribute("name", "floor");
    plane->SetAttribute("type", "plane");
    plane->SetAttribute("size", "0 0 0.1");
    plane->SetAttribute("rgba", "0.8 0.8 0.8 1");
    world->InsertFirstChild(plane);
  }
  tinyxml2::XMLElement* light = mjcf.NewElement("light");
  light->SetAttribute("directional", "true");
  light->SetAttribute("pos", "0 0 4");
  light->SetAttribute("dir", "0 0 -1");
  world->InsertFirstChild(light);
  tinyxml2::XMLElement* act = mujoco->FirstChildElement("actuator");
  if (act == nullptr) act = mujoco->InsertNewChildElement("actuator");
  for (const auto& a : actuators) {
    // A position servo is MuJoCo's position actuator written out: force =
    // kp ctrl - kp q - kv qdot, limited to the URDF's effort.
    tinyxml2::XMLElement* e = act->InsertNewChildElement(a.position ? "general" : "motor");
    e->SetAttribute("name", a.joint.c_str());
    e->SetAttribute("joint", a.joint.c_str());
    if (a.position) {
      e->SetAttribute("gainprm", number(a.kp).c_str());
      e->SetAttribute("biastype", "affine");
      e->SetAttribute("biasprm", ("0 " + number(-a.kp) + " " + number(-a.kv)).c_str());
      if (a.effort > 0) {
        e->SetAttribute("forcelimited", "true");
        e->SetAttribute("forcerange", (number(-a.effort) + " " + number(a.effort)).c_str());
      }
    } else {
      e->SetAttribute("gear", number(a.gear).c_str());
    }
    e->SetAttribute("ctrllimited", "true");
    e->SetAttribute("ctrlrange", (number(a.low) + " " + number(a.high)).c_str());
  }
  TempFile final_file(".xml");
  final_file.write(xml_text(mjcf));
  return load_xml(final_file.path(), what + " with the spec's actuators");
}

}  // namespace

std::recursive_mutex& xml_mutex() {
  static std::recursive_mutex m;
  return m;
}

ModelReference resolve_model(const Node& root, const std::string& spec_file, const std::string& override_path) {
  ModelReference ref;
  const std::string model = override_path.empty() ? get_string(root, "model") : override_path;
  if (override_path.empty() && model.rfind("param:", 0) == 0) {
    ref.parameter = model.substr(6);
    if (ref.parameter.empty()) fail(root["model"], "'model: param:' needs a parameter name");
    ref.urdf = true;
    return ref;
  }
  fs::path p(model);
  if (p.is_relative() && override_path.empty()) {
    const fs::path beside = fs::path(spec_file).parent_path() / p;
    const fs::path shipped = fs::path(model_directory()) / p;
    p = fs::exists(beside) || !fs::exists(shipped) ? beside : shipped;
  }
  ref.path = p.lexically_normal().string();
  if (!fs::exists(ref.path)) {
    if (!override_path.empty()) throw TaskSpecError("cannot load MuJoCo model '" + ref.path + "': no such file");
    fail(root["model"], "cannot load MuJoCo model '" + ref.path + "': no such file (a relative path is relative to the spec's "
                        "folder, then to the model directory " + model_directory() + ")");
  }
  const std::string ext = p.extension().string();
  ref.urdf = ext == ".urdf" || ext == ".URDF";
  return ref;
}

MjModelPtr load_model(const Node& root, const ModelReference& ref, const std::string& text) {
  if (!ref.parameter.empty() && text.empty()) {
    fail(root["model"], "the model is the ROS parameter " + ref.parameter +
                            ", which only the ROS nodes read; give a model file instead (opac_train --model FILE)");
  }
  if (ref.urdf) return load_urdf(root, ref, text.empty() ? read_text(ref.path) : text);
  if (root.has("urdf")) fail(root["urdf"], "'urdf' is for a URDF model; '" + ref.path + "' is MJCF");
  if (!text.empty()) {
    TempFile f(".xml");
    f.write(text);
    return load_xml(f.path(), "the MJCF model text");
  }
  return load_xml(ref.path, "MuJoCo model '" + ref.path + "'");
}

}  // namespace spec
}  // namespace opac
