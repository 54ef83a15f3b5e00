#include "randomization.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <map>
#include <string>

#include "opac/util/settings.hpp"

namespace opac {
namespace terms {
namespace {

using spec::Node;

// [low, high], low <= high (get_numbers refuses non-finite numbers); a
// scale's low is not negative.
Range read_range(const Node& t, const std::string& key, bool scale) {
  const std::vector<double> v = spec::get_numbers(t, key, 2);
  if (v[0] > v[1]) spec::fail(t[key], "'" + key + "' is [low, high]: low must not exceed high");
  if (scale && v[0] < 0) spec::fail(t[key], "a scale must not be negative");
  return Range{v[0], v[1]};
}

// `interval: s` (seconds, > 0), or none (0).
double read_interval(const Node& t) {
  if (!t.has("interval")) return 0;
  const double s = spec::get_number(t, "interval");
  if (!(s > 0)) spec::fail(t["interval"], "'interval' must be a positive number of seconds");
  return s;
}

const std::map<std::string, ModelTerm::Kind> kModelTerms = {
    {"body_mass", ModelTerm::kBodyMass},         {"body_com", ModelTerm::kBodyCom},
    {"friction", ModelTerm::kFriction},          {"joint_damping", ModelTerm::kJointDamping},
    {"joint_armature", ModelTerm::kJointArmature}, {"joint_frictionloss", ModelTerm::kJointFrictionLoss},
    {"actuator_gain", ModelTerm::kActuatorGain}, {"actuator_kp", ModelTerm::kActuatorKp},
    {"actuator_kv", ModelTerm::kActuatorKv}};

const char* kTermList =
    "body_mass, body_com, friction, joint_damping, joint_armature, joint_frictionloss, actuator_gain, actuator_kp, "
    "actuator_kv, joint_offset, push, action_latency";

ModelTerm model_term(ModelTerm::Kind kind, const std::string& name, const Node& t, const mjModel* m) {
  ModelTerm term;
  term.kind = kind;
  term.interval = read_interval(t);
  term.shared = spec::get_bool(t, "shared", false);
  switch (kind) {
    case ModelTerm::kBodyMass:
      spec::check_keys(t, {"term", "bodies", "scale", "interval", "shared"}, "randomize term " + name);
      term.ids = object_ids(m, mjOBJ_BODY, t, "bodies");
      term.range = read_range(t, "scale", true);
      break;
    case ModelTerm::kBodyCom:
      spec::check_keys(t, {"term", "bodies", "offset", "interval", "shared"}, "randomize term " + name);
      term.ids = object_ids(m, mjOBJ_BODY, t, "bodies");
      term.range = read_range(t, "offset", false);
      break;
    case ModelTerm::kFriction: {
      spec::check_keys(t, {"term", "geoms", "scale", "components", "interval", "shared"}, "randomize term " + name);
      term.ids = object_ids(m, mjOBJ_GEOM, t, "geoms");
      term.range = read_range(t, "scale", true);
      if (t.has("components")) {
        const Node c = t["components"];
        if (!c.is_sequence() || c.size() == 0) spec::fail(c, "'components' lists sliding, torsional and/or rolling");
        term.components = {false, false, false};
        for (size_t i = 0; i < c.size(); ++i) {
          const std::string s = spec::as_string(c.at(i), "a friction component");
          const int k = s == "sliding" ? 0 : s == "torsional" ? 1 : s == "rolling" ? 2 : -1;
          if (k < 0) spec::fail(c.at(i), "a friction component is sliding, torsional or rolling, got '" + s + "'");
          term.components[static_cast<size_t>(k)] = true;
        }
      }
      break;
    }
    case ModelTerm::kJointDamping:
    case ModelTerm::kJointArmature:
    case ModelTerm::kJointFrictionLoss:
      spec::check_keys(t, {"term", "joints", "scale", "interval", "shared"}, "randomize term " + name);
      term.ids = qvel_addresses(m, object_ids(m, mjOBJ_JOINT, t, "joints"));
      term.range = read_range(t, "scale", true);
      break;
    case ModelTerm::kActuatorGain:
    case ModelTerm::kActuatorKp:
    case ModelTerm::kActuatorKv: {
      spec::check_keys(t, {"term", "actuators", "scale", "interval", "shared"}, "randomize term " + name);
      term.ids = object_ids(m, mjOBJ_ACTUATOR, t, "actuators");
      term.range = read_range(t, "scale", true);
      if (kind != ModelTerm::kActuatorGain) {
        for (int i : term.ids) {
          if (!is_position_servo(m, i)) {
            const char* a = mj_id2name(m, mjOBJ_ACTUATOR, i);
            spec::fail(t, name + " scales a position actuator's gains; actuator " +
                              std::string(a != nullptr && *a != '\0' ? a : std::to_string(i)) + " is not one");
          }
        }
      }
      break;
    }
  }
  if (term.ids.empty()) spec::fail(t, "randomize term " + name + " names nothing to randomise");
  return term;
}

Push push_term(const Node& t, const mjModel* m, double control_period) {
  spec::check_keys(t, {"term", "body", "velocity", "force", "interval", "duration"}, "randomize term push");
  Push p;
  p.body = lookup(m, mjOBJ_BODY, spec::get_string(t, "body"), t["body"]);
  if (p.body == 0) spec::fail(t["body"], "the world body cannot be pushed");
  if (t.has("velocity") == t.has("force")) spec::fail(t, "a push is a velocity: [vx, vy, vz] or a force: [fx, fy, fz]");
  p.velocity = t.has("velocity");
  const std::string key = p.velocity ? "velocity" : "force";
  const std::vector<double> size = spec::get_numbers(t, key, 3);
  for (int k = 0; k < 3; ++k) {
    if (!(size[k] >= 0)) spec::fail(t[key], "a push's size is three numbers, none negative");
    p.size[static_cast<size_t>(k)] = size[k];
  }
  const Node iv = require(t, "interval");
  if (iv.is_sequence()) {
    p.interval = read_range(t, "interval", true);
  } else {
    const double s = spec::get_number(t, "interval");
    p.interval = Range{s, s};
  }
  if (!(p.interval.low > 0)) spec::fail(iv, "a push's interval must be positive seconds");
  if (p.velocity) {
    if (t.has("duration")) spec::fail(t["duration"], "a velocity push is an impulse: it has no duration");
  } else {
    p.duration = spec::get_number(t, "duration", control_period);
    if (!(p.duration > 0) || !(p.duration <= p.interval.low)) {
      spec::fail(t.has("duration") ? t["duration"] : t, "a force push's duration must be positive and at most its interval");
    }
  }
  return p;
}

}  // namespace

void ModelTerm::draw(Random& rng) {
  const size_t per = kind == kBodyCom ? 3 : 1;
  values.resize(ids.size() * per);
  if (!shared) {
    for (double& v : values) v = range.draw(rng);
    return;
  }
  // One draw (per axis, for an offset) for every object.
  for (size_t a = 0; a < per; ++a) {
    const double v = range.draw(rng);
    for (size_t k = 0; k < ids.size(); ++k) values[k * per + a] = v;
  }
}

void ModelTerm::apply(mjModel* m) const {
  for (size_t k = 0; k < ids.size(); ++k) {
    const int i = ids[k];
    const double s = values[k];
    switch (kind) {
      case kBodyMass:
        m->body_mass[i] *= s;
        for (int a = 0; a < 3; ++a) m->body_inertia[3 * i + a] *= s;
        break;
      case kBodyCom:
        for (int a = 0; a < 3; ++a) m->body_ipos[3 * i + a] += values[3 * k + static_cast<size_t>(a)];
        break;
      case kFriction:
        for (int a = 0; a < 3; ++a)
          if (components[static_cast<size_t>(a)]) m->geom_friction[3 * i + a] *= s;
        break;
      case kJointDamping: m->dof_damping[i] *= s; break;
      case kJointArmature: m->dof_armature[i] *= s; break;
      case kJointFrictionLoss: m->dof_frictionloss[i] *= s; break;
      case kActuatorGain:
        // The whole force law: gain * ctrl + bias.
        m->actuator_gainprm[mjNGAIN * i] *= s;
        for (int a = 0; a < 3; ++a) m->actuator_biasprm[mjNBIAS * i + a] *= s;
        break;
      case kActuatorKp:
        m->actuator_gainprm[mjNGAIN * i] *= s;
        m->actuator_biasprm[mjNBIAS * i + 1] *= s;
        break;
      case kActuatorKv: m->actuator_biasprm[mjNBIAS * i + 2] *= s; break;
    }
  }
}

Randomization Randomization::compile(const Node& root, const mjModel* m, const CompiledTerms& terms, double control_period) {
  Randomization r;
  // Noise per observation term.
  for (size_t k = 0; k < terms.observation.size(); ++k) {
    const ObservationTerm& t = *terms.observation[k];
    if (t.noise == NoiseKind::kNone) continue;
    for (int i = 0; i < t.size(); ++i) {
      r.noise_index_.push_back(terms.obs_offset[k] + i);
      r.noise_kind_.push_back(t.noise);
      r.noise_scale_.push_back(t.noise_scale);
    }
  }
  if (!root.has("randomize")) return r;
  const Node list = root["randomize"];
  if (!list.is_sequence()) spec::fail(list, "'randomize' must be a list of terms");
  for (size_t n = 0; n < list.size(); ++n) {
    const Node t = list.at(n);
    if (!t.is_map()) spec::fail(t, "each item of 'randomize' is a map with 'term:'");
    const std::string name = spec::get_string(t, "term");
    const auto model = kModelTerms.find(name);
    if (model != kModelTerms.end()) {
      r.model_terms_.push_back(model_term(model->second, name, t, m));
    } else if (name == "push") {
      r.pushes_.push_back(push_term(t, m, control_period));
    } else if (name == "action_latency") {
      spec::check_keys(t, {"term", "periods"}, "randomize term action_latency");
      if (r.has_latency_) spec::fail(t, "action_latency is given twice");
      const Node p = require(t, "periods");
      if (!p.is_sequence() || p.size() != 2) spec::fail(p, "'periods' is [low, high], whole control periods");
      int v[2];
      for (size_t i = 0; i < 2; ++i) {
        long long x = 0;
        bool whole = p.at(i).is_scalar();
        try {
          if (whole) x = parse_setting_integer(p.at(i).yaml.as<std::string>());
        } catch (const SettingParseError&) {
          whole = false;
        }
        if (!whole || x < INT_MIN || x > INT_MAX) spec::fail(p.at(i), "'periods' holds whole numbers of control periods");
        v[i] = static_cast<int>(x);
      }
      if (v[0] < 0 || v[0] > v[1] || v[1] > 100) spec::fail(p, "'periods' is [low, high] with 0 <= low <= high <= 100");
      r.has_latency_ = true;
      r.latency_low_ = v[0];
      r.latency_high_ = v[1];
    } else if (name == "joint_offset") {
      spec::check_keys(t, {"term", "joints", "range"}, "randomize term joint_offset");
      const bool all = spec::get_names(t, "joints").all;
      const Range range = read_range(t, "range", false);
      for (int j : object_ids(m, mjOBJ_JOINT, t, "joints")) {
        const char* jn = mj_id2name(m, mjOBJ_JOINT, j);
        const std::string jname = jn != nullptr ? jn : std::to_string(j);
        if (m->jnt_type[j] != mjJNT_HINGE && m->jnt_type[j] != mjJNT_SLIDE) {
          if (all) continue;
          spec::fail(t["joints"], "joint_offset is an encoder's bias: joint " + jname + " is not a hinge or a slide");
        }
        std::vector<int> indices;
        for (size_t k = 0; k < terms.observation.size(); ++k) {
          const auto& adr = terms.observation[k]->qpos_addresses;
          for (size_t i = 0; i < adr.size(); ++i)
            if (adr[i] == m->jnt_qposadr[j]) indices.push_back(terms.obs_offset[k] + static_cast<int>(i));
        }
        if (indices.empty()) {
          if (all) continue;
          spec::fail(t["joints"], "joint " + jname + "'s position is in no joint_positions term of the observation");
        }
        r.offset_indices_.push_back(indices);
        r.offset_ranges_.push_back(range);
      }
    } else {
      spec::fail(t["term"], "unknown randomize term '" + name + "' (terms: " + kTermList + ")");
    }
  }
  if (!r.model_terms_.empty()) {
    r.nominal_.reset(mj_copyModel(nullptr, m));
    r.scratch_.reset(mj_makeData(m));
  }
  return r;
}

bool Randomization::empty() const {
  return model_terms_.empty() && pushes_.empty() && offset_ranges_.empty() && noise_index_.empty() && !has_latency_;
}

void Randomization::apply_model(mjModel* m) {
  mj_copyModel(m, nominal_.get());
  for (const ModelTerm& t : model_terms_) t.apply(m);
  mj_setConst(m, scratch_.get());
}

void Randomization::reset(mjModel* m, Random& rng, const std::vector<double>& hold) {
  if (!model_terms_.empty()) {
    for (ModelTerm& t : model_terms_) {
      t.draw(rng);
      t.next = t.interval;
    }
    apply_model(m);
  }
  for (Push& p : pushes_) {
    p.next = p.interval.draw(rng);
    p.release = -1;
  }
  obs_offset_.clear();
  for (size_t j = 0; j < offset_ranges_.size(); ++j) {
    const double o = offset_ranges_[j].draw(rng);
    for (int i : offset_indices_[j]) {
      if (obs_offset_.size() <= static_cast<size_t>(i)) obs_offset_.resize(static_cast<size_t>(i) + 1, 0.0);
      obs_offset_[static_cast<size_t>(i)] += o;
    }
  }
  latency_ = has_latency_ ? latency_low_ + static_cast<int>(rng.uniform_index(static_cast<uint64_t>(latency_high_ - latency_low_ + 1))) : 0;
  queue_.assign(static_cast<size_t>(latency_), hold);
}

void Randomization::push(const mjModel* m, mjData* d, Push& p, Random& rng) {
  double v[3];
  for (int a = 0; a < 3; ++a) v[a] = p.size[static_cast<size_t>(a)] > 0 ? rng.uniform(-p.size[a], p.size[a]) : 0.0;
  if (!p.velocity) {
    for (int a = 0; a < 3; ++a) d->xfrc_applied[6 * p.body + a] = v[a];
    p.release = d->time + p.duration;
    return;
  }
  // An impulse of (subtree mass) x v at the body's centre of mass:
  // qvel += M^-1 J^T impulse.
  mj_fwdPosition(m, d);
  std::vector<mjtNum> jac(static_cast<size_t>(3 * m->nv)), f(static_cast<size_t>(m->nv), 0.0), dq(static_cast<size_t>(m->nv));
  mj_jacBodyCom(m, d, jac.data(), nullptr, p.body);
  const double mass = m->body_subtreemass[p.body];
  for (int i = 0; i < m->nv; ++i)
    for (int a = 0; a < 3; ++a) f[static_cast<size_t>(i)] += jac[static_cast<size_t>(a * m->nv + i)] * mass * v[a];
  mj_solveM(m, d, dq.data(), f.data(), 1);
  for (int i = 0; i < m->nv; ++i) d->qvel[i] += dq[static_cast<size_t>(i)];
}

void Randomization::before_step(mjModel* m, mjData* d, Random& rng) {
  constexpr double kSlack = 1e-9;  // simulated time accumulates rounding
  bool redraw = false;
  for (ModelTerm& t : model_terms_) {
    if (t.interval > 0 && d->time + kSlack >= t.next) {
      t.draw(rng);
      t.next += t.interval;
      redraw = true;
    }
  }
  if (redraw) apply_model(m);
  for (Push& p : pushes_) {
    if (p.release >= 0 && d->time + kSlack >= p.release) {
      for (int a = 0; a < 3; ++a) d->xfrc_applied[6 * p.body + a] = 0;
      p.release = -1;
    }
    if (d->time + kSlack >= p.next) {
      push(m, d, p, rng);
      p.next += p.interval.draw(rng);
    }
  }
  if (latency_ > 0) {
    queue_.emplace_back(d->ctrl, d->ctrl + m->nu);
    const std::vector<double>& delayed = queue_.front();
    std::copy(delayed.begin(), delayed.end(), d->ctrl);
    queue_.pop_front();
  }
}

void Randomization::perturb(std::vector<double>& obs, Random& rng) const {
  for (size_t i = 0; i < obs_offset_.size() && i < obs.size(); ++i) obs[i] += obs_offset_[i];
  for (size_t k = 0; k < noise_index_.size(); ++k) {
    const double s = noise_scale_[k];
    double& x = obs[static_cast<size_t>(noise_index_[k])];
    x += noise_kind_[k] == NoiseKind::kNormal ? s * rng.normal() : rng.uniform(-s, s);
  }
}

}  // namespace terms
}  // namespace opac
