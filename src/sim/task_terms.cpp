#include "task_terms.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "opac/util/settings.hpp"

namespace opac {
namespace terms {
namespace {

using spec::Node;

double clip(double x, double lo, double hi) { return std::min(hi, std::max(lo, x)); }

const char* type_word(mjtObj type) {
  switch (type) {
    case mjOBJ_JOINT: return "joint";
    case mjOBJ_BODY: return "body";
    case mjOBJ_SITE: return "site";
    case mjOBJ_SENSOR: return "sensor";
    case mjOBJ_GEOM: return "geom";
    case mjOBJ_ACTUATOR: return "actuator";
    default: return "object";
  }
}

// The id of a named object; an unknown name is an error that lists the
// names of that type.
}  // namespace

int lookup(const mjModel* m, mjtObj type, const std::string& name, const Node& at) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) {
    const std::string word = type_word(type);
    spec::fail(at, "unknown " + word + " '" + name + "' (the model's " + (word == "body" ? "bodie" : word) +
                       "s: " + spec::join(object_names(m, type)) + ")");
  }
  return id;
}

namespace {

int qpos_width(int type) { return type == mjJNT_FREE ? 7 : type == mjJNT_BALL ? 4 : 1; }
int qvel_width(int type) { return type == mjJNT_FREE ? 6 : type == mjJNT_BALL ? 3 : 1; }

int axis_index(const std::string& a, const Node& at) {
  if (a == "x") return 0;
  if (a == "y") return 1;
  if (a == "z") return 2;
  spec::fail(at, "axis must be x, y or z, got '" + a + "'");
}

// The world axis (0, 1, 2) that qpos coordinate k of joint j translates the
// robot's root along, or -1: the x, y, z of a free joint and slide joints
// along x, y or z of a body attached to the world.
int root_translation(const mjModel* m, int j, int k) {
  const int body = m->jnt_bodyid[j];
  if (m->body_parentid[body] != 0) return -1;
  if (m->jnt_type[j] == mjJNT_FREE) return k < 3 ? k : -1;
  if (m->jnt_type[j] != mjJNT_SLIDE) return -1;
  const mjtNum* a = m->jnt_axis + 3 * j;
  for (int i = 0; i < 3; ++i) {
    if (a[i] == 1.0 && a[(i + 1) % 3] == 0.0 && a[(i + 2) % 3] == 0.0) return i;
  }
  return -1;
}

std::vector<int> all_bodies(const mjModel* m) {
  std::vector<int> ids;
  for (int b = 0; b < m->nbody; ++b) ids.push_back(b);
  return ids;
}

std::vector<int> body_ids(const mjModel* m, const Node& map, const std::string& key) {
  const spec::NameList list = spec::get_names(map, key);
  if (list.all) return all_bodies(m);
  std::vector<int> ids;
  for (const auto& name : list.names) ids.push_back(lookup(m, mjOBJ_BODY, name, map[key]));
  return ids;
}

// Root axes named in `exclude_root` (x, y, z).
std::vector<bool> excluded_axes(const Node& map) {
  std::vector<bool> out(3, false);
  if (!map.has("exclude_root")) return out;
  const Node v = map["exclude_root"];
  if (!v.is_sequence()) spec::fail(v, "'exclude_root' must be a list of axes (x, y, z)");
  for (size_t i = 0; i < v.size(); ++i) out[axis_index(spec::as_string(v.at(i), "an axis"), v.at(i))] = true;
  return out;
}

// The qpos addresses of `joints`, leaving out excluded root translations.
std::vector<int> qpos_addresses(const mjModel* m, const std::vector<int>& joints, const std::vector<bool>& excluded) {
  std::vector<int> out;
  for (int j : joints) {
    for (int k = 0; k < qpos_width(m->jnt_type[j]); ++k) {
      const int axis = root_translation(m, j, k);
      if (axis >= 0 && excluded[axis]) continue;
      out.push_back(m->jnt_qposadr[j] + k);
    }
  }
  return out;
}

bool has_free_joint(const mjModel* m) {
  for (int j = 0; j < m->njnt; ++j)
    if (m->jnt_type[j] == mjJNT_FREE) return true;
  return false;
}

// ---- frames ----------------------------------------------------------------
enum class Frame { kWorld, kBase, kLocal };

Frame get_frame(const Node& map, bool local_allowed) {
  const std::string f = spec::get_string(map, "frame", "world");
  if (f == "world") return Frame::kWorld;
  if (f == "base") return Frame::kBase;
  if (f == "local" && local_allowed) return Frame::kLocal;
  spec::fail(map["frame"], "frame must be world, base" + std::string(local_allowed ? " or local" : "") + ", got '" + f + "'");
}

// p (a world vector) in the base body's frame; positions relative to its origin.
void to_base(const State& s, const mjtNum* world, bool is_position, double* out) {
  const mjtNum* R = s.d->xmat + 9 * s.base_body;
  mjtNum v[3] = {world[0], world[1], world[2]};
  if (is_position) {
    for (int i = 0; i < 3; ++i) v[i] -= s.d->xpos[3 * s.base_body + i];
  }
  mju_mulMatTVec(out, R, v, 3, 3);
}

// ---- points ----------------------------------------------------------------
// A point of the world: a body's or a site's origin, a target, a fixed point.
struct Point {
  enum Kind { kBody, kSite, kTarget, kFixed } kind = kFixed;
  int id = 0;
  std::array<double, 3> fixed{};
  void position(const State& s, double out[3]) const {
    const mjtNum* p = kind == kBody   ? s.d->xpos + 3 * id
                      : kind == kSite ? s.d->site_xpos + 3 * id
                      : kind == kTarget ? (*s.targets)[id].data()
                                        : fixed.data();
    for (int i = 0; i < 3; ++i) out[i] = p[i];
  }
};

int target_index(const std::vector<Target>& targets, const std::string& name, const Node& at) {
  for (size_t i = 0; i < targets.size(); ++i)
    if (targets[i].name == name) return static_cast<int>(i);
  std::vector<std::string> names;
  for (const auto& t : targets) names.push_back(t.name);
  spec::fail(at, "unknown target '" + name + "' (the spec's targets: " + spec::join(names) + ")");
}

Point compile_point(const Node& v, const mjModel* m, const std::vector<Target>& targets) {
  Point p;
  if (v.is_sequence()) {
    if (v.size() != 3) spec::fail(v, "a fixed point has 3 coordinates");
    for (int i = 0; i < 3; ++i) p.fixed[i] = spec::as_number(v.at(i), "a coordinate");
    return p;
  }
  spec::check_keys(v, {"body", "site", "target"}, "a point (body, site, target, or [x, y, z])");
  if (v.has("body")) {
    p.kind = Point::kBody;
    p.id = lookup(m, mjOBJ_BODY, spec::get_string(v, "body"), v["body"]);
  } else if (v.has("site")) {
    p.kind = Point::kSite;
    p.id = lookup(m, mjOBJ_SITE, spec::get_string(v, "site"), v["site"]);
  } else if (v.has("target")) {
    p.kind = Point::kTarget;
    p.id = target_index(targets, spec::get_string(v, "target"), v["target"]);
  } else {
    spec::fail(v, "a point is {body: ...}, {site: ...}, {target: ...} or [x, y, z]");
  }
  return p;
}

// ---- quantities -------------------------------------------------------------
class LambdaQuantity : public Quantity {
 public:
  explicit LambdaQuantity(std::function<double(const State&)> f) : f_(std::move(f)) {}
  double value(const State& s) const override { return f_(s); }

