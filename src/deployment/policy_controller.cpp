#include "opac/deployment/policy_controller.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "opac/io/checkpoint_file.hpp"
#include "opac/learner/learner.hpp"
#include "opac/training/run_state.hpp"
#include "opac/sim/task_registry.hpp"

namespace opac {

CheckpointPolicy read_checkpoint_policy(const std::string& path) {
  try {
    const RunStateSummary summary = summarize_run_state(read_checkpoint_file(path));
    const RunState& s = summary.state;
    CheckpointPolicy out;
    if (!s.spec_text.empty()) {
      out.spec = task_spec_from_text(s.spec_text, s.spec_file);
    } else if (!is_task_spec_path(s.task)) {
      // Written before checkpoints carried their spec: the task's shipped
      // spec, which gives the task classes of then bit for bit.
      try {
        out.spec = find_task_spec(s.task);
      } catch (const std::exception& e) {
        throw std::runtime_error("it carries no task spec (it was written before checkpoints did), and " +
                                 std::string(e.what()));
      }
    }
    out.task = s.task;
    out.preset = s.preset;
    out.step = s.step;
    out.evaluations = s.evaluations;
    const LearnerConfig config = checkpoint_learner_config(s);
    out.run_seed = config.seed;
    Learner learner(config);
    learner.load_state(s.learner);
    out.policy = std::make_unique<Policy>(learner.policy_snapshot());
    // Under policy checkpoints, the policy its evaluations ran: the kept one.
    if (s.policy_checkpoints && !s.policy_checkpoints->kept.empty()) {
      out.policy->set_parameters(s.policy_checkpoints->kept);
    }
    return out;
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot read the policy of checkpoint '" + path + "': " + e.what());
  }
}

PolicyController::PolicyController(std::unique_ptr<MujocoTask> task, std::unique_ptr<Policy> policy)
    : task_(std::move(task)), policy_(std::move(policy)) {
  const EnvironmentInfo& info = task_->info();
  if (policy_->obs_dim() != info.obs_dim || policy_->act_dim() != info.act_dim) {
    throw std::invalid_argument("the policy takes " + std::to_string(policy_->obs_dim()) + " observations and gives " +
                                std::to_string(policy_->act_dim()) + " actions; task " + info.name + " has " +
                                std::to_string(info.obs_dim) + " and " + std::to_string(info.act_dim));
  }
  std::string refused;
  for (const UnavailableTerm& t : task_->terms_a_robot_cannot_give()) {
    refused += "\n  " + task_->spec().file + ":" + std::to_string(t.line) + ": " + t.term + ": " + t.why;
  }
  const mjModel* m = task_->model();
  for (int j = 0; j < m->njnt; ++j) {
    const char* name = mj_id2name(m, mjOBJ_JOINT, j);
    switch (m->jnt_type[j]) {
      case mjJNT_HINGE:
      case mjJNT_SLIDE:
        needed_joints_.push_back(name != nullptr ? name : "");
        needed_ids_.push_back(j);
        break;
      case mjJNT_FREE:
        if (free_joint_ >= 0 || m->body_parentid[m->jnt_bodyid[j]] != 0) {
          refused += "\n  the model has a free joint that is not its one floating base";
        }
        free_joint_ = j;
        break;
      default:
        refused += std::string("\n  ball joint ") + (name != nullptr ? name : "?") + ": a JointState cannot carry it";
    }
  }
  if (!refused.empty()) {
    throw std::invalid_argument("task " + info.name + " needs what a robot cannot give from JointState and tf:" + refused);
  }
  data_.reset(mj_makeData(m));
  history_ = task_->make_history();
  for (int j : task_->position_actuator_joints()) {
    const char* name = j >= 0 ? mj_id2name(m, mjOBJ_JOINT, j) : nullptr;
    position_joint_names_.push_back(name != nullptr ? name : "");
  }
  measured_.assign(info.act_dim, 0.0);
  has_measured_.assign(info.act_dim, false);
  previous_action_.assign(info.act_dim, 0.0);
  action_.assign(info.act_dim, 0.0);
  command_.assign(info.act_dim, 0.0);
}

std::string PolicyController::base_body_name() const {
  const char* name = mj_id2name(task_->model(), mjOBJ_BODY, task_->base_body());
  return name != nullptr ? name : "";
}

std::vector<std::string> PolicyController::target_names() const { return task_->target_names(); }

void PolicyController::reset_previous_action() {
  previous_action_.assign(previous_action_.size(), 0.0);
  history_fresh_ = true;
}

bool PolicyController::has_position_actuators() const {
  for (int j : task_->position_actuator_joints())
    if (j >= 0) return true;
  return false;
}

void PolicyController::remember_positions(const std::vector<std::string>& names, const std::vector<double>& positions) {
  for (size_t i = 0; i < names.size() && i < positions.size(); ++i) {
    if (!std::isfinite(positions[i])) continue;
    for (size_t a = 0; a < position_joint_names_.size(); ++a) {
      if (!position_joint_names_[a].empty() && names[i] == position_joint_names_[a]) {
        measured_[a] = positions[i];
        has_measured_[a] = true;
      }
    }
  }
}

bool PolicyController::safe_command(const std::vector<double>& motor_safe, std::vector<double>& out) const {
  const EnvironmentInfo& info = task_->info();
  const std::vector<int>& joints = task_->position_actuator_joints();
  if (motor_safe.size() != static_cast<size_t>(info.act_dim)) {
    throw std::invalid_argument("a safe command has " + std::to_string(info.act_dim) + " values, got " +
                                std::to_string(motor_safe.size()));
  }
  for (size_t a = 0; a < joints.size(); ++a)
    if (joints[a] >= 0 && !has_measured_[a]) return false;
  out.resize(motor_safe.size());
  for (size_t a = 0; a < joints.size(); ++a) {
    const double u = joints[a] >= 0 ? measured_[a] : motor_safe[a];
    out[a] = std::min(info.ctrl_high[a], std::max(info.ctrl_low[a], u));
  }
  return true;
}

const std::vector<size_t>& PolicyController::joint_state_indices(const std::vector<std::string>& names) {
  // A robot's driver sends the same names in the same order on every
  // message: the lookup is made again only when they change.
  if (names == indexed_names_) return needed_indices_;
  std::unordered_map<std::string, size_t> index;
  for (size_t i = 0; i < names.size(); ++i) index.emplace(names[i], i);
  std::string missing;
  std::vector<size_t> indices;
  for (const std::string& name : needed_joints_) {
    const auto it = index.find(name);
    if (it == index.end()) {
      missing += (missing.empty() ? "" : ", ") + name;
    } else {
      indices.push_back(it->second);
    }
  }
  if (!missing.empty()) throw std::invalid_argument("the joint state lacks joint(s) " + missing);
  needed_indices_ = std::move(indices);
  indexed_names_ = names;
  return needed_indices_;
}

const std::vector<double>& PolicyController::command(const RobotState& state) {
  const mjModel* m = task_->model();
  if (state.position.size() != state.names.size() ||
      (!state.velocity.empty() && state.velocity.size() != state.names.size())) {
    throw std::invalid_argument("the joint state has " + std::to_string(state.names.size()) + " names, " +
                                std::to_string(state.position.size()) + " positions and " +
                                std::to_string(state.velocity.size()) + " velocities");
  }
  if (state.targets.size() != task_->targets().size()) {
    throw std::invalid_argument("the task has " + std::to_string(task_->targets().size()) + " targets, the state " +
                                std::to_string(state.targets.size()));
  }
  const std::vector<size_t>& index = joint_state_indices(state.names);
  if (free_joint_ >= 0 && !state.has_base_pose) throw std::invalid_argument("no pose of the floating base");

  mjData* d = data_.get();
  mj_resetData(m, d);
  for (size_t k = 0; k < needed_ids_.size(); ++k) {
    const size_t i = index[k];
    const double q = state.position[i], v = state.velocity.empty() ? 0.0 : state.velocity[i];
    if (!std::isfinite(q) || !std::isfinite(v)) throw std::invalid_argument("joint " + needed_joints_[k] + " is not finite");
    d->qpos[m->jnt_qposadr[needed_ids_[k]]] = q;
    d->qvel[m->jnt_dofadr[needed_ids_[k]]] = v;
  }
  if (free_joint_ >= 0) {
    for (int k = 0; k < 7; ++k) {
      if (!std::isfinite(state.base_pose[k])) throw std::invalid_argument("the base pose is not finite");
      d->qpos[m->jnt_qposadr[free_joint_] + k] = state.base_pose[k];
    }
  }
  for (const auto& t : state.targets)
    for (double x : t)
      if (!std::isfinite(x)) throw std::invalid_argument("a target is not finite");
  mj_fwdPosition(m, d);
  mj_fwdVelocity(m, d);
  task_->observation_of(d, previous_action_, state.targets, obs_);
  if (!history_.empty()) {
    if (history_fresh_) history_.reset(obs_);
    history_.write(obs_);
  }
  policy_->act(obs_, action_);
  const EnvironmentInfo& info = task_->info();
  for (int i = 0; i < info.act_dim; ++i) {
    const double a = std::min(1.0, std::max(-1.0, action_[i]));
    previous_action_[i] = a;
    const double u = info.ctrl_low[i] + (a + 1.0) * 0.5 * (info.ctrl_high[i] - info.ctrl_low[i]);
    command_[i] = std::min(info.ctrl_high[i], std::max(info.ctrl_low[i], u));
  }
  if (!history_.empty()) history_.push(obs_, previous_action_);
  history_fresh_ = false;
  remember_positions(state.names, state.position);
  return command_;
}

}  // namespace opac
