// The trainer's evaluations (Trainer, trainer.hpp): the periodic ones and
// those asked for, run over the evaluation environments in parallel, and
// the value diagnostics that follow a periodic one.
#include <algorithm>
#include <atomic>
#include <exception>
#include <stdexcept>
#include <thread>

#include "opac/training/trainer.hpp"
#include "opac/util/finite.hpp"
#include "trainer_detail.hpp"

namespace opac {

using namespace trainer_detail;

Policy Trainer::evaluated_policy() const {
  return kept_policy_ ? *kept_policy_ : learner_.policy_snapshot();
}

bool Trainer::evaluation_due(int64_t step) const {
  if (config_.eval_interval <= 0 || step <= 0 || step % config_.eval_interval != 0) return false;
  std::lock_guard<std::mutex> lock(state_mutex_);
  return evaluations_.empty() || evaluations_.back().step != step;
}

void Trainer::periodic_evaluation(int64_t now) {
  std::unique_ptr<Policy> policy;
  std::unique_ptr<ValueProbe> probe;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    policy = std::make_unique<Policy>(evaluated_policy());
    if (config_.value_episodes > 0) probe = std::make_unique<ValueProbe>(learner_);
  }
  // A stop request abandons the evaluation (the next session runs it).
  std::optional<EvaluationResult> result;
  try {
    result = run_evaluation(*policy, config_.eval_episodes, now, &stop_);
  } catch (const DivergenceError& e) {
    std::lock_guard<std::mutex> lock(state_mutex_);
    mark_diverged(e.what());
    return;
  }
  if (!result) return;
  record_evaluation(*result);
  keep_if_best(*result);
  if (probe && !stop_.load()) record_values(measure_values_at(std::move(probe), now));
}

EvaluationResult Trainer::evaluate(int episodes) {
  if (episodes < 1) throw std::invalid_argument("evaluate: episodes must be at least 1, got " + std::to_string(episodes));
  std::unique_ptr<Policy> policy;
  int64_t at;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    policy = std::make_unique<Policy>(evaluated_policy());
    at = step_;
  }
  EvaluationResult result = *run_evaluation(*policy, episodes, at, nullptr);
  std::function<void(const EvaluationResult&)> callback;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    callback = evaluation_callback_;
  }
  if (callback) callback(result);
  return result;
}

std::optional<EvaluationResult> Trainer::run_evaluation(const Policy& policy, int episodes, int64_t step,
                                                       const std::atomic<bool>* abort) {
  std::lock_guard<std::mutex> lock(eval_mutex_);
  std::vector<double> returns(static_cast<size_t>(episodes));
  std::vector<int> lengths(static_cast<size_t>(episodes));
  // Each environment takes the next episode not taken, with a policy of its
  // own; an error or an abort in one cuts the others' episodes short.
  const int workers = std::min(static_cast<int>(eval_envs_.size()), episodes);
  std::atomic<int> next{0};
  std::atomic<bool> cut{false};
  std::vector<std::exception_ptr> errors(static_cast<size_t>(workers));
  auto work = [&](int w) {
    try {
      Policy own = policy;
      for (int i = next.fetch_add(1); i < episodes; i = next.fetch_add(1)) {
        // An episode the environment interrupted is run again from its seed,
        // so the protocol's episodes are always whole.
        const std::optional<std::pair<double, int>> episode = retry_interrupted(
            [&] { return run_evaluation_episode(*eval_envs_[static_cast<size_t>(w)], own, i, abort, cut); });
        if (!episode) {
          cut.store(true);
          return;
        }
        returns[static_cast<size_t>(i)] = episode->first;
        lengths[static_cast<size_t>(i)] = episode->second;
      }
    } catch (...) {
      errors[static_cast<size_t>(w)] = std::current_exception();
      cut.store(true);
    }
  };
  std::vector<std::thread> others;
  for (int w = 1; w < workers; ++w) others.emplace_back(work, w);
  work(0);
  for (auto& t : others) t.join();
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  if (cut.load()) return std::nullopt;
  EvaluationResult result = summarize_episodes(step, std::move(returns), std::move(lengths));
  result.wall_s = wall_seconds();
  return result;
}

std::optional<std::pair<double, int>> Trainer::run_evaluation_episode(Environment& env, Policy& policy, int i,
                                                                      const std::atomic<bool>* abort,
                                                                      const std::atomic<bool>& cut) {
  std::vector<double> obs = env.reset(eval_episode_seed(i));
  std::vector<double> action;
  double sum = 0;
  int steps = 0;
  for (;;) {
    if ((abort != nullptr && abort->load()) || cut.load()) return std::nullopt;
    policy.act(obs, action);
    if (first_non_finite(action.data(), action.size()) < action.size()) {
      throw DivergenceError("actor", "its evaluation action is not finite");
    }
    const StepResult r = env.step(action);
    sum += r.reward;
    ++steps;
    if (r.done()) return std::make_pair(sum, steps);
    obs = env.observation();
  }
}

void Trainer::record_evaluation(const EvaluationResult& result) {
  std::function<void(const EvaluationResult&)> callback;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    evaluations_.push_back(result);
    run_log_.evaluation(result);
    callback = evaluation_callback_;
  }
  if (callback) callback(result);
}

ValueRow Trainer::measure_values_at(std::unique_ptr<ValueProbe> probe, int64_t step) {
  std::vector<uint64_t> seeds;
  for (int i = 0; i < config_.value_episodes; ++i) seeds.push_back(value_episode_seed(i));
  // The policy's noise comes from a generator of its own, seeded by the step,
  // so the diagnostics never change the training run.
  const Random start(mix(config_.seed ^ kValueEpisodeTag, static_cast<uint64_t>(step) + kValueNoiseOffset));
  std::lock_guard<std::mutex> lock(eval_mutex_);
  return retry_interrupted([&] {
    Random rng = start;
    return probe->measure(step, *eval_envs_.front(), seeds, rng, config_.value_horizon);
  });
}

std::vector<ValueRow> Trainer::value_rows() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return value_rows_;
}

void Trainer::record_values(const ValueRow& row) {
  std::lock_guard<std::mutex> lock(state_mutex_);
  value_rows_.push_back(row);
  run_log_.values(row);
}

}  // namespace opac