 private:
  std::function<double(const State&)> f_;
};

std::unique_ptr<Quantity> quantity(std::function<double(const State&)> f) {
  return std::make_unique<LambdaQuantity>(std::move(f));
}

const std::vector<std::string> kQuantityKeys = {"joint", "joint_velocity", "body_position", "site_position",
                                                 "center_of_mass", "distance", "upright", "tilt",
                                                 "body_velocity", "coordinate", "axis"};

int coordinate_index(const mjModel* m, int j, const Node& map) {
  const int width = qpos_width(m->jnt_type[j]);
  if (!map.has("coordinate")) return 0;
  const Node c = map["coordinate"];
  static const std::vector<std::string> names = {"x", "y", "z", "qw", "qx", "qy", "qz"};
  const std::string s = spec::as_string(c, "'coordinate'");
  int k = -1;
  if (m->jnt_type[j] == mjJNT_FREE) {
    k = static_cast<int>(std::find(names.begin(), names.end(), s) - names.begin());
  } else if (m->jnt_type[j] == mjJNT_BALL) {
    k = static_cast<int>(std::find(names.begin() + 3, names.end(), s) - names.begin()) - 3;
  }
  if (k < 0 || k >= width) {
    try {
      k = static_cast<int>(parse_setting_integer(s));
    } catch (const SettingParseError&) {
      k = -1;
    }
  }
  if (k < 0 || k >= width) spec::fail(c, "coordinate '" + s + "' does not exist for this joint (" + std::to_string(width) + " coordinates)");
  return k;
}

std::unique_ptr<Quantity> compile_quantity(const Node& v, const mjModel* m, const std::vector<Target>& targets) {
  spec::check_keys(v, kQuantityKeys, "a quantity");
  const int axis = v.has("axis") ? axis_index(spec::get_string(v, "axis"), v["axis"]) : 2;
  if (v.has("joint")) {
    const int j = lookup(m, mjOBJ_JOINT, spec::get_string(v, "joint"), v["joint"]);
    const int adr = m->jnt_qposadr[j] + coordinate_index(m, j, v);
    return quantity([adr](const State& s) { return s.d->qpos[adr]; });
  }
  if (v.has("joint_velocity")) {
    const int j = lookup(m, mjOBJ_JOINT, spec::get_string(v, "joint_velocity"), v["joint_velocity"]);
    const int adr = m->jnt_dofadr[j];
    return quantity([adr](const State& s) { return s.d->qvel[adr]; });
  }
  if (v.has("body_position")) {
    const int b = lookup(m, mjOBJ_BODY, spec::get_string(v, "body_position"), v["body_position"]);
    return quantity([b, axis](const State& s) { return s.d->xpos[3 * b + axis]; });
  }
  if (v.has("site_position")) {
    const int id = lookup(m, mjOBJ_SITE, spec::get_string(v, "site_position"), v["site_position"]);
    return quantity([id, axis](const State& s) { return s.d->site_xpos[3 * id + axis]; });
  }
  if (v.has("center_of_mass")) {
    const int a = axis_index(spec::get_string(v, "center_of_mass"), v["center_of_mass"]);
    // The mass-weighted mean of the bodies' centres of mass (xipos).
    return quantity([a](const State& s) {
      double mass = 0, x = 0;
      for (int b = 0; b < s.m->nbody; ++b) {
        mass += s.m->body_mass[b];
        x += s.m->body_mass[b] * s.d->xipos[3 * b + a];
      }
      return x / mass;
    });
  }
  if (v.has("distance")) {
    const Node pair = v["distance"];
    if (!pair.is_sequence() || pair.size() != 2) spec::fail(pair, "'distance' takes two points: [from, to]");
    const Point a = compile_point(pair.at(0), m, targets), b = compile_point(pair.at(1), m, targets);
    return quantity([a, b](const State& s) {
      double p[3], q[3];
      a.position(s, p);
      b.position(s, q);
      return std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
    });
  }
  if (v.has("upright") || v.has("tilt")) {
    const bool tilt = v.has("tilt");
    const std::string key = tilt ? "tilt" : "upright";
    const int b = lookup(m, mjOBJ_BODY, spec::get_string(v, key), v[key]);
    // The world z component of the body's `axis` (its z by default).
    return quantity([b, axis, tilt](const State& s) {
      const double c = s.d->xmat[9 * b + 6 + axis];
      return tilt ? std::acos(clip(c, -1.0, 1.0)) : c;
    });
  }
  if (v.has("body_velocity")) {
    const int b = lookup(m, mjOBJ_BODY, spec::get_string(v, "body_velocity"), v["body_velocity"]);
    return quantity([b, axis](const State& s) {
      mjtNum vel[6];
      mj_objectVelocity(s.m, s.d, mjOBJ_BODY, b, vel, 0);
      return vel[3 + axis];
    });
  }
  spec::fail(v, "a quantity names one of: joint, joint_velocity, body_position, site_position, center_of_mass, "
                "distance, upright, tilt, body_velocity");
}

// ---- observation terms --------------------------------------------------------
class Observation : public ObservationTerm {
 public:
  Observation(int n, std::function<void(const State&, double*)> f) : n_(n), f_(std::move(f)) {}
  int size() const override { return n_; }
  void write(const State& s, double* out) const override { f_(s, out); }

