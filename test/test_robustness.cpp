// The policy to deploy (best.bin, src/training/trainer.cpp) and the robustness
// evaluation of a checkpoint (src/deployment/robustness.cpp,
// src/sim/perturbed_spec.cpp).
//
//   BestPolicy     best.bin holds the step of the highest periodic
//                  evaluation so far, is rewritten only when one beats it,
//                  and progress() reports it
//   Perturbations  each axis of the grid becomes the randomize terms (or
//                  noise) it names, with the spec's own taken out; bad
//                  values are refused
//   Robustness     the nominal row is the run's own evaluation of that
//                  policy, episode for episode; perturbations change it
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "core_test_support.hpp"
#include "opac/io/checkpoint_file.hpp"
#include "opac/deployment/policy_controller.hpp"
#include "opac/deployment/robustness.hpp"
#include "opac/training/run_state.hpp"
#include "opac/sim/mujoco_task.hpp"
#include "opac/sim/task_registry.hpp"
#include "trainer_rig.hpp"

namespace opac {
namespace {

using opac_test::contains;

TEST(BestPolicy, BestBinIsTheHighestEvaluationSoFar) {
  opac_test::TempDir dir;
  TrainerConfig config = opac_test::small_config(11);
  config.total_steps = 1200;
  config.eval_interval = 200;
  config.output_dir = dir.path();
  opac_test::Rig rig(config, opac_test::small_learner());
  EXPECT_FALSE(rig->progress().has_best);
  std::vector<int64_t> best_steps;  // best.bin's step after each evaluation
  for (int k = 0; k < 6; ++k) {
    rig->train(200);
    best_steps.push_back(summarize_run_state(read_checkpoint_file(rig->best_checkpoint_path())).state.step);
  }
  const std::vector<EvaluationResult> evals = rig->evaluations();
  ASSERT_EQ(evals.size(), 6u);
  for (size_t k = 0; k < evals.size(); ++k) {
    // The best of the first k + 1 evaluations (the earliest of ties).
    size_t best = 0;
    for (size_t i = 1; i <= k; ++i)
      if (evals[i].mean > evals[best].mean) best = i;
    EXPECT_EQ(best_steps[k], evals[best].step) << "after evaluation " << k;
  }
  const RunStateSummary s = summarize_run_state(read_checkpoint_file(rig->best_checkpoint_path()));
  EXPECT_FALSE(s.has_replay_buffer);
  ASSERT_FALSE(s.state.evaluations.empty());
  EXPECT_EQ(s.state.evaluations.back().step, s.state.step);
  const TrainerProgress p = rig->progress();
  ASSERT_TRUE(p.has_best);
  EXPECT_EQ(p.best_evaluation.step, s.state.step);
  EXPECT_EQ(p.best_checkpoint_step, s.state.step);
  EXPECT_TRUE(p.best_checkpoint_error.empty());
  EXPECT_FALSE(std::filesystem::exists(rig->best_checkpoint_path() + ".1"));  // one generation
}

TEST(BestPolicy, NoneWithoutAnOutputFolder) {
  TrainerConfig config = opac_test::small_config(11);
  config.total_steps = 400;
  opac_test::Rig rig(config, opac_test::small_learner());
  rig->train(0);
  EXPECT_TRUE(rig->progress().has_best);
  EXPECT_EQ(rig->progress().best_checkpoint_step, -1);
  EXPECT_FALSE(std::filesystem::exists(rig->best_checkpoint_path()));
}

TaskSpec randomized_hopper() {
  const TaskSpec hopper = find_task_spec("hopper");
  std::string text = hopper.text;
  const std::string obs = "  - {term: joint_positions, joints: all, exclude_root: [x]}";
  const auto at = text.find(obs);
  EXPECT_NE(at, std::string::npos);
  text.replace(at, obs.size(), "  - {term: joint_positions, joints: all, exclude_root: [x], noise: {normal: 0.3}}");
  text += "randomize:\n  - {term: body_mass, bodies: all, scale: [3, 3]}\n";
  return task_spec_from_text(text, hopper.file);
}

TEST(Perturbations, EachAxisIsItsTermsAndTheSpecsOwnAreTakenOut) {
  const TaskSpec spec = randomized_hopper();
  MujocoTask nominal(find_task_spec("hopper"));
  TaskOptions on;
  on.randomize = true;
  {
    MujocoTask t(perturbed_spec(spec, {"nominal", 0}, "torso"), on);
    t.reset(1);
    for (int b = 0; b < t.model()->nbody; ++b) EXPECT_EQ(t.model()->body_mass[b], nominal.model()->body_mass[b]);
    nominal.reset(1);
    EXPECT_EQ(t.observation(), nominal.observation());  // no noise left
    EXPECT_EQ(t.info().obs_dim, nominal.info().obs_dim);
  }
  {
    MujocoTask t(perturbed_spec(spec, {"mass", 1.25}, "torso"), on);
    t.reset(1);
    for (int b = 1; b < t.model()->nbody; ++b) EXPECT_EQ(t.model()->body_mass[b], 1.25 * nominal.model()->body_mass[b]);
  }
  {
    MujocoTask t(perturbed_spec(spec, {"friction", 0.5}, "torso"), on);
    t.reset(1);
    for (int g = 0; g < t.model()->ngeom; ++g) EXPECT_EQ(t.model()->geom_friction[3 * g], 0.5 * nominal.model()->geom_friction[3 * g]);
  }
  {
    MujocoTask t(perturbed_spec(spec, {"latency", 2}, "torso"), on);
    t.reset(1);
    EXPECT_EQ(t.action_latency(), 2);
  }
  {
    MujocoTask t(perturbed_spec(spec, {"noise", 0.05}, "torso"), on);
    nominal.reset(3);
    t.reset(3);
    const std::vector<double>& a = t.observation();
    const std::vector<double>& b = nominal.observation();
    size_t noisy = 0;
    for (size_t i = 0; i < a.size(); ++i) {
      noisy += a[i] != b[i];
      EXPECT_LT(std::abs(a[i] - b[i]), 0.05 * 6);
    }
    EXPECT_EQ(noisy, a.size());  // every term, velocities too
  }
  const TaskSpec pushed = perturbed_spec(spec, {"push", 1.0}, "torso");
  EXPECT_TRUE(contains(pushed.text, "push")) << pushed.text;
  EXPECT_TRUE(contains(pushed.text, "torso")) << pushed.text;
  EXPECT_THROW(perturbed_spec(spec, {"gravity", 1}, "torso"), std::invalid_argument);
  EXPECT_THROW(perturbed_spec(spec, {"mass", -1}, "torso"), std::invalid_argument);
  EXPECT_THROW(perturbed_spec(spec, {"latency", 1.5}, "torso"), std::invalid_argument);
  const std::vector<Perturbation> grid = default_robustness_grid();
  EXPECT_EQ(grid.front().axis, "nominal");
  for (const std::string& axis : perturbation_axes()) {
    EXPECT_TRUE(std::any_of(grid.begin(), grid.end(), [&](const Perturbation& p) { return p.axis == axis; })) << axis;
    EXPECT_FALSE(std::any_of(grid.begin(), grid.end(), [&](const Perturbation& p) {
      return p.axis == axis && p.value == nominal_value(axis);
    })) << axis << " repeats the nominal row";
  }
}

TEST(Robustness, TheNominalRowIsTheRunsOwnEvaluation) {
  opac_test::TempDir dir;
  TrainerConfig config = opac_test::small_config(5);
  config.total_steps = 400;
  config.output_dir = dir.path();
  opac_test::Rig rig(config, opac_test::small_learner());
  rig->train(0);
  const std::string best = rig->best_checkpoint_path();
  const RunState s = summarize_run_state(read_checkpoint_file(best)).state;
  CheckpointPolicy cp = read_checkpoint_policy(best);
  // The rig's episodes are 200 steps long; so are the evaluation's.
  std::string text = cp.spec.text;
  const auto at = text.find("episode_limit: 1000");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 19, "episode_limit: " + std::to_string(opac_test::kEpisodeLimit));
  const TaskSpec spec = task_spec_from_text(text, cp.spec.file);
  const std::vector<Perturbation> grid = {{"nominal", 0}, {"mass", 1.5}, {"latency", 3}};
  const auto rows = evaluate_robustness(spec, *cp.policy, config.seed, grid, config.eval_episodes, 2);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].result.returns, s.evaluations.back().returns);
  EXPECT_EQ(rows[1].perturbation.axis, "mass");
  EXPECT_NE(rows[1].result.returns, rows[0].result.returns);
  EXPECT_NE(rows[2].result.returns, rows[0].result.returns);
  // The same, again, on one thread.
  const auto again = evaluate_robustness(spec, *cp.policy, config.seed, grid, config.eval_episodes, 1);
  for (size_t k = 0; k < rows.size(); ++k) EXPECT_EQ(again[k].result.returns, rows[k].result.returns);
  EXPECT_THROW(evaluate_robustness(spec, *cp.policy, config.seed, grid, 0, 1), std::invalid_argument);
  EXPECT_THROW(evaluate_robustness(find_task_spec("hopper"), *cp.policy, config.seed, grid, 1, 1), std::runtime_error);
}

}  // namespace
}  // namespace opac
