// The six benchmark tasks (src/sim) against the task definitions of
// docs/tasks.md (Gym -v2; Ant and Humanoid observations include
// the world body's rows of cinert / cvel / cfrc_ext, as Gym -v2 does).
//
// Everything the tests expect is recomputed here, independently of
// src/sim/tasks.cpp, from the MuJoCo state the task exposes (model(),
// data()): the reward formulas, the observation layouts, the action mapping
// onto the control ranges. The figures (sizes, dt, bounds, noise scales) are
// literals copied from tasks.md.
//
//   TaskFigures        obs_dim, act_dim, dt, episode_limit, joint and
//                      actuator names and control ranges against the model
//   Observation        the observation layout against the MuJoCo state;
//                      set_state recomputes it (kinematics, contact forces)
//   Reward             the reward formula over a fixed and a random action
//                      sequence, from the state before and after each step
//   Termination        each termination condition (set_state) triggers, the
//                      terminating step pays the healthy bonus; the reset
//                      state and states just inside the bounds do not.
//                      HopperStepFromNanQposReportsTerminal fails at present
//                      (MuJoCo resets a NaN state inside mj_step; see there)
//   ResetNoise         noise bounds / scale around qpos0 and zero velocity,
//                      reset by seed
//   Determinism        same seed + actions give bit-identical trajectories
//   Truncation         at the episode limit; stepping on throws until reset
//   ActionScaling      [-1, 1] onto ctrlrange, clipping
//   BadInput           wrong length, NaN, Inf, step before reset / after the
//                      end; the simulation does not advance
//   Registry           names, unknown task, bad model file, OPAC_MODEL_DIR
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <unistd.h>

#include "opac/sim/task_registry.hpp"

namespace opac {
namespace {

// ---------------------------------------------------------------------------
// Figures from tasks.md
// ---------------------------------------------------------------------------

enum class VelocityNoise { kUniform, kNormal };

struct TaskFigures {
  const char* name;
  int obs_dim;
  int act_dim;
  double dt;
  double qpos_noise;          // U(-s, s) on qpos
  VelocityNoise qvel_kind;    // U(-s, s) or s N(0, 1) on qvel
  double qvel_noise;          // s
};

const std::vector<TaskFigures>& all_figures() {
  static const std::vector<TaskFigures> figures = {
      {"walker2d", 17, 6, 0.008, 0.005, VelocityNoise::kUniform, 0.005},
      {"hopper", 11, 3, 0.008, 0.005, VelocityNoise::kUniform, 0.005},
      {"half_cheetah", 17, 6, 0.05, 0.1, VelocityNoise::kNormal, 0.1},
      {"ant", 111, 8, 0.05, 0.1, VelocityNoise::kNormal, 0.1},
      {"humanoid", 376, 17, 0.015, 0.01, VelocityNoise::kUniform, 0.01},
      {"inverted_pendulum", 4, 1, 0.04, 0.01, VelocityNoise::kUniform, 0.01},
  };
  return figures;
}

const TaskFigures& figures_of(const std::string& name) {
  for (const auto& f : all_figures())
    if (name == f.name) return f;
  throw std::logic_error("test: no figures for task " + name);
}

std::vector<std::string> figure_names() {
  std::vector<std::string> names;
  for (const auto& f : all_figures()) names.push_back(f.name);
  return names;
}

constexpr int kEpisodeLimit = 1000;

// ---------------------------------------------------------------------------
// Independent recomputation from the MuJoCo state
// ---------------------------------------------------------------------------

double sq(double x) { return x * x; }
double clip(double x, double lo, double hi) { return std::min(hi, std::max(lo, x)); }

// The coordinate whose velocity the reward pays for, read from mjData as it is.
double progress_of(const std::string& task, const mjModel* m, const mjData* d) {
  if (task == "walker2d" || task == "hopper" || task == "half_cheetah") return d->qpos[0];
  if (task == "ant") {
    const int torso = mj_name2id(m, mjOBJ_BODY, "torso");
    if (torso < 0) throw std::logic_error("test: ant model has no torso body");
    return d->xpos[3 * torso + 0];
  }
  if (task == "humanoid") {
    double mass = 0, mx = 0;
    for (int b = 0; b < m->nbody; ++b) {
      mass += m->body_mass[b];
      mx += m->body_mass[b] * d->xipos[3 * b + 0];
    }
    return mx / mass;
  }
  return 0.0;  // inverted_pendulum: no progress term
}

double ctrl_squares(const mjModel* m, const mjData* d) {
  double s = 0;
  for (int i = 0; i < m->nu; ++i) s += sq(d->ctrl[i]);
  return s;
}

double contact_squares(const mjModel* m, const mjData* d, double lo, double hi) {
  double s = 0;
  for (int i = 0; i < 6 * m->nbody; ++i) s += sq(clip(d->cfrc_ext[i], lo, hi));
  return s;
}

// Healthy / alive bonus of tasks.md (0 for HalfCheetah; InvertedPendulum's
// whole reward is 1).
double healthy_bonus(const std::string& task) {
  if (task == "walker2d" || task == "hopper" || task == "ant") return 1.0;
  if (task == "humanoid") return 5.0;
  if (task == "inverted_pendulum") return 1.0;
  return 0.0;
}

// tasks.md's reward of a step that moved the progress coordinate from x0 to
// x1, with ctrl and cfrc_ext as left in mjData after the step.
double expected_reward(const std::string& task, const mjModel* m, const mjData* d, double x0, double x1) {
  const double dt = figures_of(task).dt;
  const double c2 = ctrl_squares(m, d);
  if (task == "walker2d" || task == "hopper") return (x1 - x0) / dt + 1.0 - 1e-3 * c2;
  if (task == "half_cheetah") return (x1 - x0) / dt - 0.1 * c2;
  if (task == "ant") return (x1 - x0) / dt - 0.5 * c2 - 0.5e-3 * contact_squares(m, d, -1.0, 1.0) + 1.0;
  if (task == "humanoid") {
    const double impact = std::min(0.5e-6 * contact_squares(m, d, -HUGE_VAL, HUGE_VAL), 10.0);
    return 1.25 * (x1 - x0) / dt - 0.1 * c2 - impact + 5.0;
  }
  if (task == "inverted_pendulum") return 1.0;
  throw std::logic_error("test: no reward for task " + task);
}

// The observation layout of tasks.md, from mjData.
std::vector<double> expected_observation(const std::string& task, const mjModel* m, const mjData* d) {
  std::vector<double> obs;
  auto positions = [&](int skip) {
    for (int i = skip; i < m->nq; ++i) obs.push_back(d->qpos[i]);
  };
  auto velocities = [&](double limit) {
    for (int i = 0; i < m->nv; ++i) obs.push_back(limit > 0 ? clip(d->qvel[i], -limit, limit) : d->qvel[i]);
  };
  auto rows = [&](const mjtNum* v, int n, double lo, double hi) {
    for (int i = 0; i < n; ++i) obs.push_back(clip(v[i], lo, hi));
  };
  if (task == "walker2d" || task == "hopper") {
    positions(1);
    velocities(10.0);
  } else if (task == "half_cheetah") {
    positions(1);
    velocities(0.0);
  } else if (task == "ant") {
    positions(2);
    velocities(0.0);
    rows(d->cfrc_ext, 6 * m->nbody, -1.0, 1.0);
  } else if (task == "humanoid") {
    positions(2);
    velocities(0.0);
    rows(d->cinert, 10 * m->nbody, -HUGE_VAL, HUGE_VAL);
    rows(d->cvel, 6 * m->nbody, -HUGE_VAL, HUGE_VAL);
    rows(d->qfrc_actuator, m->nv, -HUGE_VAL, HUGE_VAL);
    rows(d->cfrc_ext, 6 * m->nbody, -HUGE_VAL, HUGE_VAL);
  } else if (task == "inverted_pendulum") {
    positions(0);
    velocities(0.0);
  }
  return obs;
}

void expect_close(double actual, double expected, const std::string& what) {
  const double tol = 1e-9 * std::max(1.0, std::abs(expected));
  EXPECT_NEAR(actual, expected, tol) << what;
}

std::vector<double> qpos_of(const MujocoTask& t) {
  return std::vector<double>(t.data()->qpos, t.data()->qpos + t.model()->nq);
}
std::vector<double> qvel_of(const MujocoTask& t) {
  return std::vector<double>(t.data()->qvel, t.data()->qvel + t.model()->nv);
}
std::vector<double> qpos0_of(const MujocoTask& t) {
  return std::vector<double>(t.model()->qpos0, t.model()->qpos0 + t.model()->nq);
}

std::vector<double> random_action(std::mt19937_64& gen, int n) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> a(n);
  for (auto& x : a) x = u(gen);
  return a;
}

// A fixed, non-zero action: 0.7, -0.4, 0.1, 0.7, ...
std::vector<double> fixed_action(int n) {
  static const double pattern[] = {0.7, -0.4, 0.1};
  std::vector<double> a(n);
  for (int i = 0; i < n; ++i) a[i] = pattern[i % 3];
  return a;
}

std::string param_name(const ::testing::TestParamInfo<std::string>& info) { return info.param; }

class PerTask : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    task_ = make_task(GetParam());
    ASSERT_NE(task_, nullptr);
  }
  const TaskFigures& fig() const { return figures_of(GetParam()); }
  std::unique_ptr<MujocoTask> task_;
};

