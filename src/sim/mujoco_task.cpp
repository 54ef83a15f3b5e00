#include "opac/sim/mujoco_task.hpp"

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "randomization.hpp"
#include "spec_model.hpp"
#include "spec_yaml.hpp"
#include "task_terms.hpp"

namespace opac {

MjModelPtr load_mujoco_model(const std::string& path) {
  std::lock_guard<std::recursive_mutex> lock(spec::xml_mutex());
  char error[1000] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  if (m == nullptr) throw std::runtime_error("cannot load MuJoCo model '" + path + "': " + error);
  return MjModelPtr(m);
}

struct MujocoTask::Terms {
  terms::CompiledTerms compiled;
  terms::Randomization randomization;
  ObservationHistory history;
  // What the terms read of a state of this model.
  terms::State state(const mjModel* m, const mjData* d, const std::vector<double>& previous_action,
                     const std::vector<std::array<double, 3>>& targets, double dt) const {
    return terms::State{m, d, &previous_action, &targets, compiled.base_body, dt};
  }
};

namespace {

const std::vector<std::string> kTopLevelKeys = {
    "name",   "description", "model",       "urdf",        "frame_skip", "control_period", "episode_limit",
    "base",   "expect",      "reset_noise", "targets",     "observation", "reward",        "termination",
    "randomize"};

int frame_skip_of(const spec::Node& root, const mjModel* m) {
  if (root.has("frame_skip") && root.has("control_period")) spec::fail(root, "give frame_skip or control_period, not both");
  if (root.has("control_period")) {
    const double period = spec::get_number(root, "control_period");
    const double n = period / m->opt.timestep;
    const long k = std::lround(n);
    if (!(period > 0) || k < 1 || std::abs(n - static_cast<double>(k)) > 1e-6 * n) {
      spec::fail(root["control_period"], "control_period must be a whole number of the model's timesteps (" +
                                             std::to_string(m->opt.timestep) + " s)");
    }
    return static_cast<int>(k);
  }
  const int skip = spec::get_int(root, "frame_skip", 1);
  if (skip < 1) spec::fail(root["frame_skip"], "frame_skip must be at least 1");
  return skip;
}

void check_expectations(const spec::Node& root, const mjModel* m, int obs_dim, const std::string& model_name) {
  if (!root.has("expect")) return;
  const spec::Node e = root["expect"];
  spec::check_keys(e, {"obs_dim", "act_dim", "nq", "nv"}, "'expect'");
  const std::pair<const char*, int> found[] = {{"obs_dim", obs_dim}, {"act_dim", m->nu}, {"nq", m->nq}, {"nv", m->nv}};
  for (const auto& [key, value] : found) {
    if (!e.has(key)) continue;
    const int want = spec::get_int(e, key, 0);
    if (want != value) {
      spec::fail(e[key], "the model " + model_name + " gives " + key + " " + std::to_string(value) +
                             "; the spec expects " + std::to_string(want));
    }
  }
}

}  // namespace

MujocoTask::MujocoTask(const TaskSpec& spec, const TaskOptions& options) : spec_(spec), terms_(std::make_unique<Terms>()) {
  const spec::Node root = spec::load(spec_.text, spec_.file);
  if (!root.is_map()) spec::fail(root, "a task spec is a YAML map");
  spec::check_keys(root, kTopLevelKeys, "the task spec");
  const spec::ModelReference ref = spec::resolve_model(root, spec_.file, options.model_path);
  model_ = spec::load_model(root, ref, options.model_text);
  const std::string model_name = ref.parameter.empty() ? "'" + ref.path + "'" : "of parameter " + ref.parameter;
  if (model_->nu < 1) spec::fail(root, "the model " + model_name + " has no actuators");
  frame_skip_ = frame_skip_of(root, model_.get());
  if (options.episode_limit < 0) {
    throw std::invalid_argument("task " + spec_.name + ": episode_limit must be at least 1, got " +
                                std::to_string(options.episode_limit));
  }
  const int spec_limit = spec::get_int(root, "episode_limit", 1000);
  if (spec_limit < 1) spec::fail(root["episode_limit"], "episode_limit must be at least 1, got " + std::to_string(spec_limit));
  const int episode_limit = options.episode_limit != 0 ? options.episode_limit : spec_limit;
  terms_->compiled = terms::compile_terms(root, model_.get());
  check_expectations(root, model_.get(), terms_->compiled.obs_dim, model_name);
  terms_->randomization = terms::Randomization::compile(root, model_.get(), terms_->compiled,
                                                        model_->opt.timestep * frame_skip_);
  terms_->history = ObservationHistory(terms_->compiled.history);
  randomize_ = options.randomize;
  data_.reset(mj_makeData(model_.get()));

  info_.name = spec_.name;
  info_.obs_dim = terms_->compiled.obs_dim;
  info_.act_dim = model_->nu;
  info_.dt = model_->opt.timestep * frame_skip_;
  info_.episode_limit = episode_limit;
  info_.spec_hash = spec_.hash;
  info_.spec_file = spec_.file.empty() ? "" : std::filesystem::absolute(spec_.file).lexically_normal().string();
  info_.spec_text = spec_.text;
  for (int i = 0; i < model_->nu; ++i) {
    const bool limited = model_->actuator_ctrllimited[i] != 0;
    info_.ctrl_low.push_back(limited ? model_->actuator_ctrlrange[2 * i] : -1.0);
    info_.ctrl_high.push_back(limited ? model_->actuator_ctrlrange[2 * i + 1] : 1.0);
    // An unnamed actuator is called after the joint it drives.
    const char* actuator = mj_id2name(model_.get(), mjOBJ_ACTUATOR, i);
    const char* joint = model_->actuator_trntype[i] == mjTRN_JOINT
                            ? mj_id2name(model_.get(), mjOBJ_JOINT, model_->actuator_trnid[2 * i])
                            : nullptr;
    info_.actuator_names.push_back(actuator != nullptr && *actuator != '\0' ? actuator
                                   : joint != nullptr                       ? joint
                                                                            : "actuator" + std::to_string(i));
  }
  for (int j = 0; j < model_->njnt; ++j) {
    const char* joint = mj_id2name(model_.get(), mjOBJ_JOINT, j);
    info_.joint_names.push_back(joint != nullptr ? joint : "joint" + std::to_string(j));
  }
  for (int i = 0; i < model_->nu; ++i) {
    const mjModel* m = model_.get();
    const bool position = m->actuator_trntype[i] == mjTRN_JOINT && terms::is_position_servo(m, i);
    const int joint = position ? m->actuator_trnid[2 * i] : -1;
    const bool hinge_or_slide = joint >= 0 && (m->jnt_type[joint] == mjJNT_HINGE || m->jnt_type[joint] == mjJNT_SLIDE);
    position_joints_.push_back(hinge_or_slide ? joint : -1);
  }
  obs_.assign(info_.obs_dim, 0.0);
  previous_action_.assign(info_.act_dim, 0.0);
  targets_.assign(terms_->compiled.targets.size(), {0, 0, 0});
}

MujocoTask::~MujocoTask() = default;

int MujocoTask::base_body() const { return terms_->compiled.base_body; }

std::vector<double> MujocoTask::hold_control(const mjData* d) const {
  std::vector<double> hold(static_cast<size_t>(info_.act_dim));
  for (int i = 0; i < info_.act_dim; ++i) {
    const int j = position_joints_[static_cast<size_t>(i)];
    const double u = j >= 0 ? d->qpos[model_->jnt_qposadr[j]] : 0.0;
    hold[static_cast<size_t>(i)] = std::min(info_.ctrl_high[i], std::max(info_.ctrl_low[i], u));
  }
  return hold;
}

ObservationHistory MujocoTask::make_history() const { return ObservationHistory(terms_->compiled.history); }

int MujocoTask::action_latency() const { return randomize_ ? terms_->randomization.latency() : 0; }

std::vector<std::string> MujocoTask::target_names() const {
  std::vector<std::string> names;
  for (const auto& t : terms_->compiled.targets) names.push_back(t.name);
  return names;
}

const std::vector<double>& MujocoTask::reset(uint64_t seed) {
  rng_.seed(seed);
  mj_resetData(model_.get(), data_.get());
  for (const auto& group : terms_->compiled.reset_noise) group.apply(data_.get(), rng_);
  for (size_t t = 0; t < targets_.size(); ++t) {
    const auto& target = terms_->compiled.targets[t];
    for (int k = 0; k < 3; ++k) {
      targets_[t][k] = target.low[k] == target.high[k] ? target.low[k] : rng_.uniform(target.low[k], target.high[k]);
    }
  }
  // Randomisation draws after the reset noise and the targets, so that a
  // spec without it draws exactly what it did before.
  if (randomize_) terms_->randomization.reset(model_.get(), rng_, hold_control(data_.get()));
  previous_action_.assign(info_.act_dim, 0.0);
  compute_observation();
  observe(true);
  steps_ = 0;
  started_ = true;
  over_ = false;
  return obs_;
}

void MujocoTask::observe(bool reset) {
  if (randomize_) terms_->randomization.perturb(obs_, rng_);
  if (terms_->history.empty()) return;
  if (reset) terms_->history.reset(obs_);
  terms_->history.write(obs_);
}

StepResult MujocoTask::step(const std::vector<double>& action) {
  const std::string problem = action_problem(info_, action);
  if (!problem.empty()) throw std::invalid_argument("task " + info_.name + ": " + problem);
  if (!started_) throw std::logic_error("task " + info_.name + ": step before reset");
  if (over_) throw std::logic_error("task " + info_.name + ": the episode is over; call reset first");

  mjData* d = data_.get();
  for (int i = 0; i < info_.act_dim; ++i) {
    const double a = std::min(1.0, std::max(-1.0, action[i]));
    previous_action_[i] = a;
    d->ctrl[i] = info_.ctrl_low[i] + (a + 1.0) * 0.5 * (info_.ctrl_high[i] - info_.ctrl_low[i]);
  }
  if (!terms_->history.empty()) terms_->history.push(obs_, previous_action_);
  if (randomize_) terms_->randomization.before_step(model_.get(), d, rng_);
  const terms::State s = terms_->state(model_.get(), d, previous_action_, targets_, info_.dt);
  for (auto& term : terms_->compiled.reward) term->before_step(s);
  const int warnings_before = divergence_warnings();
  for (int k = 0; k < frame_skip_; ++k) mj_step(model_.get(), d);
  mj_rnePostConstraint(model_.get(), d);
  ++steps_;
  // mj_step resets a simulation whose state became NaN or blew up (and
  // warns): the episode ended in a non-finite state, which is terminal.
  const bool diverged = divergence_warnings() != warnings_before;

  StepResult result;
  result.reward = reward();
  result.terminal = diverged || terminal_state();
  result.truncated = !result.terminal && steps_ >= info_.episode_limit;
  over_ = result.done();
  observation_of(d, previous_action_, targets_, obs_);
  observe(false);
  return result;
}

double MujocoTask::reward() const {
  const terms::State s = terms_->state(model_.get(), data_.get(), previous_action_, targets_, info_.dt);
  const auto& r = terms_->compiled.reward;
  // Summed in the spec's order, from the first term (not from 0.0).
  double sum = r.front()->contribution(s);
  for (size_t i = 1; i < r.size(); ++i) sum += r[i]->contribution(s);
  return sum;
}

bool MujocoTask::terminal_state() const {
  const terms::State s = terms_->state(model_.get(), data_.get(), previous_action_, targets_, info_.dt);
  for (const auto& t : terms_->compiled.termination)
    if (t->terminal(s)) return true;
  return false;
}

void MujocoTask::observation_of(const mjData* d, const std::vector<double>& previous_action,
                                const std::vector<std::array<double, 3>>& targets, std::vector<double>& obs) const {
  if (previous_action.size() != static_cast<size_t>(info_.act_dim) || targets.size() != targets_.size()) {
    throw std::invalid_argument("task " + info_.name + ": observation_of needs " + std::to_string(info_.act_dim) +
                                " previous actions and " + std::to_string(targets_.size()) + " targets");
  }
  obs.resize(info_.obs_dim);
  const terms::State s = terms_->state(model_.get(), d, previous_action, targets, info_.dt);
  size_t k = 0;
  for (const auto& term : terms_->compiled.observation) {
    term->write(s, obs.data() + k);
    k += static_cast<size_t>(term->size());
  }
}

std::vector<UnavailableTerm> MujocoTask::terms_a_robot_cannot_give() const {
  std::vector<UnavailableTerm> out;
  for (const auto& term : terms_->compiled.observation) {
    if (term->source == terms::Source::kSimulationOnly) {
      out.push_back({term->kind, term->line, "only the simulation computes it"});
    } else if (term->uses_free_joint_velocity) {
      out.push_back({term->kind, term->line, "it needs the floating base's velocity, which tf does not give"});
    }
  }
  return out;
}

void MujocoTask::set_state(const std::vector<double>& qpos, const std::vector<double>& qvel) {
  if (qpos.size() != static_cast<size_t>(model_->nq) || qvel.size() != static_cast<size_t>(model_->nv)) {
    throw std::invalid_argument("task " + info_.name + ": set_state needs nq = " + std::to_string(model_->nq) +
                                " positions and nv = " + std::to_string(model_->nv) + " velocities");
  }
  mju_copy(data_->qpos, qpos.data(), model_->nq);
  mju_copy(data_->qvel, qvel.data(), model_->nv);
  refresh_observation();
}

void MujocoTask::compute_observation() {
  mj_forward(model_.get(), data_.get());
  mj_rnePostConstraint(model_.get(), data_.get());
  observation_of(data_.get(), previous_action_, targets_, obs_);
}

void MujocoTask::refresh_observation() {
  compute_observation();
  terms_->history.write(obs_);
}

int MujocoTask::divergence_warnings() const {
  return data_->warning[mjWARN_BADQPOS].number + data_->warning[mjWARN_BADQVEL].number +
         data_->warning[mjWARN_BADQACC].number;
}

}  // namespace opac
