// The six benchmark tasks of the paper, as Gym -v2 defines them
// (docs/tasks.md): observation, reward, termination, reset noise.
// `ctrl` below is the control in the actuators' units (the action mapped
// onto each control range); for every task but Humanoid that is the action.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "opac/sim/mujoco_task.hpp"

namespace opac {

constexpr int kDefaultEpisodeLimit = 1000;

// The two planar walkers share everything but their termination:
// obs qpos[1:] + clip(qvel, -10, 10); r = dx/dt + 1 - 1e-3 |ctrl|^2 with x =
// qpos[0]; reset qpos and qvel + U(+-0.005); frame skip 4.
class PlanarWalkerTask : public MujocoTask {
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
class HalfCheetahTask : public MujocoTask {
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
class AntTask : public MujocoTask {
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
class HumanoidTask : public MujocoTask {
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
class InvertedPendulumTask : public MujocoTask {
 public:
  explicit InvertedPendulumTask(const std::string& model_path, int episode_limit = kDefaultEpisodeLimit);
  bool terminal_state() const override;
  double progress_coordinate() const override;
  double reward(double x_before, double x_after) const override;

 protected:
  void apply_reset_noise(Random& rng) override;
  void write_observation(std::vector<double>& obs) const override;
};

}  // namespace opac