 private:
  int n_;
  std::function<void(const State&, double*)> f_;
};

double optional_clip(const Node& map) {
  if (!map.has("clip")) return 0;
  const double c = spec::get_number(map, "clip");
  if (!(c > 0)) spec::fail(map["clip"], "'clip' must be positive");
  return c;
}

std::unique_ptr<ObservationTerm> observation_term(const std::string& kind, const Node& t, const mjModel* m,
                                                  const std::vector<Target>& targets) {
  std::unique_ptr<ObservationTerm> out;
  auto keys = [&](std::vector<std::string> k) {
    k.insert(k.end(), {"term", "name", "noise"});
    spec::check_keys(t, k, "observation term " + kind);
  };
  if (kind == "joint_positions") {
    keys({"joints", "exclude_root", "clip"});
    const std::vector<int> joints = object_ids(m, mjOBJ_JOINT, t, "joints");
    const std::vector<int> adr = qpos_addresses(m, joints, excluded_axes(t));
    const double c = optional_clip(t);
    out = std::make_unique<Observation>(static_cast<int>(adr.size()), [adr, c](const State& s, double* o) {
      for (size_t i = 0; i < adr.size(); ++i) o[i] = c > 0 ? clip(s.d->qpos[adr[i]], -c, c) : s.d->qpos[adr[i]];
    });
    out->source = Source::kJointState;
    out->qpos_addresses = adr;
    for (int j : joints) {
      if (m->jnt_type[j] == mjJNT_FREE) out->source = Source::kKinematics;
      if (m->jnt_type[j] == mjJNT_BALL) out->source = Source::kSimulationOnly;
    }
  } else if (kind == "joint_velocities") {
    keys({"joints", "clip"});
    const std::vector<int> joints = object_ids(m, mjOBJ_JOINT, t, "joints");
    const std::vector<int> adr = qvel_addresses(m, joints);
    const double c = optional_clip(t);
    out = std::make_unique<Observation>(static_cast<int>(adr.size()), [adr, c](const State& s, double* o) {
      for (size_t i = 0; i < adr.size(); ++i) o[i] = c > 0 ? clip(s.d->qvel[adr[i]], -c, c) : s.d->qvel[adr[i]];
    });
    out->source = Source::kJointState;
    for (int j : joints) {
      if (m->jnt_type[j] == mjJNT_FREE) out->uses_free_joint_velocity = true;
      if (m->jnt_type[j] == mjJNT_BALL) out->source = Source::kSimulationOnly;
    }
  } else if (kind == "body_position" || kind == "site_position") {
    keys({kind == "body_position" ? "body" : "site", "frame"});
    const bool site = kind == "site_position";
    const int id = site ? lookup(m, mjOBJ_SITE, spec::get_string(t, "site"), t["site"])
                        : lookup(m, mjOBJ_BODY, spec::get_string(t, "body"), t["body"]);
    const Frame frame = get_frame(t, false);
    out = std::make_unique<Observation>(3, [id, site, frame](const State& s, double* o) {
      const mjtNum* p = site ? s.d->site_xpos + 3 * id : s.d->xpos + 3 * id;
      if (frame == Frame::kBase) {
        to_base(s, p, true, o);
      } else {
        for (int i = 0; i < 3; ++i) o[i] = p[i];
      }
    });
    out->source = Source::kKinematics;
  } else if (kind == "body_orientation") {
    keys({"body", "frame"});
    const int b = lookup(m, mjOBJ_BODY, spec::get_string(t, "body"), t["body"]);
    const Frame frame = get_frame(t, false);
    out = std::make_unique<Observation>(4, [b, frame](const State& s, double* o) {
      mjtNum q[4];
      mju_copy4(q, s.d->xquat + 4 * b);
      if (frame == Frame::kBase) {
        mjtNum inv[4];
        mju_negQuat(inv, s.d->xquat + 4 * s.base_body);
        mju_mulQuat(q, inv, s.d->xquat + 4 * b);
      }
      for (int i = 0; i < 4; ++i) o[i] = q[i];
    });
    out->source = Source::kKinematics;
  } else if (kind == "body_linear_velocity" || kind == "body_angular_velocity") {
    keys({"body", "frame"});
    const int b = lookup(m, mjOBJ_BODY, spec::get_string(t, "body"), t["body"]);
    const Frame frame = get_frame(t, true);
    const int offset = kind == "body_linear_velocity" ? 3 : 0;
    out = std::make_unique<Observation>(3, [b, frame, offset](const State& s, double* o) {
      mjtNum vel[6];
      mj_objectVelocity(s.m, s.d, mjOBJ_BODY, b, vel, frame == Frame::kLocal ? 1 : 0);
      if (frame == Frame::kBase) {
        to_base(s, vel + offset, false, o);
      } else {
        for (int i = 0; i < 3; ++i) o[i] = vel[offset + i];
      }
    });
    out->source = Source::kKinematics;
    out->uses_free_joint_velocity = has_free_joint(m);
  } else if (kind == "sensor") {
    keys({"names"});
    const spec::NameList list = spec::get_names(t, "names");
    std::vector<int> adr;
    std::vector<int> ids;
    if (list.all) {
      for (int i = 0; i < m->nsensor; ++i) ids.push_back(i);
    } else {
      for (const auto& name : list.names) ids.push_back(lookup(m, mjOBJ_SENSOR, name, t["names"]));
    }
    for (int id : ids)
      for (int k = 0; k < m->sensor_dim[id]; ++k) adr.push_back(m->sensor_adr[id] + k);
    out = std::make_unique<Observation>(static_cast<int>(adr.size()), [adr](const State& s, double* o) {
      for (size_t i = 0; i < adr.size(); ++i) o[i] = s.d->sensordata[adr[i]];
    });
  } else if (kind == "contact_forces") {
    keys({"bodies", "clip"});
    const std::vector<int> bodies = body_ids(m, t, "bodies");
    const double c = optional_clip(t);
    out = std::make_unique<Observation>(6 * static_cast<int>(bodies.size()), [bodies, c](const State& s, double* o) {
      size_t k = 0;
      for (int b : bodies)
        for (int i = 0; i < 6; ++i) {
          const double f = s.d->cfrc_ext[6 * b + i];
          o[k++] = c > 0 ? clip(f, -c, c) : f;
        }
    });
  } else if (kind == "com_inertia" || kind == "com_velocity") {
    keys({"bodies"});
    const std::vector<int> bodies = t.has("bodies") ? body_ids(m, t, "bodies") : all_bodies(m);
    const bool inertia = kind == "com_inertia";
    const int width = inertia ? 10 : 6;
    out = std::make_unique<Observation>(width * static_cast<int>(bodies.size()), [bodies, inertia, width](const State& s, double* o) {
      const mjtNum* v = inertia ? s.d->cinert : s.d->cvel;
      size_t k = 0;
      for (int b : bodies)
        for (int i = 0; i < width; ++i) o[k++] = v[width * b + i];
    });
    out->source = Source::kKinematics;
    out->uses_free_joint_velocity = !inertia && has_free_joint(m);
  } else if (kind == "actuator_forces") {
    keys({});
    const int nv = m->nv;
    out = std::make_unique<Observation>(nv, [nv](const State& s, double* o) {
      for (int i = 0; i < nv; ++i) o[i] = s.d->qfrc_actuator[i];
    });
  } else if (kind == "previous_action") {
    keys({});
    out = std::make_unique<Observation>(m->nu, [](const State& s, double* o) {
      const auto& a = *s.previous_action;
      for (size_t i = 0; i < a.size(); ++i) o[i] = a[i];
    });
    out->source = Source::kPreviousAction;
  } else if (kind == "target_position") {
    keys({"target", "frame"});
    const int id = target_index(targets, spec::get_string(t, "target"), t["target"]);
    const Frame frame = get_frame(t, false);
    out = std::make_unique<Observation>(3, [id, frame](const State& s, double* o) {
      const auto& p = (*s.targets)[id];
      if (frame == Frame::kBase) {
        to_base(s, p.data(), true, o);
      } else {
        for (int i = 0; i < 3; ++i) o[i] = p[i];
      }
    });
    out->source = Source::kTarget;
  } else {
    spec::fail(t["term"], "unknown observation term '" + kind +
                              "' (terms: joint_positions, joint_velocities, body_position, site_position, "
                              "body_orientation, body_linear_velocity, body_angular_velocity, sensor, contact_forces, "
                              "com_inertia, com_velocity, actuator_forces, previous_action, target_position, history)");
  }
  out->kind = kind;
  out->name = t.has("name") ? spec::get_string(t, "name") : kind;
  out->line = t.line();
  if (t.has("noise")) out->noise = read_noise(t["noise"], "observation noise", out->noise_scale);
  return out;
}

// A term whose values an ObservationHistory writes.
class HistoryObservation : public ObservationTerm {
 public:
  explicit HistoryObservation(int n) : n_(n) { history = true; }
  int size() const override { return n_; }
  void write(const State&, double*) const override {}