INSTANTIATE_TEST_SUITE_P(AllTasks, PerTask, ::testing::ValuesIn(figure_names()), param_name);

// ---------------------------------------------------------------------------
// Figures
// ---------------------------------------------------------------------------

TEST_P(PerTask, FiguresMatchTasksMd) {
  const EnvironmentInfo& info = task_->info();
  EXPECT_EQ(info.name, GetParam());
  EXPECT_EQ(info.obs_dim, fig().obs_dim);
  EXPECT_EQ(info.act_dim, fig().act_dim);
  EXPECT_NEAR(info.dt, fig().dt, 1e-12);
  EXPECT_NEAR(info.dt, task_->model()->opt.timestep * task_->frame_skip(), 1e-15);
  EXPECT_EQ(info.episode_limit, kEpisodeLimit);
  EXPECT_EQ(task_->model()->nu, fig().act_dim);
  EXPECT_EQ(static_cast<int>(task_->reset(1).size()), fig().obs_dim);
  EXPECT_EQ(static_cast<int>(task_->observation().size()), fig().obs_dim);
}

TEST_P(PerTask, JointAndActuatorNamesMatchTheModel) {
  const EnvironmentInfo& info = task_->info();
  const mjModel* m = task_->model();
  ASSERT_EQ(static_cast<int>(info.joint_names.size()), m->njnt);
  ASSERT_EQ(static_cast<int>(info.actuator_names.size()), m->nu);
  ASSERT_GT(m->njnt, 0);
  for (int j = 0; j < m->njnt; ++j) {
    EXPECT_FALSE(info.joint_names[j].empty()) << "joint " << j;
    const char* name = mj_id2name(m, mjOBJ_JOINT, j);
    ASSERT_NE(name, nullptr) << "joint " << j << " is unnamed in the model";
    EXPECT_EQ(info.joint_names[j], name) << "joint " << j;
  }
  // actuators: the model's name where it has one (Gym's ant motors are
  // unnamed: then any non-empty name that no other actuator has)
  for (int i = 0; i < m->nu; ++i) {
    EXPECT_FALSE(info.actuator_names[i].empty()) << "actuator " << i;
    const char* name = mj_id2name(m, mjOBJ_ACTUATOR, i);
    if (name != nullptr) {
      EXPECT_EQ(info.actuator_names[i], name) << "actuator " << i;
    }
    for (int j = 0; j < i; ++j) EXPECT_NE(info.actuator_names[i], info.actuator_names[j]) << i << " " << j;
  }
  if (GetParam() != "ant") {
    for (int i = 0; i < m->nu; ++i) EXPECT_NE(mj_id2name(m, mjOBJ_ACTUATOR, i), nullptr) << "actuator " << i;
  }
}

TEST_P(PerTask, ControlRangesMatchTheModel) {
  const EnvironmentInfo& info = task_->info();
  const mjModel* m = task_->model();
  ASSERT_EQ(static_cast<int>(info.ctrl_low.size()), m->nu);
  ASSERT_EQ(static_cast<int>(info.ctrl_high.size()), m->nu);
  for (int i = 0; i < m->nu; ++i) {
    ASSERT_TRUE(m->actuator_ctrllimited[i]) << "actuator " << i;
    EXPECT_EQ(info.ctrl_low[i], m->actuator_ctrlrange[2 * i]) << "actuator " << i;
    EXPECT_EQ(info.ctrl_high[i], m->actuator_ctrlrange[2 * i + 1]) << "actuator " << i;
  }
}

// ---------------------------------------------------------------------------
// Observation
// ---------------------------------------------------------------------------

