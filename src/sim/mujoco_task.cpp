#include "opac/sim/mujoco_task.hpp"

#include <cmath>
#include <stdexcept>

namespace opac {

std::unique_ptr<mjModel, MjModelDeleter> load_mujoco_model(const std::string& path) {
  char error[1000] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  if (m == nullptr) throw std::runtime_error("cannot load MuJoCo model '" + path + "': " + error);
  return std::unique_ptr<mjModel, MjModelDeleter>(m);
}

MujocoTask::MujocoTask(const std::string& name, const std::string& model_path, int frame_skip, int obs_dim,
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

const std::vector<double>& MujocoTask::reset(uint64_t seed) {
  rng_.seed(seed);
  mj_resetData(model_.get(), data_.get());
  apply_reset_noise(rng_);
  refresh_observation();
  steps_ = 0;
  started_ = true;
  over_ = false;
  return obs_;
}

StepResult MujocoTask::step(const std::vector<double>& action) {
  if (action.size() != static_cast<size_t>(info_.act_dim)) {
    throw std::invalid_argument("task " + info_.name + ": action has " + std::to_string(action.size()) +
                                " values, the task takes " + std::to_string(info_.act_dim));
  }
  for (size_t i = 0; i < action.size(); ++i) {
    if (!std::isfinite(action[i])) {
      throw std::invalid_argument("task " + info_.name + ": action[" + std::to_string(i) + "] is " +
                                  (std::isnan(action[i]) ? "NaN" : "infinite"));
    }
  }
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

void MujocoTask::set_state(const std::vector<double>& qpos, const std::vector<double>& qvel) {
  if (qpos.size() != static_cast<size_t>(model_->nq) || qvel.size() != static_cast<size_t>(model_->nv)) {
    throw std::invalid_argument("task " + info_.name + ": set_state needs nq = " + std::to_string(model_->nq) +
                                " positions and nv = " + std::to_string(model_->nv) + " velocities");
  }
  mju_copy(data_->qpos, qpos.data(), model_->nq);
  mju_copy(data_->qvel, qvel.data(), model_->nv);
  refresh_observation();
}

void MujocoTask::refresh_observation() {
  mj_forward(model_.get(), data_.get());
  mj_rnePostConstraint(model_.get(), data_.get());
  write_observation(obs_);
}

void MujocoTask::add_uniform_noise(mjtNum* values, int n, double scale, Random& rng) {
  for (int i = 0; i < n; ++i) values[i] += rng.uniform(-scale, scale);
}

void MujocoTask::add_normal_noise(mjtNum* values, int n, double scale, Random& rng) {
  for (int i = 0; i < n; ++i) values[i] += scale * rng.normal();
}

int MujocoTask::divergence_warnings() const {
  return data_->warning[mjWARN_BADQPOS].number + data_->warning[mjWARN_BADQVEL].number +
         data_->warning[mjWARN_BADQACC].number;
}

double MujocoTask::control_cost_sum() const {
  double s = 0;
  for (int i = 0; i < model_->nu; ++i) s += data_->ctrl[i] * data_->ctrl[i];
  return s;
}

}  // namespace opac