 private:
  int n_;
};

// {term: history, of: [names of terms above, or action], length: k}.
std::unique_ptr<ObservationTerm> history_term(const Node& t, const mjModel* m, const CompiledTerms& c,
                                              HistoryTermLayout& layout) {
  spec::check_keys(t, {"term", "name", "of", "length"}, "observation term history");
  const Node of = require(t, "of");
  if (!of.is_sequence() || of.size() == 0) spec::fail(of, "'of' lists the observation terms above it (by name) and/or action");
  const Node length = require(t, "length");
  layout.length = spec::get_int(t, "length", 1);
  if (layout.length < 1 || layout.length > 1000) spec::fail(length, "'length' must be 1 to 1000 frames");
  layout.act_dim = m->nu;
  auto out_source = Source::kJointState;
  bool free_velocity = false;
  for (size_t i = 0; i < of.size(); ++i) {
    const std::string name = spec::as_string(of.at(i), "an item of 'of'");
    if (name == "action") {
      if (layout.action) spec::fail(of.at(i), "'action' is named twice");
      layout.action = true;
      continue;
    }
    int found = -1;
    std::vector<std::string> names;
    for (size_t k = 0; k < c.observation.size(); ++k) {
      if (c.observation[k]->history) continue;
      names.push_back(c.observation[k]->name);
      if (c.observation[k]->name != name) continue;
      if (found >= 0) spec::fail(of.at(i), "two observation terms above are called '" + name + "': give them a name:");
      found = static_cast<int>(k);
    }
    if (found < 0) {
      spec::fail(of.at(i), "no observation term above is called '" + name + "' (the terms above: " + spec::join(names) +
                               "; or action)");
    }
    const ObservationTerm& source = *c.observation[static_cast<size_t>(found)];
    layout.sources.push_back({c.obs_offset[static_cast<size_t>(found)], source.size()});
    if (source.source == Source::kSimulationOnly) out_source = Source::kSimulationOnly;
    free_velocity = free_velocity || source.uses_free_joint_velocity;
  }
  layout.offset = c.obs_dim;
  auto out = std::make_unique<HistoryObservation>(layout.size());
  out->kind = "history";
  out->name = t.has("name") ? spec::get_string(t, "name") : "history";
  out->line = t.line();
  out->source = out_source == Source::kSimulationOnly ? out_source : Source::kKinematics;
  out->uses_free_joint_velocity = free_velocity;
  return out;
}

// ---- reward terms --------------------------------------------------------------
class Reward : public RewardTerm {
 public:
  explicit Reward(std::function<double(const State&)> f) : f_(std::move(f)) {}
  double contribution(const State& s) const override { return f_(s); }