TEST_P(PerTask, ObservationIsTheLayoutOfTasksMd) {
  const std::string name = GetParam();
  std::mt19937_64 gen(11);
  const std::vector<double>& first = task_->reset(5);
  EXPECT_EQ(first, expected_observation(name, task_->model(), task_->data())) << "after reset";
  for (int k = 0; k < 20; ++k) {
    const StepResult r = task_->step(random_action(gen, fig().act_dim));
    EXPECT_EQ(task_->observation(), expected_observation(name, task_->model(), task_->data())) << "after step " << k;
    if (r.done()) task_->reset(100 + k);
  }
  // fast states, where the planar robots' velocity clip at +-10 applies
  const mjModel* m = task_->model();
  std::vector<double> q = qpos0_of(*task_), v(m->nv);
  for (int i = 0; i < m->nv; ++i) v[i] = (i % 2 == 0 ? 1 : -1) * (30.0 + i);
  task_->set_state(q, v);
  const std::vector<double> expected = expected_observation(name, m, task_->data());
  EXPECT_EQ(task_->observation(), expected) << "after set_state with fast velocities";
  if (name == "walker2d" || name == "hopper") {
    const int first_velocity = m->nq - 1;
    EXPECT_EQ(task_->observation()[first_velocity], 10.0);
    EXPECT_EQ(task_->observation()[first_velocity + 1], -10.0);
  }
}

// After set_state the kinematics and contact forces are those of the new
// state: the observation equals one computed from a fresh mjData put into
// that state with mj_forward + mj_rnePostConstraint (cfrc_ext included).
TEST_P(PerTask, SetStateRecomputesTheObservation) {
  const std::string name = GetParam();
  const mjModel* m = task_->model();
  const bool contact_task = name == "ant" || name == "humanoid";
  std::mt19937_64 gen(3);
  task_->reset(8);
  // step until a state with ground contact (for the tasks that observe it)
  for (int k = 0; k < 200; ++k) {
    if (task_->step(random_action(gen, fig().act_dim)).done()) task_->reset(k);
    const std::vector<double> q = qpos_of(*task_), v = qvel_of(*task_);
    MjDataPtr fresh(mj_makeData(m));
    mju_copy(fresh->qpos, q.data(), m->nq);
    mju_copy(fresh->qvel, v.data(), m->nv);
    mju_copy(fresh->ctrl, task_->data()->ctrl, m->nu);
    // the constraint solver starts from the warm start: the same one, so
    // that the contact forces come out bit-identical
    mju_copy(fresh->qacc_warmstart, task_->data()->qacc_warmstart, m->nv);
    mj_forward(m, fresh.get());
    mj_rnePostConstraint(m, fresh.get());
    double contact = 0;
    for (int i = 0; i < 6 * m->nbody; ++i) contact += std::abs(fresh->cfrc_ext[i]);
    if (k < 10 || (contact_task && contact == 0)) continue;
    task_->set_state(q, v);
    EXPECT_EQ(task_->observation(), expected_observation(name, m, fresh.get())) << "after " << k + 1 << " steps";
    return;
  }
  FAIL() << "no state with ground contact in 200 steps";
}

// ---------------------------------------------------------------------------
// Reward
// ---------------------------------------------------------------------------

TEST_P(PerTask, RewardIsTheFormulaOfTasksMd) {
  const std::string name = GetParam();
  const mjModel* m = task_->model();
  const mjData* d = task_->data();
  std::mt19937_64 gen(2024);
  task_->reset(3);
  int checked = 0;
  double contact_seen = 0;  // the contact term must have been exercised
  for (int k = 0; k < 40; ++k) {
    const std::vector<double> a = k == 0 ? fixed_action(fig().act_dim) : random_action(gen, fig().act_dim);
    const double x0 = progress_of(name, m, d);
    const StepResult r = task_->step(a);
    const double x1 = progress_of(name, m, d);
    ASSERT_GT(ctrl_squares(m, d), 0.0) << "step " << k;
    expect_close(r.reward, expected_reward(name, m, d, x0, x1), name + " step " + std::to_string(k));
    contact_seen += contact_squares(m, d, -HUGE_VAL, HUGE_VAL);
    ++checked;
    if (r.done()) task_->reset(50 + k);
  }
  EXPECT_EQ(checked, 40);
  if (name == "ant" || name == "humanoid") {
    EXPECT_GT(contact_seen, 0.0) << "no contact forces in 40 steps";
  }
}

// ---------------------------------------------------------------------------
// Termination
// ---------------------------------------------------------------------------

// Puts the task into (qpos, qvel) and expects terminal_state(). Used for
// states on or just beyond a bound, where one step of physics may carry the
// state back inside (a robot below the height bound is pushed up by the
// ground contact), so only the state check is exact there.
void expect_terminal_state(MujocoTask& task, const std::vector<double>& qpos, const std::vector<double>& qvel,
                           const std::string& what) {
  SCOPED_TRACE(task.info().name + ": " + what);
  task.reset(9);
  task.set_state(qpos, qvel);
  EXPECT_TRUE(task.terminal_state());
  EXPECT_FALSE(task.episode_over());  // set_state does not end the episode
}

// Puts the task into (qpos, qvel), clearly beyond a bound; expects
// terminal_state(), then one step that ends in a terminal state and reports
// terminal (not truncated) with the reward of tasks.md, healthy bonus
// included; stepping on throws std::logic_error.
void expect_terminates(MujocoTask& task, const std::vector<double>& qpos, const std::vector<double>& qvel,
                       const std::string& what) {
  SCOPED_TRACE(task.info().name + ": " + what);
  const std::string name = task.info().name;
  task.reset(9);
  task.set_state(qpos, qvel);
  EXPECT_TRUE(task.terminal_state());
  const mjModel* m = task.model();
  const mjData* d = task.data();
  const double x0 = progress_of(name, m, d);
  const StepResult r = task.step(std::vector<double>(m->nu, 0.1));
  const double x1 = progress_of(name, m, d);
  ASSERT_TRUE(task.terminal_state()) << "test premise: the state after the step is still beyond the bound";
  EXPECT_TRUE(r.terminal);
  EXPECT_FALSE(r.truncated);
  EXPECT_TRUE(r.done());
  EXPECT_TRUE(task.episode_over());
  const double bonus = healthy_bonus(name);
  ASSERT_GT(bonus, 0.0);
  const double expected = expected_reward(name, m, d, x0, x1);
  expect_close(r.reward, expected, "terminating step's reward");
  // the bonus is in it: the reward is not the formula without the bonus
  EXPECT_GT(std::abs(r.reward - (expected - bonus)), 0.5 * bonus) << "reward " << r.reward;
  EXPECT_THROW(task.step(std::vector<double>(m->nu, 0.0)), std::logic_error);
}

