#include "opac/deployment/robustness.hpp"

#include <atomic>
#include <exception>
#include <stdexcept>
#include <thread>

#include "opac/training/trainer.hpp"
#include "opac/sim/mujoco_task.hpp"

namespace opac {
namespace {

// The name of the spec's base body (what pushes act on), from the nominal task.
std::string base_body_name(const TaskSpec& spec) {
  MujocoTask nominal(spec);
  const char* name = mj_id2name(nominal.model(), mjOBJ_BODY, nominal.base_body());
  return name != nullptr ? name : "";
}

EvaluationResult evaluate_one(const TaskSpec& spec, const std::string& base, Policy policy, uint64_t run_seed,
                              const Perturbation& p, int episodes) {
  TaskOptions options;
  options.randomize = true;
  MujocoTask task(perturbed_spec(spec, p, base), options);
  if (task.info().obs_dim != policy.obs_dim() || task.info().act_dim != policy.act_dim()) {
    throw std::runtime_error("the policy takes " + std::to_string(policy.obs_dim()) + " observations and gives " +
                             std::to_string(policy.act_dim()) + " actions; the task has " +
                             std::to_string(task.info().obs_dim) + " and " + std::to_string(task.info().act_dim));
  }
  std::vector<double> returns, action;
  std::vector<int> lengths;
  for (int i = 0; i < episodes; ++i) {
    std::vector<double> obs = task.reset(evaluation_episode_seed(run_seed, i));
    double sum = 0;
    int steps = 0;
    for (;;) {
      policy.act(obs, action);
      const StepResult r = task.step(action);
      sum += r.reward;
      ++steps;
      if (r.done()) break;
      obs = task.observation();
    }
    returns.push_back(sum);
    lengths.push_back(steps);
  }
  return summarize_episodes(0, std::move(returns), std::move(lengths));
}

}  // namespace

std::vector<RobustnessRow> evaluate_robustness(const TaskSpec& spec, const Policy& policy, uint64_t run_seed,
                                               const std::vector<Perturbation>& grid, int episodes, int threads) {
  if (episodes < 1) throw std::invalid_argument("robustness: episodes must be at least 1");
  if (threads < 1) throw std::invalid_argument("robustness: threads must be at least 1");
  const std::string base = base_body_name(spec);
  std::vector<RobustnessRow> rows(grid.size());
  std::vector<std::exception_ptr> errors(grid.size());
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t k = next.fetch_add(1); k < grid.size(); k = next.fetch_add(1)) {
      try {
        rows[k] = {grid[k], evaluate_one(spec, base, policy, run_seed, grid[k], episodes)};
      } catch (...) {
        errors[k] = std::current_exception();
      }
    }
  };
  std::vector<std::thread> others;
  for (int t = 1; t < threads && static_cast<size_t>(t) < grid.size(); ++t) others.emplace_back(work);
  work();
  for (auto& t : others) t.join();
  for (size_t k = 0; k < grid.size(); ++k) {
    if (!errors[k]) continue;
    try {
      std::rethrow_exception(errors[k]);
    } catch (const std::exception& e) {
      throw std::runtime_error("robustness: " + grid[k].axis + " " + std::to_string(grid[k].value) + ": " + e.what());
    }
  }
  return rows;
}

}  // namespace opac