 private:
  std::function<double(const State&)> f_;
};

// Pays weight x the change of a quantity over the step / dt.
class VelocityReward : public RewardTerm {
 public:
  VelocityReward(std::unique_ptr<Quantity> q, double weight) : q_(std::move(q)), weight_(weight) {}
  void before_step(const State& s) override { before_ = q_->value(s); }
  double contribution(const State& s) const override { return weight_ * (q_->value(s) - before_) / s.dt; }

 private:
  std::unique_ptr<Quantity> q_;
  double weight_;
  double before_ = 0;
};

// dm_control's tolerance: 1 inside [lo, hi], falling with the distance
// outside it in units of `margin` to value_at_margin at one margin.
std::function<double(double)> sigmoid(const std::string& kind, double v, const Node& at) {
  if (!(v > 0 && v < 1)) spec::fail(at, "value_at_margin must be in (0, 1)");
  if (kind == "gaussian") {
    const double scale = std::sqrt(-2 * std::log(v));
    return [scale](double x) { return std::exp(-0.5 * (x * scale) * (x * scale)); };
  }
  if (kind == "linear") {
    const double scale = 1 - v;
    return [scale](double x) { return std::abs(x * scale) < 1 ? 1 - x * scale : 0.0; };
  }
  if (kind == "quadratic") {
    const double scale = std::sqrt(1 - v);
    return [scale](double x) { return std::abs(x * scale) < 1 ? 1 - (x * scale) * (x * scale) : 0.0; };
  }
  if (kind == "long_tail") {
    const double scale = std::sqrt(1 / v - 1);
    return [scale](double x) { return 1 / ((x * scale) * (x * scale) + 1); };
  }
  if (kind == "reciprocal") {
    const double scale = 1 / v - 1;
    return [scale](double x) { return 1 / (std::abs(x) * scale + 1); };
  }
  if (kind == "hyperbolic") {
    const double scale = std::acosh(1 / v);
    return [scale](double x) { return 1 / std::cosh(x * scale); };
  }
  if (kind == "tanh_squared") {
    const double scale = std::atanh(std::sqrt(1 - v));
    return [scale](double x) { return 1 - std::tanh(x * scale) * std::tanh(x * scale); };
  }
  spec::fail(at, "unknown sigmoid '" + kind +
                     "' (gaussian, linear, quadratic, long_tail, reciprocal, hyperbolic, tanh_squared)");
}

std::unique_ptr<RewardTerm> reward_term(const std::string& kind, const Node& t, const mjModel* m,
                                        const std::vector<Target>& targets) {
  static const std::map<std::string, std::vector<std::string>> keys_of = {
      {"velocity", {"of"}},
      {"alive", {}},
      {"control_cost", {}},
      {"contact_cost", {"bodies", "clip", "limit"}},
      {"value", {"of"}},
      {"distance", {"from", "to"}},
      {"upright", {"body"}},
      {"tolerance", {"of", "bounds", "margin", "sigmoid", "value_at_margin"}}};
  const auto known = keys_of.find(kind);
  if (known == keys_of.end()) {
    spec::fail(t["term"], "unknown reward term '" + kind +
                              "' (terms: velocity, alive, control_cost, contact_cost, value, distance, upright, tolerance)");
  }
  std::vector<std::string> allowed = known->second;
  allowed.push_back("term");
  allowed.push_back("weight");
  spec::check_keys(t, allowed, "reward term " + kind);
  const double w = spec::get_number(t, "weight");
  std::unique_ptr<RewardTerm> out;
  if (kind == "velocity") {
    out = std::make_unique<VelocityReward>(compile_quantity(require(t, "of"), m, targets), w);
  } else if (kind == "alive") {
    out = std::make_unique<Reward>([w](const State&) { return w * 1.0; });
  } else if (kind == "control_cost") {
    out = std::make_unique<Reward>([w](const State& s) {
      double c = 0;
      for (int i = 0; i < s.m->nu; ++i) c += s.d->ctrl[i] * s.d->ctrl[i];
      return w * c;
    });
  } else if (kind == "contact_cost") {
    const std::vector<int> bodies = body_ids(m, t, "bodies");
    const double c = optional_clip(t);
    const double limit = t.has("limit") ? spec::get_number(t, "limit") : HUGE_VAL;
    if (!(limit > 0)) spec::fail(t["limit"], "'limit' must be positive");
    out = std::make_unique<Reward>([w, bodies, c, limit](const State& s) {
      double sum = 0;
      for (int b : bodies)
        for (int i = 0; i < 6; ++i) {
          const double f = c > 0 ? clip(s.d->cfrc_ext[6 * b + i], -c, c) : s.d->cfrc_ext[6 * b + i];
          sum += f * f;
        }
      const double r = w * sum;
      return r < 0 ? -std::min(-r, limit) : std::min(r, limit);
    });
  } else if (kind == "value") {
    std::shared_ptr<Quantity> q = compile_quantity(require(t, "of"), m, targets);
    out = std::make_unique<Reward>([w, q](const State& s) { return w * q->value(s); });
  } else if (kind == "distance") {
    YAML::Node pair(YAML::NodeType::Sequence);
    pair.push_back(t.yaml["from"]);
    pair.push_back(t.yaml["to"]);
    require(t, "from");
    require(t, "to");
    YAML::Node q;
    q["distance"] = pair;
    std::shared_ptr<Quantity> d = compile_quantity(Node{q, t.file}, m, targets);
    out = std::make_unique<Reward>([w, d](const State& s) { return w * d->value(s); });
  } else if (kind == "upright") {
    YAML::Node q;
    q["upright"] = t.yaml["body"];
    require(t, "body");
    std::shared_ptr<Quantity> u = compile_quantity(Node{q, t.file}, m, targets);
    out = std::make_unique<Reward>([w, u](const State& s) { return w * u->value(s); });
  } else if (kind == "tolerance") {
    std::shared_ptr<Quantity> q = compile_quantity(require(t, "of"), m, targets);
    const std::vector<double> b = spec::get_numbers(t, "bounds", 2);
    if (!(b[0] <= b[1])) spec::fail(t["bounds"], "bounds must be [low, high] with low <= high");
    const double margin = spec::get_number(t, "margin", 0.0);
    if (margin < 0) spec::fail(t["margin"], "'margin' must not be negative");
    const auto f = sigmoid(spec::get_string(t, "sigmoid", "gaussian"), spec::get_number(t, "value_at_margin", 0.1),
                           t.has("sigmoid") ? t["sigmoid"] : t);
    const double lo = b[0], hi = b[1];
    out = std::make_unique<Reward>([w, q, lo, hi, margin, f](const State& s) {
      const double x = q->value(s);
      if (x >= lo && x <= hi) return w * 1.0;
      if (margin == 0) return 0.0;
      return w * f((x < lo ? lo - x : x - hi) / margin);
    });
  }
  out->kind = kind;
  return out;
}

// ---- termination terms ------------------------------------------------------------
class Termination : public TerminationTerm {
 public:
  explicit Termination(std::function<bool(const State&)> f) : f_(std::move(f)) {}
  bool terminal(const State& s) const override { return f_(s); }