void expect_not_terminal(MujocoTask& task, const std::vector<double>& qpos, const std::vector<double>& qvel,
                         const std::string& what) {
  SCOPED_TRACE(task.info().name + ": " + what);
  task.reset(9);
  task.set_state(qpos, qvel);
  EXPECT_FALSE(task.terminal_state());
  EXPECT_FALSE(task.episode_over());
}

TEST_P(PerTask, ResetStateIsNotTerminal) {
  task_->reset(4);
  EXPECT_FALSE(task_->terminal_state());
  EXPECT_FALSE(task_->episode_over());
  EXPECT_EQ(task_->steps(), 0);
  const StepResult r = task_->step(std::vector<double>(fig().act_dim, 0.0));
  EXPECT_FALSE(r.terminal);
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(task_->steps(), 1);
  // the exact initial state (no noise) too
  task_->set_state(qpos0_of(*task_), std::vector<double>(task_->model()->nv, 0.0));
  EXPECT_FALSE(task_->terminal_state());
}

class Termination : public ::testing::Test {
 protected:
  std::unique_ptr<MujocoTask> load(const std::string& name) {
    auto t = make_task(name);
    q0_ = qpos0_of(*t);
    v0_.assign(t->model()->nv, 0.0);
    return t;
  }
  std::vector<double> q(int i, double value) const {
    auto p = q0_;
    p[i] = value;
    return p;
  }
  std::vector<double> v(int i, double value) const {
    auto p = v0_;
    p[i] = value;
    return p;
  }
  std::vector<double> q0_, v0_;
};

TEST_F(Termination, Walker2d) {
  auto t = load("walker2d");
  ASSERT_DOUBLE_EQ(q0_[1], 1.25);
  // healthy iff 0.8 < height < 2 and -1 < angle < 1
  expect_terminal_state(*t, q(1, 0.8), v0_, "height 0.8");
  expect_terminal_state(*t, q(1, 0.79), v0_, "height 0.79");
  expect_terminal_state(*t, q(1, 2.0), v0_, "height 2.0");
  expect_terminal_state(*t, q(2, 1.0), v0_, "angle 1.0");
  expect_terminal_state(*t, q(2, -1.0), v0_, "angle -1.0");
  expect_terminates(*t, q(1, 0.6), v0_, "height 0.6");
  expect_terminates(*t, q(1, 2.01), v0_, "height 2.01");
  expect_terminates(*t, q(1, 2.5), v0_, "height 2.5");
  expect_terminates(*t, q(2, 1.01), v0_, "angle 1.01");
  expect_terminates(*t, q(2, -1.01), v0_, "angle -1.01");
  expect_not_terminal(*t, q(1, 0.81), v0_, "height 0.81");
  expect_not_terminal(*t, q(1, 1.99), v0_, "height 1.99");
  expect_not_terminal(*t, q(2, 0.99), v0_, "angle 0.99");
  expect_not_terminal(*t, q(2, -0.99), v0_, "angle -0.99");
}

TEST_F(Termination, Hopper) {
  auto t = load("hopper");
  ASSERT_DOUBLE_EQ(q0_[1], 1.25);
  // healthy iff finite, |qpos[2:], qvel| < 100, height > 0.7, |angle| < 0.2
  expect_terminal_state(*t, q(1, 0.7), v0_, "height 0.7");
  expect_terminal_state(*t, q(2, 0.2), v0_, "angle 0.2");
  expect_terminal_state(*t, q(2, -0.2), v0_, "angle -0.2");
  for (int i = 0; i < 6; ++i) {
    expect_terminal_state(*t, q0_, v(i, 100.0), "qvel[" + std::to_string(i) + "] 100");
    expect_terminal_state(*t, q0_, v(i, -100.0), "qvel[" + std::to_string(i) + "] -100");
  }
  expect_terminates(*t, q(1, 0.6), v0_, "height 0.6");
  expect_terminates(*t, q(2, 0.21), v0_, "angle 0.21");
  expect_terminates(*t, q(2, -0.21), v0_, "angle -0.21");
  expect_terminates(*t, q0_, v(0, -150.0), "qvel[0] -150");
  expect_terminates(*t, q0_, v(1, 150.0), "qvel[1] 150");
  expect_terminates(*t, q0_, v(5, 150.0), "qvel[5] 150");
  expect_not_terminal(*t, q(1, 0.71), v0_, "height 0.71");
  expect_not_terminal(*t, q(2, 0.19), v0_, "angle 0.19");
  expect_not_terminal(*t, q(2, -0.19), v0_, "angle -0.19");
  for (int i = 0; i < 6; ++i) {
    expect_not_terminal(*t, q0_, v(i, 99.0), "qvel[" + std::to_string(i) + "] 99");
    expect_not_terminal(*t, q0_, v(i, -99.0), "qvel[" + std::to_string(i) + "] -99");
  }
}

// A NaN in qpos: terminal_state() sees it. (The step is a separate test.)
TEST_F(Termination, HopperNanStateIsTerminal) {
  auto t = load("hopper");
  t->reset(9);
  t->set_state(q(3, std::numeric_limits<double>::quiet_NaN()), v0_);
  EXPECT_TRUE(t->terminal_state());
  t->set_state(q0_, v(2, std::numeric_limits<double>::quiet_NaN()));
  EXPECT_TRUE(t->terminal_state());
}

// The step from a NaN qpos must end the episode as terminal (tasks.md:
// "terminal unless all of state is finite"). FAILS at present: mj_step's
// mj_checkPos finds the NaN, warns and calls mj_resetData, so the task's
// post-step check sees the finite initial state; the episode goes on from
// qpos0 with data->time reset, and the step's reward pays for the jump of x
// back to 0 (here x = 5 -> 0: about -624).
std::string g_mujoco_warnings;  // what MuJoCo warned about, while captured

// Routes MuJoCo's warnings into g_mujoco_warnings for the scope (instead of
// stdout and MUJOCO_LOG.TXT in the working directory).
class CaptureMujocoWarnings {
 public:
  CaptureMujocoWarnings() : previous_(mju_user_warning) {
    g_mujoco_warnings.clear();
    mju_user_warning = [](const char* msg) { g_mujoco_warnings += msg; };
  }
  ~CaptureMujocoWarnings() { mju_user_warning = previous_; }

 private:
  void (*previous_)(const char*);
};

