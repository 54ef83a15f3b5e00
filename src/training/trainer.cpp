#include "opac/training/trainer.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <stdexcept>
#include <string>

#include "opac/training/run_defaults.hpp"
#include "opac/util/code_version.hpp"
#include "opac/util/finite.hpp"
#include "opac/util/printable.hpp"
#include "trainer_detail.hpp"

namespace opac {
namespace {

using namespace trainer_detail;

const TrainerConfig& validated(const TrainerConfig& c) {
  c.validate();
  return c;
}

// `eval_envs` when the trainer can use them with `train_env`; throws
// std::invalid_argument otherwise.
const std::vector<Environment*>& checked_eval_envs(const Environment& train_env,
                                                   const std::vector<Environment*>& eval_envs) {
  if (eval_envs.empty()) throw std::invalid_argument("Trainer: evaluation needs an environment");
  const EnvironmentInfo& a = train_env.info();
  for (size_t k = 0; k < eval_envs.size(); ++k) {
    const Environment* e = eval_envs[k];
    if (e == nullptr) throw std::invalid_argument("Trainer: evaluation environment " + std::to_string(k + 1) + " is null");
    if (e == &train_env) throw std::invalid_argument("Trainer: training and evaluation need two environments");
    if (std::find(eval_envs.begin(), eval_envs.begin() + k, e) != eval_envs.begin() + k) {
      throw std::invalid_argument("Trainer: evaluation environment " + std::to_string(k + 1) + " is given twice");
    }
    const EnvironmentInfo& b = e->info();
    if (a.name != b.name || a.obs_dim != b.obs_dim || a.act_dim != b.act_dim) {
      throw std::invalid_argument("Trainer: the evaluation environment (" + b.name +
                                  ") differs from the training one (" + a.name + ")");
    }
  }
  return eval_envs;
}

}  // namespace

const char* to_string(StopReason reason) {
  switch (reason) {
    case StopReason::kNone:
      return "none";
    case StopReason::kReachedTarget:
      return "reached target";
    case StopReason::kStopRequested:
      return "stop requested";
    case StopReason::kDiverged:
      return "diverged";
  }
  return "?";
}

// ---- Trainer ---------------------------------------------------------------
Trainer::Trainer(const TrainerConfig& config, const LearnerConfig& learner_config, Environment& train_env,
                 Environment& eval_env)
    : Trainer(config, learner_config, train_env, std::vector<Environment*>{&eval_env}) {}

Trainer::Trainer(const TrainerConfig& config, const LearnerConfig& learner_config, Environment& train_env,
                 const std::vector<Environment*>& eval_envs)
    : config_(validated(config)),
      train_env_(train_env),
      eval_envs_(checked_eval_envs(train_env, eval_envs)),
      learner_(fit_learner_config(learner_config, train_env.info(), config)),
      buffer_(make_replay_buffer(train_env.info().obs_dim, train_env.info().act_dim, config.replay_capacity,
                                 mix(config.seed, kReplayBufferTag), learner_.config())),
      rng_(mix(config.seed, kTrainerRngTag)) {
  const EnvironmentInfo& a = train_env.info();
  if (config_.task.empty()) config_.task = a.name;
  spec_hash_ = a.spec_hash;
  spec_file_ = a.spec_file;
  spec_text_ = a.spec_text;
  learning_starts_ = config_.random_steps;
  if (learner_.config().policy_checkpoints) checkpoint_rule_.emplace(learner_.config());
  obs_f_.resize(a.obs_dim);
  next_obs_f_.resize(a.obs_dim);
  action_f_.resize(a.act_dim);
  action_.resize(a.act_dim);
  session_start_ = std::chrono::steady_clock::now();
  last_report_ = session_start_;
}

Trainer::~Trainer() = default;

uint64_t Trainer::train_episode_seed(int64_t k) const {
  return mix(config_.seed, kTrainEpisodeTag + 2 * static_cast<uint64_t>(k));
}
uint64_t evaluation_episode_seed(uint64_t run_seed, int i) {
  return mix(run_seed ^ kEvalEpisodeTag, static_cast<uint64_t>(i));
}

uint64_t Trainer::eval_episode_seed(int i) const { return evaluation_episode_seed(config_.seed, i); }
uint64_t Trainer::value_episode_seed(int i) const { return mix(config_.seed ^ kValueEpisodeTag, static_cast<uint64_t>(i)); }

double Trainer::wall_seconds() const {
  return wall_offset_s_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - session_start_).count();
}

int64_t Trainer::step() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return step_;
}

std::vector<EvaluationResult> Trainer::evaluations() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return evaluations_;
}

void Trainer::set_progress_callback(std::function<void(const TrainerProgress&)> callback) {
  std::lock_guard<std::mutex> lock(state_mutex_);
  progress_callback_ = std::move(callback);
}

