// The six benchmark tasks as the task classes of src/sim defined them before
// the task specs replaced them (Gym -v2, docs/tasks.md), kept here as the
// reference the specs in config/tasks/ are held to, bit for bit
// (test_task_specs). ReferenceTask is the old MujocoTask base class.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>
#include <vector>

#include "opac/sim/environment.hpp"
#include "opac/sim/mujoco_task.hpp"
#include "opac/util/random.hpp"

namespace opac {
namespace gym_reference {




class ReferenceTask : public Environment {
 public:
  ReferenceTask(const std::string& name, const std::string& model_path, int frame_skip, int obs_dim,
             int episode_limit);

  const EnvironmentInfo& info() const override { return info_; }
  const std::vector<double>& reset(uint64_t seed) override;
  StepResult step(const std::vector<double>& action) override;
  const std::vector<double>& observation() const override { return obs_; }
  int steps() const override { return steps_; }

  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }
  int frame_skip() const { return frame_skip_; }
  bool episode_over() const { return over_; }

  // Puts the simulation into state (qpos, qvel), recomputes the kinematics
  // and the observation; the episode goes on (for tests and tools). Throws
  // on wrong lengths.
  void set_state(const std::vector<double>& qpos, const std::vector<double>& qvel);
  // Whether the current state is terminal for this task.
  virtual bool terminal_state() const = 0;
  // The coordinate whose velocity the reward pays for (qpos[0], torso x or
  // centre-of-mass x).
  virtual double progress_coordinate() const = 0;
  // The reward of a step that moved the progress coordinate from x_before
  // to x_after with the current ctrl, contact forces and state.
  virtual double reward(double x_before, double x_after) const = 0;

 protected:
  virtual void apply_reset_noise(Random& rng) = 0;
  virtual void write_observation(std::vector<double>& obs) const = 0;

  mjData* mutable_data() { return data_.get(); }
  double dt() const { return info_.dt; }
  // Adds U(-scale, scale) to each of qpos (or qvel), and N(0, scale^2).
  void add_uniform_noise(mjtNum* values, int n, double scale, Random& rng);
  void add_normal_noise(mjtNum* values, int n, double scale, Random& rng);
  // Sum of squares of the current ctrl vector.
  double control_cost_sum() const;

 private:
  void refresh_observation();
  // MuJoCo's count of bad-position, bad-velocity and bad-acceleration resets.
  int divergence_warnings() const;

  MjModelPtr model_;
  MjDataPtr data_;
  EnvironmentInfo info_;
  int frame_skip_;
  std::vector<double> obs_;
  Random rng_;
  int steps_ = 0;
  bool started_ = false;
  bool over_ = false;
};



constexpr int kDefaultEpisodeLimit = 1000;

// The two planar walkers share everything but their termination:
// obs qpos[1:] + clip(qvel, -10, 10); r = dx/dt + 1 - 1e-3 |ctrl|^2 with x =
// qpos[0]; reset qpos and qvel + U(+-0.005); frame skip 4.
class PlanarWalkerTask : public ReferenceTask {
 public:
  double progress_coordinate() const override;
  double reward(double x_before, double x_after) const override;

 protected:
  PlanarWalkerTask(const std::string& name, const std::string& model_path, int obs_dim, int episode_limit);
  void apply_reset_noise(Random& rng) override;
  void write_observation(std::vector<double>& obs) const override;
};

// Hopper: obs 5 + 6; terminal unless the state is finite, |state[2:]| < 100,
// height > 0.7 and |angle| < 0.2.
class HopperTask : public PlanarWalkerTask {
 public:
  explicit HopperTask(const std::string& model_path, int episode_limit = kDefaultEpisodeLimit);
  bool terminal_state() const override;
};

// Walker2d: obs 8 + 9; terminal unless 0.8 < height < 2 and -1 < angle < 1.
class Walker2dTask : public PlanarWalkerTask {
 public:
  explicit Walker2dTask(const std::string& model_path, int episode_limit = kDefaultEpisodeLimit);
  bool terminal_state() const override;
};

// HalfCheetah: obs qpos[1:] (8) + qvel (9); r = dx/dt - 0.1 |ctrl|^2;
// never terminal; reset qpos + U(+-0.1), qvel + 0.1 N(0, 1).
class HalfCheetahTask : public ReferenceTask {
 public:
  explicit HalfCheetahTask(const std::string& model_path, int episode_limit = kDefaultEpisodeLimit);
  bool terminal_state() const override;
  double progress_coordinate() const override;
  double reward(double x_before, double x_after) const override;

 protected:
  void apply_reset_noise(Random& rng) override;
  void write_observation(std::vector<double>& obs) const override;
};

// Ant: obs qpos[2:] (13) + qvel (14) + clip(cfrc_ext, -1, 1) of all 14
// bodies, world included as in Gym -v2 (84) = 111;
// r = d(torso x)/dt - 0.5 |ctrl|^2 - 0.5e-3 |clip(cfrc_ext, -1, 1)|^2 + 1;
// terminal unless the state is finite and 0.2 <= torso z <= 1;
// reset qpos + U(+-0.1), qvel + 0.1 N(0, 1).
class AntTask : public ReferenceTask {
 public:
  explicit AntTask(const std::string& model_path, int episode_limit = kDefaultEpisodeLimit);
  bool terminal_state() const override;
  double progress_coordinate() const override;
  double reward(double x_before, double x_after) const override;

 protected:
  void apply_reset_noise(Random& rng) override;
  void write_observation(std::vector<double>& obs) const override;

 private:
  int torso_ = -1;
};

// Humanoid: obs qpos[2:] (22) + qvel (23) + cinert (140) + cvel (84) +
// qfrc_actuator (23) + cfrc_ext (84), all bodies, world included as in Gym
// -v2 = 376; r = 1.25 d(c)/dt - 0.1 |ctrl|^2 - min(0.5e-6 |cfrc_ext|^2, 10)
// + 5 with c the x of the mass-weighted centre of the bodies (xipos);
// terminal if qpos[2] < 1 or qpos[2] > 2; reset U(+-0.01).
class HumanoidTask : public ReferenceTask {
 public:
  explicit HumanoidTask(const std::string& model_path, int episode_limit = kDefaultEpisodeLimit);
  bool terminal_state() const override;
  double progress_coordinate() const override;
  double reward(double x_before, double x_after) const override;

 protected:
  void apply_reset_noise(Random& rng) override;
  void write_observation(std::vector<double>& obs) const override;
};

// InvertedPendulum: obs qpos (2) + qvel (2); r = 1; terminal if the state
// is not finite or |pole angle qpos[1]| > 0.2; reset U(+-0.01).
class InvertedPendulumTask : public ReferenceTask {
 public:
  explicit InvertedPendulumTask(const std::string& model_path, int episode_limit = kDefaultEpisodeLimit);
  bool terminal_state() const override;
  double progress_coordinate() const override;
  double reward(double x_before, double x_after) const override;

 protected:
  void apply_reset_noise(Random& rng) override;
  void write_observation(std::vector<double>& obs) const override;
};


// A reference task by name with the shipped model.
std::unique_ptr<ReferenceTask> make_reference_task(const std::string& name);

}  // namespace gym_reference
}  // namespace opac
