#include "gym_reference_tasks.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "opac/sim/task_registry.hpp"

namespace opac {
namespace gym_reference {



ReferenceTask::ReferenceTask(const std::string& name, const std::string& model_path, int frame_skip, int obs_dim,
                       int episode_limit)
    : model_(load_mujoco_model(model_path)), frame_skip_(frame_skip) {
  if (frame_skip < 1) throw std::invalid_argument("task " + name + ": frame_skip must be at least 1");
  if (episode_limit < 1) {
    throw std::invalid_argument("task " + name + ": episode_limit must be at least 1, got " +
                                std::to_string(episode_limit));
  }
  if (model_->nu < 1) throw std::runtime_error("task " + name + ": model '" + model_path + "' has no actuators");
  data_.reset(mj_makeData(model_.get()));
  info_.name = name;
  info_.obs_dim = obs_dim;
  info_.act_dim = model_->nu;
  info_.dt = model_->opt.timestep * frame_skip;
  info_.episode_limit = episode_limit;
  for (int i = 0; i < model_->nu; ++i) {
    const bool limited = model_->actuator_ctrllimited[i] != 0;
    info_.ctrl_low.push_back(limited ? model_->actuator_ctrlrange[2 * i] : -1.0);
    info_.ctrl_high.push_back(limited ? model_->actuator_ctrlrange[2 * i + 1] : 1.0);
    // An unnamed actuator is called after the joint it drives.
    const char* actuator = mj_id2name(model_.get(), mjOBJ_ACTUATOR, i);
    const char* joint = model_->actuator_trntype[i] == mjTRN_JOINT
                            ? mj_id2name(model_.get(), mjOBJ_JOINT, model_->actuator_trnid[2 * i])
                            : nullptr;
    info_.actuator_names.push_back(actuator != nullptr ? actuator
                                   : joint != nullptr  ? joint
                                                       : "actuator" + std::to_string(i));
  }
  for (int j = 0; j < model_->njnt; ++j) {
    const char* joint = mj_id2name(model_.get(), mjOBJ_JOINT, j);
    info_.joint_names.push_back(joint != nullptr ? joint : "joint" + std::to_string(j));
  }
  obs_.assign(obs_dim, 0.0);
}

const std::vector<double>& ReferenceTask::reset(uint64_t seed) {
  rng_.seed(seed);
  mj_resetData(model_.get(), data_.get());
  apply_reset_noise(rng_);
  refresh_observation();
  steps_ = 0;
  started_ = true;
  over_ = false;
  return obs_;
}

StepResult ReferenceTask::step(const std::vector<double>& action) {
  const std::string problem = action_problem(info_, action);
  if (!problem.empty()) throw std::invalid_argument("task " + info_.name + ": " + problem);
  if (!started_) throw std::logic_error("task " + info_.name + ": step before reset");
  if (over_) throw std::logic_error("task " + info_.name + ": the episode is over; call reset first");

  mjData* d = data_.get();
  for (int i = 0; i < info_.act_dim; ++i) {
    const double a = std::min(1.0, std::max(-1.0, action[i]));
    d->ctrl[i] = info_.ctrl_low[i] + (a + 1.0) * 0.5 * (info_.ctrl_high[i] - info_.ctrl_low[i]);
  }
  const double x_before = progress_coordinate();
  const int warnings_before = divergence_warnings();
  for (int k = 0; k < frame_skip_; ++k) mj_step(model_.get(), d);
  mj_rnePostConstraint(model_.get(), d);
  ++steps_;
  // mj_step resets a simulation whose state became NaN or blew up (and
  // warns): the episode ended in a non-finite state, which is terminal.
  const bool diverged = divergence_warnings() != warnings_before;

  StepResult result;
  result.reward = reward(x_before, progress_coordinate());
  result.terminal = diverged || terminal_state();
  result.truncated = !result.terminal && steps_ >= info_.episode_limit;
  over_ = result.done();
  write_observation(obs_);
  return result;
}

void ReferenceTask::set_state(const std::vector<double>& qpos, const std::vector<double>& qvel) {
  if (qpos.size() != static_cast<size_t>(model_->nq) || qvel.size() != static_cast<size_t>(model_->nv)) {
    throw std::invalid_argument("task " + info_.name + ": set_state needs nq = " + std::to_string(model_->nq) +
                                " positions and nv = " + std::to_string(model_->nv) + " velocities");
  }
  mju_copy(data_->qpos, qpos.data(), model_->nq);
  mju_copy(data_->qvel, qvel.data(), model_->nv);
  refresh_observation();
}

void ReferenceTask::refresh_observation() {
  mj_forward(model_.get(), data_.get());
  mj_rnePostConstraint(model_.get(), data_.get());
  write_observation(obs_);
}

void ReferenceTask::add_uniform_noise(mjtNum* values, int n, double scale, Random& rng) {
  for (int i = 0; i < n; ++i) values[i] += rng.uniform(-scale, scale);
}

void ReferenceTask::add_normal_noise(mjtNum* values, int n, double scale, Random& rng) {
  for (int i = 0; i < n; ++i) values[i] += scale * rng.normal();
}

int ReferenceTask::divergence_warnings() const {
  return data_->warning[mjWARN_BADQPOS].number + data_->warning[mjWARN_BADQVEL].number +
         data_->warning[mjWARN_BADQACC].number;
}

double ReferenceTask::control_cost_sum() const {
  double s = 0;
  for (int i = 0; i < model_->nu; ++i) s += data_->ctrl[i] * data_->ctrl[i];
  return s;
}


namespace {

double clip(double x, double lo, double hi) { return std::min(hi, std::max(lo, x)); }

bool all_finite(const mjtNum* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

bool state_finite(const mjModel* m, const mjData* d) { return all_finite(d->qpos, m->nq) && all_finite(d->qvel, m->nv); }

// obs = qpos[skip:] + (optionally clipped) qvel, the planar robots' layout.
size_t write_positions_and_velocities(const mjModel* m, const mjData* d, int skip, double velocity_clip,
                                      std::vector<double>& obs) {
  size_t k = 0;
  for (int i = skip; i < m->nq; ++i) obs[k++] = d->qpos[i];
  for (int i = 0; i < m->nv; ++i) obs[k++] = velocity_clip > 0 ? clip(d->qvel[i], -velocity_clip, velocity_clip) : d->qvel[i];
  return k;
}

size_t append(const mjtNum* v, int n, double lo, double hi, std::vector<double>& obs, size_t k) {
  for (int i = 0; i < n; ++i) obs[k++] = clip(v[i], lo, hi);
  return k;
}

size_t append(const mjtNum* v, int n, std::vector<double>& obs, size_t k) {
  for (int i = 0; i < n; ++i) obs[k++] = v[i];
  return k;
}

void check_size(const ReferenceTask& task, size_t written) {
  if (written != static_cast<size_t>(task.info().obs_dim)) {
    throw std::logic_error("task " + task.info().name + ": the model gives " + std::to_string(written) +
                           " observation values, the task defines " + std::to_string(task.info().obs_dim));
  }
}

void require_model(const ReferenceTask& task, int nq, int nv, int nu) {
  const mjModel* m = task.model();
  if (m->nq != nq || m->nv != nv || m->nu != nu) {
    throw std::runtime_error("task " + task.info().name + ": model has nq " + std::to_string(m->nq) + ", nv " +
                             std::to_string(m->nv) + ", nu " + std::to_string(m->nu) + "; the task needs " +
                             std::to_string(nq) + ", " + std::to_string(nv) + ", " + std::to_string(nu));
  }
}

double sum_squares(const mjtNum* v, int n, double lo, double hi) {
  double s = 0;
  for (int i = 0; i < n; ++i) {
    const double c = clip(v[i], lo, hi);
    s += c * c;
  }
  return s;
}

}  // namespace

// ---- Hopper and Walker2d ----------------------------------------------------
PlanarWalkerTask::PlanarWalkerTask(const std::string& name, const std::string& model_path, int obs_dim,
                                   int episode_limit)
    : ReferenceTask(name, model_path, 4, obs_dim, episode_limit) {}
double PlanarWalkerTask::progress_coordinate() const { return data()->qpos[0]; }
double PlanarWalkerTask::reward(double x_before, double x_after) const {
  return (x_after - x_before) / dt() + 1.0 - 1e-3 * control_cost_sum();
}
void PlanarWalkerTask::apply_reset_noise(Random& rng) {
  add_uniform_noise(mutable_data()->qpos, model()->nq, 0.005, rng);
  add_uniform_noise(mutable_data()->qvel, model()->nv, 0.005, rng);
}
void PlanarWalkerTask::write_observation(std::vector<double>& obs) const {
  check_size(*this, write_positions_and_velocities(model(), data(), 1, 10.0, obs));
}

HopperTask::HopperTask(const std::string& model_path, int episode_limit)
    : PlanarWalkerTask("hopper", model_path, 11, episode_limit) {
  require_model(*this, 6, 6, 3);
}
bool HopperTask::terminal_state() const {
  const mjModel* m = model();
  const mjData* d = data();
  if (!state_finite(m, d)) return true;
  for (int i = 2; i < m->nq; ++i)
    if (std::abs(d->qpos[i]) >= 100) return true;
  for (int i = 0; i < m->nv; ++i)
    if (std::abs(d->qvel[i]) >= 100) return true;
  return !(d->qpos[1] > 0.7 && std::abs(d->qpos[2]) < 0.2);
}

Walker2dTask::Walker2dTask(const std::string& model_path, int episode_limit)
    : PlanarWalkerTask("walker2d", model_path, 17, episode_limit) {
  require_model(*this, 9, 9, 6);
}
bool Walker2dTask::terminal_state() const {
  const mjData* d = data();
  const double height = d->qpos[1];
  const double angle = d->qpos[2];
  return !(height > 0.8 && height < 2.0 && angle > -1.0 && angle < 1.0);
}

// ---- HalfCheetah -----------------------------------------------------------
HalfCheetahTask::HalfCheetahTask(const std::string& model_path, int episode_limit)
    : ReferenceTask("half_cheetah", model_path, 5, 17, episode_limit) {
  require_model(*this, 9, 9, 6);
}
bool HalfCheetahTask::terminal_state() const { return false; }
double HalfCheetahTask::progress_coordinate() const { return data()->qpos[0]; }
double HalfCheetahTask::reward(double x_before, double x_after) const {
  return (x_after - x_before) / dt() - 0.1 * control_cost_sum();
}
void HalfCheetahTask::apply_reset_noise(Random& rng) {
  add_uniform_noise(mutable_data()->qpos, model()->nq, 0.1, rng);
  add_normal_noise(mutable_data()->qvel, model()->nv, 0.1, rng);
}
void HalfCheetahTask::write_observation(std::vector<double>& obs) const {
  check_size(*this, write_positions_and_velocities(model(), data(), 1, 0.0, obs));
}

// ---- Ant -------------------------------------------------------------------
AntTask::AntTask(const std::string& model_path, int episode_limit)
    : ReferenceTask("ant", model_path, 5, 111, episode_limit) {
  require_model(*this, 15, 14, 8);
  torso_ = mj_name2id(model(), mjOBJ_BODY, "torso");
  if (torso_ < 0) throw std::runtime_error("task ant: the model has no body named torso");
}
bool AntTask::terminal_state() const {
  const mjData* d = data();
  if (!state_finite(model(), d)) return true;
  return !(d->qpos[2] >= 0.2 && d->qpos[2] <= 1.0);
}
double AntTask::progress_coordinate() const { return data()->xpos[3 * torso_]; }
double AntTask::reward(double x_before, double x_after) const {
  const double contact = sum_squares(data()->cfrc_ext, 6 * model()->nbody, -1.0, 1.0);
  return (x_after - x_before) / dt() - 0.5 * control_cost_sum() - 0.5e-3 * contact + 1.0;
}
void AntTask::apply_reset_noise(Random& rng) {
  add_uniform_noise(mutable_data()->qpos, model()->nq, 0.1, rng);
  add_normal_noise(mutable_data()->qvel, model()->nv, 0.1, rng);
}
void AntTask::write_observation(std::vector<double>& obs) const {
  const mjModel* m = model();
  const mjData* d = data();
  size_t k = write_positions_and_velocities(m, d, 2, 0.0, obs);
  k = append(d->cfrc_ext, 6 * m->nbody, -1.0, 1.0, obs, k);
  check_size(*this, k);
}

// ---- Humanoid --------------------------------------------------------------
HumanoidTask::HumanoidTask(const std::string& model_path, int episode_limit)
    : ReferenceTask("humanoid", model_path, 5, 376, episode_limit) {
  require_model(*this, 24, 23, 17);
}
bool HumanoidTask::terminal_state() const {
  const double z = data()->qpos[2];
  return z < 1.0 || z > 2.0;
}
double HumanoidTask::progress_coordinate() const {
  const mjModel* m = model();
  const mjData* d = data();
  double mass = 0, x = 0;
  for (int b = 0; b < m->nbody; ++b) {
    mass += m->body_mass[b];
    x += m->body_mass[b] * d->xipos[3 * b];
  }
  return x / mass;
}
double HumanoidTask::reward(double x_before, double x_after) const {
  const mjModel* m = model();
  const double impact = std::min(0.5e-6 * sum_squares(data()->cfrc_ext, 6 * m->nbody, -HUGE_VAL, HUGE_VAL), 10.0);
  return 1.25 * (x_after - x_before) / dt() - 0.1 * control_cost_sum() - impact + 5.0;
}
void HumanoidTask::apply_reset_noise(Random& rng) {
  add_uniform_noise(mutable_data()->qpos, model()->nq, 0.01, rng);
  add_uniform_noise(mutable_data()->qvel, model()->nv, 0.01, rng);
}
void HumanoidTask::write_observation(std::vector<double>& obs) const {
  const mjModel* m = model();
  const mjData* d = data();
  size_t k = write_positions_and_velocities(m, d, 2, 0.0, obs);
  k = append(d->cinert, 10 * m->nbody, obs, k);
  k = append(d->cvel, 6 * m->nbody, obs, k);
  k = append(d->qfrc_actuator, m->nv, obs, k);
  k = append(d->cfrc_ext, 6 * m->nbody, obs, k);
  check_size(*this, k);
}

// ---- InvertedPendulum ------------------------------------------------------
InvertedPendulumTask::InvertedPendulumTask(const std::string& model_path, int episode_limit)
    : ReferenceTask("inverted_pendulum", model_path, 2, 4, episode_limit) {
  require_model(*this, 2, 2, 1);
}
bool InvertedPendulumTask::terminal_state() const {
  const mjData* d = data();
  return !state_finite(model(), d) || std::abs(d->qpos[1]) > 0.2;
}
double InvertedPendulumTask::progress_coordinate() const { return 0.0; }
double InvertedPendulumTask::reward(double, double) const { return 1.0; }
void InvertedPendulumTask::apply_reset_noise(Random& rng) {
  add_uniform_noise(mutable_data()->qpos, model()->nq, 0.01, rng);
  add_uniform_noise(mutable_data()->qvel, model()->nv, 0.01, rng);
}
void InvertedPendulumTask::write_observation(std::vector<double>& obs) const {
  check_size(*this, write_positions_and_velocities(model(), data(), 0, 0.0, obs));
}


std::unique_ptr<ReferenceTask> make_reference_task(const std::string& name) {
  const std::string path = model_directory() + "/" + name + ".xml";
  if (name == "walker2d") return std::make_unique<Walker2dTask>(path);
  if (name == "hopper") return std::make_unique<HopperTask>(path);
  if (name == "half_cheetah") return std::make_unique<HalfCheetahTask>(path);
  if (name == "ant") return std::make_unique<AntTask>(path);
  if (name == "humanoid") return std::make_unique<HumanoidTask>(path);
  if (name == "inverted_pendulum") return std::make_unique<InvertedPendulumTask>(path);
  throw std::invalid_argument("no reference task " + name);
}

}  // namespace gym_reference
}  // namespace opac