void Trainer::set_evaluation_callback(std::function<void(const EvaluationResult&)> callback) {
  std::lock_guard<std::mutex> lock(state_mutex_);
  evaluation_callback_ = std::move(callback);
}

int64_t Trainer::train(int64_t steps) {
  if (steps < 0) throw std::invalid_argument("train: steps must be >= 0 (0 = up to total_steps)");
  int64_t start;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    if (training_.load()) throw std::logic_error("a training run is already going on");
    if (diverged_) throw std::logic_error(divergence_ + "; load a checkpoint to go on");
    if (step_ >= config_.total_steps) {
      throw std::logic_error("training is complete: step " + std::to_string(step_) + " of total_steps " +
                             std::to_string(config_.total_steps));
    }
    start = step_;
    target_step_ = steps == 0 ? config_.total_steps : std::min(config_.total_steps, step_ + steps);
    training_.store(true);
    stop_reason_ = StopReason::kNone;
    last_report_ = std::chrono::steady_clock::now();
    last_report_step_ = step_;
    last_report_updates_ = updates_;
  }
  // Whatever ends this call, it is no longer training, and the stop request
  // it answered is used up.
  struct Done {
    std::atomic<bool>& training;
    std::atomic<bool>& stop;
    std::atomic<bool>& stop_at_episode_end;
    ~Done() {
      training.store(false);
      stop.store(false);
      stop_at_episode_end.store(false);
    }
  } done{training_, stop_, stop_at_episode_end_};
  open_logs();
  // A run resumed from a checkpoint taken before its step's evaluation
  // (a stop during it) evaluates first.
  if (evaluation_due(step())) periodic_evaluation(step());

  for (;;) {
    int64_t now;
    bool stepped = false;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      if (diverged_) break;  // in the evaluation a resumed run made first
      if (stop_.load() || (stop_at_episode_end_.load() && !episode_open_)) {
        stop_reason_ = StopReason::kStopRequested;
        break;
      }
      if (step_ >= target_step_) {
        stop_reason_ = StopReason::kReachedTarget;
        break;
      }
      try {
        if (updates_owed_ > 0) {
          owed_update();
        } else {
          training_step();
          stepped = true;
        }
      } catch (const DivergenceError& e) {
        mark_diverged(e.what());
        break;
      }
      now = step_;
    }
    if (!stepped) {
      report_progress(false);
      continue;
    }
    if (evaluation_due(now)) periodic_evaluation(now);
    if (diverged()) break;  // in the evaluation: no checkpoint of that state
    if (config_.checkpoint_interval > 0 && now % config_.checkpoint_interval == 0) periodic_checkpoint();
    if (diverged()) break;
    report_progress(false);
  }
  training_.store(false);
  report_progress(true);
  return step() - start;
}

void Trainer::mark_diverged(const std::string& what) {
  diverged_ = true;
  divergence_ = "training diverged at step " + std::to_string(step_) + ": " + what;
  stop_reason_ = StopReason::kDiverged;
}

bool Trainer::diverged() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return diverged_;
}

void Trainer::start_episode() {
  obs_ = train_env_.reset(train_episode_seed(episodes_));
  episode_open_ = true;
  episode_start_step_ = step_;
  episode_return_ = 0;
  episode_length_ = 0;
}

void Trainer::training_step() {
  if (!episode_open_) start_episode();
  const int obs_dim = static_cast<int>(obs_f_.size());
  const int act_dim = static_cast<int>(action_f_.size());
  for (int i = 0; i < obs_dim; ++i) obs_f_[i] = static_cast<float>(obs_[i]);
  // Under policy checkpoints an episode is acted by one policy throughout.
  const bool random = checkpoint_rule_ ? episode_start_step_ < config_.random_steps : step_ < config_.random_steps;
  if (random) {
    for (int k = 0; k < act_dim; ++k) action_f_[k] = static_cast<float>(rng_.uniform(-1.0, 1.0));
  } else {
    learner_.act(obs_f_.data(), action_f_.data(), false);
    if (first_non_finite(action_f_.data(), action_f_.size()) < action_f_.size()) {
      throw DivergenceError("actor", "its action is not finite");
    }
  }
  for (int k = 0; k < act_dim; ++k) action_[k] = action_f_[k];

  StepResult result;
  try {
    result = train_env_.step(action_);
  } catch (const EnvironmentInterrupted&) {
    // The environment went away mid-step: no transition crosses the gap.
    // The episode is dropped (not counted as finished) and the next step
    // starts a new one.
    episode_open_ = false;
    ++interruptions_;
    // Its steps are stored: the next batch makes their updates.
    if (checkpoint_rule_ && episode_start_step_ >= learning_starts_) checkpoint_rule_->add_steps(episode_length_);
    return;
  }
  const std::vector<double>& next = train_env_.observation();
  for (int i = 0; i < obs_dim; ++i) next_obs_f_[i] = static_cast<float>(next[i]);
  buffer_->add(obs_f_.data(), action_f_.data(), static_cast<float>(result.reward), next_obs_f_.data(), result.terminal,
               result.truncated);
  obs_ = next;
  episode_return_ += result.reward;
  ++episode_length_;
  ++step_;

  const int batch = learner_.config().batch_size;
  if (!checkpoint_rule_ && step_ >= learning_starts_ && buffer_->size() >= static_cast<size_t>(batch)) {
    for (int k = 0; k < config_.updates_per_step; ++k) update_once();
  }
  if (result.done()) finish_episode(result);
}