TEST_F(Termination, HopperStepFromNanQposReportsTerminal) {
  CaptureMujocoWarnings capture;
  auto t = load("hopper");
  t->reset(9);
  auto bad = q(3, std::numeric_limits<double>::quiet_NaN());
  bad[0] = 5.0;
  t->set_state(bad, v0_);
  ASSERT_TRUE(t->terminal_state());
  const StepResult r = t->step(std::vector<double>(3, 0.1));
  EXPECT_TRUE(r.terminal) << "MuJoCo reset the diverged state inside mj_step (bad-qpos warnings: "
                          << t->data()->warning[mjWARN_BADQPOS].number << "; time now " << t->data()->time
                          << ", qpos[0] now " << t->data()->qpos[0] << ", reward " << r.reward
                          << ") and the episode went on. MuJoCo: " << g_mujoco_warnings;
  EXPECT_FALSE(r.truncated);
}

TEST_F(Termination, Ant) {
  auto t = load("ant");
  ASSERT_DOUBLE_EQ(q0_[2], 0.75);
  // healthy iff finite and 0.2 <= torso z <= 1
  expect_terminal_state(*t, q(2, 0.19), v0_, "torso z 0.19");
  expect_terminal_state(*t, q(2, 1.01), v0_, "torso z 1.01");
  // below 0.2 the ground pushes the torso back up within one step unless it
  // comes down fast
  auto down = v(2, -50.0);
  expect_terminates(*t, q(2, 0.1), down, "torso z 0.1 falling at 50 m/s");
  expect_terminates(*t, q(2, 1.01), v0_, "torso z 1.01");
  expect_terminates(*t, q(2, 1.5), v0_, "torso z 1.5");
  expect_not_terminal(*t, q(2, 0.2), v0_, "torso z 0.2");
  expect_not_terminal(*t, q(2, 0.21), v0_, "torso z 0.21");
  expect_not_terminal(*t, q(2, 0.99), v0_, "torso z 0.99");
  expect_not_terminal(*t, q(2, 1.0), v0_, "torso z 1.0");
  // a non-finite state is terminal
  expect_terminal_state(*t, q0_, v(0, std::numeric_limits<double>::infinity()), "qvel[0] inf");
}

TEST_F(Termination, Humanoid) {
  auto t = load("humanoid");
  ASSERT_DOUBLE_EQ(q0_[2], 1.4);
  // terminal iff z < 1 or z > 2
  expect_terminal_state(*t, q(2, 0.99), v0_, "z 0.99");
  expect_terminal_state(*t, q(2, 2.01), v0_, "z 2.01");
  expect_terminates(*t, q(2, 0.9), v0_, "z 0.9");
  expect_terminates(*t, q(2, 0.5), v0_, "z 0.5");
  expect_terminates(*t, q(2, 2.01), v0_, "z 2.01");
  expect_not_terminal(*t, q(2, 1.01), v0_, "z 1.01");
  expect_not_terminal(*t, q(2, 1.99), v0_, "z 1.99");
  expect_not_terminal(*t, q(2, 1.0), v0_, "z 1.0");
  expect_not_terminal(*t, q(2, 2.0), v0_, "z 2.0");
}

TEST_F(Termination, InvertedPendulum) {
  auto t = load("inverted_pendulum");
  // terminal iff not finite or |qpos[1]| > 0.2
  expect_terminates(*t, q(1, 0.21), v0_, "pole 0.21");
  expect_terminates(*t, q(1, -0.21), v0_, "pole -0.21");
  expect_terminates(*t, q(1, 0.5), v0_, "pole 0.5");
  expect_not_terminal(*t, q(1, 0.19), v0_, "pole 0.19");
  expect_not_terminal(*t, q(1, -0.19), v0_, "pole -0.19");
  expect_not_terminal(*t, q(1, 0.2), v0_, "pole 0.2");
  expect_not_terminal(*t, q(1, -0.2), v0_, "pole -0.2");
  expect_terminal_state(*t, q(0, std::numeric_limits<double>::quiet_NaN()), v0_, "qpos[0] NaN");
}

TEST_F(Termination, HalfCheetahNever) {
  auto t = load("half_cheetah");
  // upside down, far below and above the ground, very fast: never terminal
  const std::vector<std::vector<double>> states = {q(2, 3.1), q(1, -0.5), q(1, 3.0), q(2, -2.0)};
  for (const auto& s : states) {
    t->reset(9);
    t->set_state(s, v(0, 50.0));
    EXPECT_FALSE(t->terminal_state());
    const StepResult r = t->step(std::vector<double>(6, 1.0));
    EXPECT_FALSE(r.terminal);
    EXPECT_FALSE(r.truncated);
  }
  // nor over a whole episode of random actions
  std::mt19937_64 gen(5);
  t->reset(10);
  StepResult r;
  for (int k = 0; k < kEpisodeLimit; ++k) {
    r = t->step(random_action(gen, 6));
    ASSERT_FALSE(r.terminal) << "step " << k + 1;
    if (k + 1 < kEpisodeLimit) {
      ASSERT_FALSE(r.truncated) << "step " << k + 1;
    }
  }
  EXPECT_TRUE(r.truncated);
}

// ---------------------------------------------------------------------------
// Reset
// ---------------------------------------------------------------------------

struct Moments {
  double mean = 0, std = 0, max_abs = 0, n = 0;
};
Moments moments(const std::vector<double>& x) {
  Moments s;
  s.n = static_cast<double>(x.size());
  for (double v : x) {
    s.mean += v;
    s.max_abs = std::max(s.max_abs, std::abs(v));
  }
  s.mean /= s.n;
  for (double v : x) s.std += sq(v - s.mean);
  s.std = std::sqrt(s.std / (s.n - 1));
  return s;
}

void expect_uniform(const std::vector<double>& x, double scale, const std::string& what) {
  SCOPED_TRACE(what);
  const Moments s = moments(x);
  EXPECT_LE(s.max_abs, scale);
  EXPECT_GT(s.max_abs, 0.9 * scale);          // the whole interval is used
  EXPECT_NEAR(s.std, scale / std::sqrt(3.0), 0.1 * scale / std::sqrt(3.0));
  EXPECT_NEAR(s.mean, 0.0, 0.1 * scale);
}

