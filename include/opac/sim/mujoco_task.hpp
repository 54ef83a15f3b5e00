// A benchmark task on a MuJoCo model: loading, action scaling, stepping with
// frame skip, reset noise, episode bookkeeping. The six tasks (tasks.hpp)
// add their observation, reward, termination and reset noise.
//
// One control step: ctrl = low + (clip(a, -1, 1) + 1) (high - low) / 2;
// mj_step frame_skip times; mj_rnePostConstraint so that cfrc_ext holds the
// real contact forces. Quantities read "after" the step are read from mjData
// as mj_step leaves it, as Gym does. A step in which MuJoCo had to reset a
// diverged (NaN or exploding) state ends the episode as terminal.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>
#include <vector>

#include "opac/sim/environment.hpp"
#include "opac/util/random.hpp"

namespace opac {

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

// Loads an MJCF file; throws std::runtime_error with MuJoCo's message.
std::unique_ptr<mjModel, MjModelDeleter> load_mujoco_model(const std::string& path);

class MujocoTask : public Environment {
 public:
  MujocoTask(const std::string& name, const std::string& model_path, int frame_skip, int obs_dim,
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

  std::unique_ptr<mjModel, MjModelDeleter> model_;
  std::unique_ptr<mjData, MjDataDeleter> data_;
  EnvironmentInfo info_;
  int frame_skip_;
  std::vector<double> obs_;
  Random rng_;
  int steps_ = 0;
  bool started_ = false;
  bool over_ = false;
};

}  // namespace opac