 private:
  std::function<bool(const State&)> f_;
};

bool finite(const mjtNum* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

std::unique_ptr<TerminationTerm> termination_term(const std::string& kind, const Node& t, const mjModel* m,
                                                  const std::vector<Target>& targets) {
  auto keys = [&](std::vector<std::string> k) {
    k.push_back("term");
    spec::check_keys(t, k, "termination term " + kind);
  };
  std::unique_ptr<TerminationTerm> out;
  if (kind == "range") {
    keys({"of", "inside", "bounds"});
    std::shared_ptr<Quantity> q = compile_quantity(require(t, "of"), m, targets);
    const Node in = require(t, "inside");
    if (!in.is_sequence() || in.size() != 2) spec::fail(in, "'inside' must be [low, high] (null for no bound)");
    const bool has_lo = !in.at(0).yaml.IsNull(), has_hi = !in.at(1).yaml.IsNull();
    const double lo = has_lo ? spec::as_number(in.at(0), "low") : 0, hi = has_hi ? spec::as_number(in.at(1), "high") : 0;
    // Nothing would be inside: every episode would end at its first step.
    if (has_lo && has_hi && !(lo < hi)) spec::fail(in, "'inside' must be [low, high] with low < high");
    if (!has_lo && !has_hi) spec::fail(in, "'inside' needs a low or a high bound");
    const std::string bounds = spec::get_string(t, "bounds", "open");
    if (bounds != "open" && bounds != "closed") spec::fail(t["bounds"], "bounds must be open or closed");
    const bool open = bounds == "open";
    // Terminal unless inside; NaN is never inside.
    out = std::make_unique<Termination>([q, has_lo, has_hi, lo, hi, open](const State& s) {
      const double x = q->value(s);
      const bool above = !has_lo || (open ? x > lo : x >= lo);
      const bool below = !has_hi || (open ? x < hi : x <= hi);
      return !(above && below && x == x);
    });
  } else if (kind == "non_finite_state") {
    keys({});
    out = std::make_unique<Termination>([](const State& s) {
      return !(finite(s.d->qpos, s.m->nq) && finite(s.d->qvel, s.m->nv));
    });
  } else if (kind == "state_bound") {
    keys({"limit", "exclude_root"});
    const double limit = spec::get_number(t, "limit");
    if (!(limit > 0)) spec::fail(t["limit"], "'limit' must be positive");
    std::vector<int> all;
    for (int j = 0; j < m->njnt; ++j) all.push_back(j);
    const std::vector<int> adr = qpos_addresses(m, all, excluded_axes(t));
    out = std::make_unique<Termination>([adr, limit](const State& s) {
      for (int i : adr)
        if (std::abs(s.d->qpos[i]) >= limit) return true;
      for (int i = 0; i < s.m->nv; ++i)
        if (std::abs(s.d->qvel[i]) >= limit) return true;
      return false;
    });
  } else {
    spec::fail(t["term"], "unknown termination term '" + kind + "' (terms: range, non_finite_state, state_bound)");
  }
  out->kind = kind;
  return out;
}

NoiseKind noise(const Node& group, const std::string& key, double& scale) {
  if (!group.has(key)) return NoiseKind::kNone;
  return read_noise(group[key], "reset noise " + key, scale);
}

// The terms of one list: each an item with `term:`.
template <typename Make>
void each_term(const Node& root, const std::string& list, Make make) {
  if (!root.has(list)) return;
  const Node items = root[list];
  if (!items.is_sequence()) spec::fail(items, "'" + list + "' must be a list of terms");
  for (size_t i = 0; i < items.size(); ++i) {
    const Node t = items.at(i);
    if (!t.is_map()) spec::fail(t, "each item of '" + list + "' is a map with 'term:'");
    make(spec::get_string(t, "term"), t);
  }
}

}  // namespace

NoiseKind read_noise(const Node& n, const std::string& what, double& scale) {
  spec::check_keys(n, {"uniform", "normal"}, what);
  if (n.has("uniform") == n.has("normal")) spec::fail(n, what + " is {uniform: scale} or {normal: scale}");
  const bool uniform = n.has("uniform");
  scale = spec::get_number(n, uniform ? "uniform" : "normal");
  if (!(scale >= 0)) spec::fail(n, "a noise scale must not be negative");
  return uniform ? NoiseKind::kUniform : NoiseKind::kNormal;
}

std::vector<int> qvel_addresses(const mjModel* m, const std::vector<int>& joints) {
  std::vector<int> out;
  for (int j : joints)
    for (int k = 0; k < qvel_width(m->jnt_type[j]); ++k) out.push_back(m->jnt_dofadr[j] + k);
  return out;
}

bool is_position_servo(const mjModel* m, int i) {
  return m->actuator_gaintype[i] == mjGAIN_FIXED && m->actuator_biastype[i] == mjBIAS_AFFINE &&
         m->actuator_gainprm[mjNGAIN * i] > 0 && m->actuator_biasprm[mjNBIAS * i] == 0 &&
         m->actuator_biasprm[mjNBIAS * i + 1] == -m->actuator_gainprm[mjNGAIN * i];
}

// How many objects of a type the model has (the types specs name).
int object_count(const mjModel* m, mjtObj type) {
  switch (type) {
    case mjOBJ_JOINT: return m->njnt;
    case mjOBJ_BODY: return m->nbody;
    case mjOBJ_SITE: return m->nsite;
    case mjOBJ_SENSOR: return m->nsensor;
    case mjOBJ_ACTUATOR: return m->nu;
    case mjOBJ_GEOM: return m->ngeom;
    default: return 0;
  }
}

std::vector<int> object_ids(const mjModel* m, mjtObj type, const Node& map, const std::string& key) {
  const spec::NameList list = spec::get_names(map, key);
  std::vector<int> ids;
  if (list.all) {
    for (int i = type == mjOBJ_BODY ? 1 : 0; i < object_count(m, type); ++i) ids.push_back(i);
    return ids;
  }
  for (const auto& name : list.names) ids.push_back(lookup(m, type, name, map[key]));
  return ids;
}

std::vector<std::string> object_names(const mjModel* m, mjtObj type) {
  const int n = object_count(m, type);
  std::vector<std::string> names;
  for (int i = 0; i < n; ++i) {
    const char* s = mj_id2name(m, type, i);
    if (s != nullptr && *s != '\0') names.push_back(s);
  }
  return names;
}

void ResetNoise::apply(mjData* d, Random& rng) const {
  for (int i : qpos) {
    if (position == NoiseKind::kUniform) d->qpos[i] += rng.uniform(-position_scale, position_scale);
    if (position == NoiseKind::kNormal) d->qpos[i] += position_scale * rng.normal();
  }
  for (int i : qvel) {
    if (velocity == NoiseKind::kUniform) d->qvel[i] += rng.uniform(-velocity_scale, velocity_scale);
    if (velocity == NoiseKind::kNormal) d->qvel[i] += velocity_scale * rng.normal();
  }
}

CompiledTerms compile_terms(const Node& root, const mjModel* m) {
  CompiledTerms c;
  c.base_body = m->nbody > 1 ? 1 : 0;
  if (root.has("base")) c.base_body = lookup(m, mjOBJ_BODY, spec::get_string(root, "base"), root["base"]);

  if (root.has("targets")) {
    const Node list = root["targets"];
    if (!list.is_sequence()) spec::fail(list, "'targets' must be a list");
    for (size_t i = 0; i < list.size(); ++i) {
      const Node t = list.at(i);
      spec::check_keys(t, {"name", "low", "high"}, "a target");
      Target target;
      target.name = spec::get_string(t, "name");
      const auto lo = spec::get_numbers(t, "low", 3), hi = spec::get_numbers(t, "high", 3);
      for (int k = 0; k < 3; ++k) {
        if (!(lo[k] <= hi[k])) spec::fail(t, "a target's low must not exceed its high");
        target.low[k] = lo[k];
        target.high[k] = hi[k];
      }
      c.targets.push_back(target);
    }
  }

  if (root.has("reset_noise")) {
    const Node list = root["reset_noise"];
    if (!list.is_sequence()) spec::fail(list, "'reset_noise' must be a list of joint groups");
    for (size_t i = 0; i < list.size(); ++i) {
      const Node g = list.at(i);
      spec::check_keys(g, {"joints", "position", "velocity"}, "a reset noise group");
      ResetNoise r;
      const std::vector<int> joints = object_ids(m, mjOBJ_JOINT, g, "joints");
      r.qpos = qpos_addresses(m, joints, std::vector<bool>(3, false));
      r.qvel = qvel_addresses(m, joints);
      r.position = noise(g, "position", r.position_scale);
      r.velocity = noise(g, "velocity", r.velocity_scale);
      c.reset_noise.push_back(r);
    }
  }

  each_term(root, "observation", [&](const std::string& kind, const Node& t) {
    if (kind == "history") {
      HistoryTermLayout layout;
      c.observation.push_back(history_term(t, m, c, layout));
      c.history.push_back(layout);
    } else {
      c.observation.push_back(observation_term(kind, t, m, c.targets));
    }
    c.obs_offset.push_back(c.obs_dim);
    c.obs_dim += c.observation.back()->size();
  });
  if (c.observation.empty()) spec::fail(root, "the spec has no observation terms");
  each_term(root, "reward", [&](const std::string& kind, const Node& t) {
    c.reward.push_back(reward_term(kind, t, m, c.targets));
  });
  if (c.reward.empty()) spec::fail(root, "the spec has no reward terms");
  each_term(root, "termination", [&](const std::string& kind, const Node& t) {
    c.termination.push_back(termination_term(kind, t, m, c.targets));
  });
  return c;
}

}  // namespace terms
}  // namespace opac