TEST_P(PerTask, ResetNoiseAroundTheInitialState) {
  const mjModel* m = task_->model();
  const std::vector<double> q0 = qpos0_of(*task_);
  std::vector<double> dq, dv;
  const int seeds = 500;
  // The free joint's quaternion (Ant, Humanoid) gets the noise too, and
  // MuJoCo's mj_forward then normalises it in qpos (Gym: the same), so its
  // entries are checked for unit norm and a looser bound instead.
  std::vector<bool> quaternion(m->nq, false);
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] == mjJNT_FREE)
      for (int k = 3; k < 7; ++k) quaternion[m->jnt_qposadr[j] + k] = true;
    if (m->jnt_type[j] == mjJNT_BALL)
      for (int k = 0; k < 4; ++k) quaternion[m->jnt_qposadr[j] + k] = true;
  }
  const double qs = fig().qpos_noise;
  for (int seed = 0; seed < seeds; ++seed) {
    task_->reset(seed);
    EXPECT_EQ(task_->steps(), 0);
    double norm2 = 0;
    for (int i = 0; i < m->nq; ++i) {
      const double delta = task_->data()->qpos[i] - q0[i];
      if (quaternion[i]) {
        norm2 += sq(task_->data()->qpos[i]);
        EXPECT_LE(std::abs(delta), 2 * qs) << "quaternion qpos[" << i << "] seed " << seed;
      } else {
        dq.push_back(delta);
      }
    }
    if (norm2 > 0) {
      EXPECT_NEAR(norm2, 1.0, 1e-12) << "seed " << seed;
    }
    for (int i = 0; i < m->nv; ++i) dv.push_back(task_->data()->qvel[i]);
  }
  expect_uniform(dq, fig().qpos_noise, "qpos - qpos0");
  if (fig().qvel_kind == VelocityNoise::kUniform) {
    expect_uniform(dv, fig().qvel_noise, "qvel");
  } else {
    const Moments s = moments(dv);
    EXPECT_GT(s.max_abs, 0.0) << "qvel noise is zero";
    EXPECT_GT(s.max_abs, fig().qvel_noise) << "normal qvel noise never exceeds one sigma";  // unbounded
    EXPECT_NEAR(s.std, fig().qvel_noise, 0.01) << "qvel sample std over " << seeds << " seeds";
    EXPECT_NEAR(s.mean, 0.0, 0.01);
  }
  // every single reset is noisy, in every coordinate of qvel
  task_->reset(12345);
  for (int i = 0; i < m->nv; ++i) EXPECT_NE(task_->data()->qvel[i], 0.0) << "qvel[" << i << "]";
}

TEST_P(PerTask, ResetBySeed) {
  std::mt19937_64 gen(8);
  const std::vector<double> a = task_->reset(77);
  EXPECT_EQ(task_->observation(), a);
  for (int k = 0; k < 10; ++k)
    if (task_->step(random_action(gen, fig().act_dim)).done()) break;
  const std::vector<double> b = task_->reset(77);  // same seed after an episode
  EXPECT_EQ(a, b);
  EXPECT_EQ(task_->steps(), 0);
  auto other = make_task(GetParam());
  EXPECT_EQ(other->reset(77), a);  // same seed, another instance
  const std::vector<double> c = task_->reset(78);
  EXPECT_NE(a, c);
  EXPECT_NE(task_->reset(0), a);
  // neighbouring seeds all give different starts
  std::vector<std::vector<double>> starts;
  for (uint64_t seed = 0; seed < 16; ++seed) starts.push_back(task_->reset(seed));
  for (size_t i = 0; i < starts.size(); ++i)
    for (size_t j = 0; j < i; ++j) EXPECT_NE(starts[i], starts[j]) << "seeds " << i << " and " << j;
}

// ---------------------------------------------------------------------------
// Determinism
// ---------------------------------------------------------------------------

TEST_P(PerTask, SameSeedAndActionsGiveBitIdenticalTrajectories) {
  auto run = [&](MujocoTask& t) {
    std::vector<std::vector<double>> obs;
    std::vector<double> rewards;
    std::vector<int> ends;
    std::mt19937_64 gen(31);
    obs.push_back(t.reset(42));
    for (int k = 0; k < 100; ++k) {
      const StepResult r = t.step(random_action(gen, fig().act_dim));
      obs.push_back(t.observation());
      rewards.push_back(r.reward);
      if (r.done()) {
        ends.push_back(k);
        obs.push_back(t.reset(1000 + k));
      }
    }
    return std::make_tuple(obs, rewards, ends);
  };
  auto second = make_task(GetParam());
  const auto a = run(*task_);
  const auto b = run(*second);
  const auto c = run(*task_);  // the same instance again
  EXPECT_EQ(std::get<1>(a).size(), 100u);
  // vector<double> == compares element by element with ==: bit-identical for
  // finite values
  EXPECT_TRUE(std::get<0>(a) == std::get<0>(b));
  EXPECT_TRUE(std::get<1>(a) == std::get<1>(b));
  EXPECT_EQ(std::get<2>(a), std::get<2>(b));
  EXPECT_TRUE(std::get<0>(a) == std::get<0>(c));
  EXPECT_TRUE(std::get<1>(a) == std::get<1>(c));
  EXPECT_EQ(std::get<2>(a), std::get<2>(c));
}

// ---------------------------------------------------------------------------
// Truncation
// ---------------------------------------------------------------------------

TEST(Truncation, HalfCheetahAtExactlyTheEpisodeLimit) {
  auto t = make_task("half_cheetah");
  t->reset(1);
  const std::vector<double> zero(6, 0.0);
  for (int k = 1; k < kEpisodeLimit; ++k) {
    const StepResult r = t->step(zero);
    ASSERT_FALSE(r.truncated) << "step " << k;
    ASSERT_FALSE(r.terminal) << "step " << k;
  }
  EXPECT_EQ(t->steps(), kEpisodeLimit - 1);
  const StepResult last = t->step(zero);
  EXPECT_TRUE(last.truncated);
  EXPECT_FALSE(last.terminal);
  EXPECT_TRUE(last.done());
  EXPECT_EQ(t->steps(), kEpisodeLimit);
  EXPECT_TRUE(t->episode_over());
  const double time = t->data()->time;
  EXPECT_THROW(t->step(zero), std::logic_error);
  EXPECT_THROW(t->step(zero), std::logic_error);
  EXPECT_EQ(t->steps(), kEpisodeLimit);
  EXPECT_EQ(t->data()->time, time);
  t->reset(2);
  EXPECT_EQ(t->steps(), 0);
  EXPECT_FALSE(t->episode_over());
  EXPECT_FALSE(t->step(zero).done());
  EXPECT_EQ(t->steps(), 1);
}