void Trainer::update_once() {
  buffer_->sample(learner_.config().batch_size, batch_);
  last_update_ = learner_.update(batch_);
  ++updates_;
  if (buffer_->prioritized()) update_priorities();
}

void Trainer::owed_update() {
  checkpoint_rule_->before_update(updates_);
  update_once();
  --updates_owed_;
}

void Trainer::update_priorities() {
  // LAP (TD7): the sampled transitions' priorities from this update's TD
  // errors, and the highest priority back to the highest stored at each
  // target refresh.
  const RowVectorT<float>& td = learner_.last_td_errors();
  td_errors_.assign(td.data(), td.data() + td.size());
  buffer_->update_priorities(batch_.slots, td_errors_);
  if (last_update_.refreshed) buffer_->reset_max_priority();
}

void Trainer::finish_episode(const StepResult& result) {
  last_episode_return_ = episode_return_;
  last_episode_length_ = episode_length_;
  ++episodes_;
  episode_open_ = false;
  run_log_.episode(step_, episodes_, episode_return_, episode_length_, result.terminal, wall_seconds());
  // Under policy checkpoints: the episode judges its policy, and its end may
  // make the batch.
  if (checkpoint_rule_ && episode_start_step_ >= learning_starts_ &&
      buffer_->size() >= static_cast<size_t>(learner_.config().batch_size)) {
    const PolicyCheckpointRule::Outcome outcome = checkpoint_rule_->episode_end(episode_length_, episode_return_);
    if (outcome.keep) kept_policy_ = learner_.policy_snapshot();
    updates_owed_ += outcome.updates * config_.updates_per_step;
  }
}

void Trainer::open_logs() {
  if (config_.output_dir.empty() || run_log_.is_open()) return;
  run_log_.open(config_.output_dir,
                std::string("# opac run configuration\ncode_version: ") + code_version() + "\n" +
                    run_config_yaml(config_, learner_.config()),
                config_.value_episodes > 0);
}

TrainerProgress Trainer::progress() const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  TrainerProgress p;
  p.step = step_;
  p.target_step = training_.load() ? target_step_ : step_;
  p.total_steps = config_.total_steps;
  p.episodes = episodes_;
  p.last_episode_return = last_episode_return_;
  p.last_episode_length = last_episode_length_;
  p.has_evaluation = !evaluations_.empty();
  if (p.has_evaluation) p.last_evaluation = evaluations_.back();
  p.has_value = !value_rows_.empty();
  if (p.has_value) p.last_value = value_rows_.back();
  p.updates = updates_;
  p.interruptions = interruptions_;
  p.alpha = last_update_.alpha;
  p.critic_loss = last_update_.critic_loss;
  p.actor_loss = last_update_.actor_loss;
  p.env_steps_per_s = env_rate_;
  p.updates_per_s = update_rate_;
  p.eta_s = env_rate_ > 0 ? static_cast<double>(p.target_step - step_) / env_rate_ : 0.0;
  p.wall_s = wall_seconds();
  p.training = training_.load();
  p.stop_reason = stop_reason_;
  p.last_checkpoint_step = last_checkpoint_step_;
  p.last_checkpoint_error = last_checkpoint_error_;
  p.diverged = diverged_;
  p.divergence = divergence_;
  if (const EvaluationResult* best = best_of(evaluations_)) {
    p.has_best = true;
    p.best_evaluation = *best;
  }
  p.best_checkpoint_step = best_checkpoint_step_;
  p.best_checkpoint_error = best_checkpoint_error_;
  return p;
}

void Trainer::report_progress(bool force) {
  const auto now = std::chrono::steady_clock::now();
  std::function<void(const TrainerProgress&)> callback;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    const double dt = std::chrono::duration<double>(now - last_report_).count();
    if (!force && dt < config_.progress_interval_s) return;
    if (dt > 0 && step_ > last_report_step_) {
      env_rate_ = static_cast<double>(step_ - last_report_step_) / dt;
      update_rate_ = static_cast<double>(updates_ - last_report_updates_) / dt;
    }
    last_report_ = now;
    last_report_step_ = step_;
    last_report_updates_ = updates_;
    callback = progress_callback_;
  }
  if (callback) callback(progress());
}

}  // namespace opac