TEST_P(PerTask, TruncatedAtAShortEpisodeLimit) {
  auto t = make_task(GetParam(), "", 5);
  EXPECT_EQ(t->info().episode_limit, 5);
  const std::vector<double> zero(fig().act_dim, 0.0);
  for (int episode = 0; episode < 2; ++episode) {
    t->reset(20 + episode);
    StepResult r;
    int k = 0;
    while (!r.done()) {
      r = t->step(zero);
      ++k;
      ASSERT_LE(k, 5);
      EXPECT_FALSE(r.terminal && r.truncated);
      if (r.terminal) {
        EXPECT_TRUE(t->terminal_state());
      }
    }
    if (!r.terminal) {
      EXPECT_TRUE(r.truncated);
      EXPECT_EQ(k, 5);
    } else {
      EXPECT_FALSE(r.truncated);
    }
    EXPECT_EQ(t->steps(), k);
    EXPECT_THROW(t->step(zero), std::logic_error);
  }
}

// An episode that ends in a terminal state on its last allowed step is
// terminal, not truncated (never both).
TEST(Truncation, TerminalOnTheLimitStepIsNotTruncated) {
  struct Case {
    const char* task;
    int index;
    double value;
  };
  for (const Case& c : {Case{"walker2d", 1, 0.6}, Case{"hopper", 1, 0.6}, Case{"humanoid", 2, 2.5},
                        Case{"ant", 2, 1.5}, Case{"inverted_pendulum", 1, 0.5}}) {
    SCOPED_TRACE(c.task);
    for (int limit : {1, 3}) {
      auto t = make_task(c.task, "", limit);
      t->reset(1);
      const std::vector<double> zero(t->info().act_dim, 0.0);
      for (int k = 1; k < limit; ++k) ASSERT_FALSE(t->step(zero).done()) << "step " << k;
      std::vector<double> q = qpos_of(*t);
      q[c.index] = c.value;
      t->set_state(q, qvel_of(*t));
      const StepResult r = t->step(zero);
      EXPECT_EQ(t->steps(), limit);
      EXPECT_TRUE(r.terminal);
      EXPECT_FALSE(r.truncated);
    }
  }
}

// ---------------------------------------------------------------------------
// Action scaling
// ---------------------------------------------------------------------------

std::vector<double> ctrl_after(MujocoTask& t, const std::vector<double>& action) {
  t.reset(6);
  t.step(action);
  return std::vector<double>(t.data()->ctrl, t.data()->ctrl + t.model()->nu);
}

TEST(ActionScaling, Humanoid) {
  auto t = make_task("humanoid");
  const int n = 17;
  auto all = [&](double value) { return std::vector<double>(n, value); };
  for (double c : ctrl_after(*t, all(1.0))) EXPECT_NEAR(c, 0.4, 1e-15);
  for (double c : ctrl_after(*t, all(-1.0))) EXPECT_NEAR(c, -0.4, 1e-15);
  for (double c : ctrl_after(*t, all(0.5))) EXPECT_NEAR(c, 0.2, 1e-15);
  for (double c : ctrl_after(*t, all(0.0))) EXPECT_NEAR(c, 0.0, 1e-15);
  for (double c : ctrl_after(*t, all(7.0))) EXPECT_EQ(c, 0.4);
  for (double c : ctrl_after(*t, all(-7.0))) EXPECT_EQ(c, -0.4);
  for (double c : ctrl_after(*t, all(1.0 + 1e-9))) EXPECT_EQ(c, 0.4);
}

TEST(ActionScaling, InvertedPendulum) {
  auto t = make_task("inverted_pendulum");
  EXPECT_NEAR(ctrl_after(*t, {1.0})[0], 3.0, 1e-15);
  EXPECT_NEAR(ctrl_after(*t, {-0.5})[0], -1.5, 1e-15);
  EXPECT_NEAR(ctrl_after(*t, {-1.0})[0], -3.0, 1e-15);
  EXPECT_NEAR(ctrl_after(*t, {0.25})[0], 0.75, 1e-15);
  EXPECT_EQ(ctrl_after(*t, {7.0})[0], 3.0);
  EXPECT_EQ(ctrl_after(*t, {-7.0})[0], -3.0);
}

TEST_P(PerTask, ActionMapsLinearlyOntoTheControlRangeAndClips) {
  const mjModel* m = task_->model();
  const int n = fig().act_dim;
  std::mt19937_64 gen(17);
  std::vector<double> a = random_action(gen, n);
  a[0] = 7.0;
  if (n > 1) a[n - 1] = -7.0;
  const std::vector<double> c = ctrl_after(*task_, a);
  for (int i = 0; i < n; ++i) {
    const double lo = m->actuator_ctrlrange[2 * i], hi = m->actuator_ctrlrange[2 * i + 1];
    const double ai = clip(a[i], -1.0, 1.0);
    EXPECT_NEAR(c[i], lo + (ai + 1.0) * 0.5 * (hi - lo), 1e-12) << "actuator " << i;
    EXPECT_GE(c[i], lo);
    EXPECT_LE(c[i], hi);
  }
  EXPECT_EQ(c[0], m->actuator_ctrlrange[1]);
  if (n > 1) {
    EXPECT_EQ(c[n - 1], m->actuator_ctrlrange[2 * (n - 1)]);
  }
}

// ---------------------------------------------------------------------------
// Bad input
// ---------------------------------------------------------------------------

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }
std::string lower(std::string s) {
  for (auto& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

// step(action) must throw std::invalid_argument whose what() contains every
// one of `parts` (case-insensitive), and leave the simulation as it was.
void expect_rejected(MujocoTask& t, const std::vector<double>& action, const std::vector<std::string>& parts,
                     const std::string& what) {
  SCOPED_TRACE(what);
  const int steps = t.steps();
  const double time = t.data()->time;
  const std::vector<double> qpos = qpos_of(t), qvel = qvel_of(t), obs = t.observation();
  const std::vector<double> ctrl(t.data()->ctrl, t.data()->ctrl + t.model()->nu);
  try {
    t.step(action);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    for (const auto& p : parts) EXPECT_TRUE(contains(lower(e.what()), lower(p))) << "what(): " << e.what() << "; missing '" << p << "'";
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
  EXPECT_EQ(t.steps(), steps);
  EXPECT_EQ(t.data()->time, time);
  EXPECT_EQ(qpos_of(t), qpos);
  EXPECT_EQ(qvel_of(t), qvel);
  EXPECT_EQ(t.observation(), obs);
  EXPECT_EQ(std::vector<double>(t.data()->ctrl, t.data()->ctrl + t.model()->nu), ctrl);
  EXPECT_FALSE(t.episode_over());
}

TEST_P(PerTask, BadActionsAreRejectedWithoutStepping) {
  const int n = fig().act_dim;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  task_->reset(2);
  task_->step(std::vector<double>(n, 0.2));
  task_->step(std::vector<double>(n, -0.2));
  ASSERT_FALSE(task_->episode_over());
  ASSERT_EQ(task_->steps(), 2);
  expect_rejected(*task_, std::vector<double>(n + 1, 0.0), {std::to_string(n + 1), std::to_string(n)}, "one too many");
  expect_rejected(*task_, std::vector<double>(n - 1, 0.0), {std::to_string(n - 1), std::to_string(n)}, "one too few");
  expect_rejected(*task_, {}, {"0", std::to_string(n)}, "empty");
  std::vector<double> a(n, 0.3);
  a[n - 1] = nan;
  expect_rejected(*task_, a, {"nan", "[" + std::to_string(n - 1) + "]", task_->info().actuator_names[n - 1]}, "NaN");
  a[n - 1] = inf;
  expect_rejected(*task_, a, {"inf", "[" + std::to_string(n - 1) + "]"}, "+Inf");
  a[n - 1] = 0.3;
  a[0] = -inf;
  expect_rejected(*task_, a, {"inf", "[0]"}, "-Inf");
  // still usable
  EXPECT_NO_THROW(task_->step(std::vector<double>(n, 0.0)));
  EXPECT_EQ(task_->steps(), 3);
}

TEST_P(PerTask, StepBeforeResetThrows) {
  const double time = task_->data()->time;
  EXPECT_THROW(task_->step(std::vector<double>(fig().act_dim, 0.0)), std::logic_error);
  EXPECT_EQ(task_->steps(), 0);
  EXPECT_EQ(task_->data()->time, time);
  task_->reset(1);
  EXPECT_NO_THROW(task_->step(std::vector<double>(fig().act_dim, 0.0)));
}

TEST(BadInput, StepAfterATerminalStepThrowsUntilReset) {
  for (const std::string name : {"walker2d", "hopper", "ant", "humanoid", "inverted_pendulum"}) {
    SCOPED_TRACE(name);
    auto t = make_task(name);
    const int n = t->info().act_dim;
    t->reset(1);
    std::vector<double> q = qpos0_of(*t), v(t->model()->nv, 0.0);
    if (name == "walker2d" || name == "hopper") q[1] = 0.3;
    if (name == "ant") q[2] = 3.0;
    if (name == "humanoid") q[2] = 3.0;
    if (name == "inverted_pendulum") q[1] = 0.5;
    t->set_state(q, v);
    const StepResult r = t->step(std::vector<double>(n, 0.0));
    ASSERT_TRUE(r.terminal);
    const int steps = t->steps();
    const double time = t->data()->time;
    EXPECT_THROW(t->step(std::vector<double>(n, 0.0)), std::logic_error);
    EXPECT_THROW(t->step(std::vector<double>(n, 0.5)), std::logic_error);
    EXPECT_EQ(t->steps(), steps);
    EXPECT_EQ(t->data()->time, time);
    t->reset(2);
    EXPECT_NO_THROW(t->step(std::vector<double>(n, 0.0)));
  }
}

// ---------------------------------------------------------------------------
// Registry
// ---------------------------------------------------------------------------

TEST(Registry, TaskNamesListTheSix) {
  EXPECT_EQ(task_names(), figure_names());
  for (const auto& name : task_names()) {
    auto t = make_task(name);
    ASSERT_NE(t, nullptr);
    EXPECT_EQ(t->info().name, name);
  }
}

TEST(Registry, UnknownTaskListsTheKnownNames) {
  try {
    make_task("nope");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_TRUE(contains(what, "nope")) << what;
    for (const auto& name : figure_names()) EXPECT_TRUE(contains(what, name)) << what << " lacks " << name;
  }
  EXPECT_THROW(default_model_path("nope"), std::invalid_argument);
}

TEST(Registry, MissingModelFileNamesThePath) {
  try {
    make_task("walker2d", "/nonexistent/file.xml");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(contains(e.what(), "/nonexistent/file.xml")) << e.what();
  }
}

TEST(Registry, ModelOfAnotherTaskDoesNotFit) {
  const std::string hopper = default_model_path("hopper");
  ASSERT_NO_THROW(make_task("hopper", hopper));
  try {
    make_task("walker2d", hopper);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(contains(e.what(), "walker2d")) << e.what();
  }
  EXPECT_THROW(make_task("humanoid", default_model_path("ant")), std::runtime_error);
}

// Sets an environment variable for the scope, restoring the old value.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    const char* old = std::getenv(name);
    had_ = old != nullptr;
    if (had_) old_ = old;
    setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (had_)
      setenv(name_, old_.c_str(), 1);
    else
      unsetenv(name_);
  }

 private:
  const char* name_;
  bool had_ = false;
  std::string old_;
};

TEST(Registry, ModelDirectoryFromTheEnvironment) {
  const char* before = std::getenv("OPAC_MODEL_DIR");
  const std::string before_value = before != nullptr ? before : "";
  const bool had_before = before != nullptr;
  const std::string shipped = default_model_path("walker2d");

  std::string tmpl = ::testing::TempDir() + "opac_test_tasks_XXXXXX";
  ASSERT_NE(mkdtemp(&tmpl[0]), nullptr) << tmpl;
  const std::string dir = tmpl;
  const std::string copy = dir + "/walker2d.xml";
  {
    std::ifstream in(shipped, std::ios::binary);
    ASSERT_TRUE(in.good()) << shipped;
    std::ofstream out(copy, std::ios::binary);
    out << in.rdbuf();
  }
  {
    ScopedEnv env("OPAC_MODEL_DIR", dir);
    EXPECT_EQ(model_directory(), dir);
    EXPECT_EQ(default_model_path("walker2d"), copy);
    auto t = make_task("walker2d");  // loads the copy
    EXPECT_EQ(t->info().obs_dim, 17);
    EXPECT_THROW(make_task("hopper"), std::runtime_error);  // not in dir
  }
  std::remove(copy.c_str());
  rmdir(dir.c_str());
  const char* after = std::getenv("OPAC_MODEL_DIR");
  EXPECT_EQ(after != nullptr, had_before);
  if (after != nullptr) {
    EXPECT_EQ(std::string(after), before_value);
  }
  EXPECT_EQ(default_model_path("walker2d"), shipped);
}

}  // namespace
}  // namespace opac
