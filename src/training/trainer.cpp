#include "opac/training/trainer.hpp"

#include <unistd.h>


#include "opac/training/run_defaults.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "opac/io/checkpoint_file.hpp"
#include "opac/io/checkpoint_generations.hpp"
#include "opac/training/run_state.hpp"
#include "opac/util/code_version.hpp"
#include "opac/util/finite.hpp"
#include "opac/util/printable.hpp"

namespace opac {
namespace {

uint64_t mix(uint64_t a, uint64_t b) {
  uint64_t z = a * 0x9e3779b97f4a7c15ULL + b + 0x632be59bd9b4e019ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The seed tags: every stream of seeds taken from the run's seed is mixed
// with a tag of its own, so that the streams differ. The word tags are four
// ASCII letters read as one big-endian number.
constexpr uint64_t kTrainerRngTag = 1;    // the trainer's generator (its uniform random actions)
constexpr uint64_t kReplayBufferTag = 2;  // the replay buffer's sampling generator
// "tran": training episode k is (seed, tag + 2k); the stride 2 is as the
// first trainer had it, kept so that runs repeat.
constexpr uint64_t kTrainEpisodeTag = 0x7472616eULL;
constexpr uint64_t kEvalEpisodeTag = 0x6576616cULL;   // "eval": evaluation episode i (seed ^ tag, i)
constexpr uint64_t kValueEpisodeTag = 0x76616c75ULL;  // "valu": value-diagnostic episode i (seed ^ tag, i)
// The value diagnostics' policy noise at step n: (seed ^ "valu", n + 2^32),
// above every value-episode index.
constexpr uint64_t kValueNoiseOffset = 0x100000000ULL;

// The machine's 1-minute load average per online core (/proc/loadavg),
// recorded with each evaluation so that a run's wall times can be told
// apart from those of a run on a busy machine; NaN where it cannot be read.
double load_per_core() {
  std::ifstream in("/proc/loadavg");
  double load = 0;
  const long cores = sysconf(_SC_NPROCESSORS_ONLN);
  if (!(in >> load) || cores < 1) return std::numeric_limits<double>::quiet_NaN();
  return load / static_cast<double>(cores);
}

const TrainerConfig& validated(const TrainerConfig& c) {
  c.validate();
  return c;
}

// Runs `f`, again while the environment interrupts it (at most
// kInterruptionRetries times; the last interruption propagates).
constexpr int kInterruptionRetries = 5;
template <typename F>
auto retry_interrupted(F&& f) {
  for (int attempt = 1;; ++attempt) {
    try {
      return f();
    } catch (const EnvironmentInterrupted&) {
      if (attempt > kInterruptionRetries) throw;
    }
  }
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
      buffer_(std::make_shared<ReplayBuffer>(train_env.info().obs_dim, train_env.info().act_dim,
                                             config.replay_capacity, mix(config.seed, kReplayBufferTag))),
      rng_(mix(config.seed, kTrainerRngTag)) {
  const EnvironmentInfo& a = train_env.info();
  if (config_.task.empty()) config_.task = a.name;
  spec_hash_ = a.spec_hash;
  spec_file_ = a.spec_file;
  spec_text_ = a.spec_text;
  learning_starts_ = config_.random_steps;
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
        training_step();
      } catch (const DivergenceError& e) {
        mark_diverged(e.what());
        break;
      }
      now = step_;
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
    policy = std::make_unique<Policy>(learner_.policy_snapshot());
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

// The best evaluation of `evaluations` (highest mean, the earliest of
// ties), or nullptr.
static const EvaluationResult* best_of(const std::vector<EvaluationResult>& evaluations) {
  const EvaluationResult* best = nullptr;
  for (const auto& e : evaluations)
    if (best == nullptr || e.mean > best->mean) best = &e;
  return best;
}

void Trainer::keep_if_best(const EvaluationResult& result) {
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    if (config_.output_dir.empty() || best_of(evaluations_) != &evaluations_.back() ||
        evaluations_.back().step != result.step) {
      return;
    }
  }
  std::string error;
  int64_t at = -1;
  try {
    at = write_checkpoint(best_checkpoint_path(), false, 1);
  } catch (const std::exception& e) {
    error = e.what();
  }
  std::lock_guard<std::mutex> lock(state_mutex_);
  best_checkpoint_error_ = error;
  if (error.empty()) best_checkpoint_step_ = at;
}

void Trainer::periodic_checkpoint() {
  try {
    save_run_checkpoint();
  } catch (const std::exception&) {
    // Recorded in progress() and told to the checkpoint callback; the next
    // interval tries again. A diverged state is not saved, and training
    // ends on it in train().
  }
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

void Trainer::save_run_checkpoint() {
  const std::string path = default_checkpoint_path();
  int64_t at;
  std::function<void(const CheckpointReport&)> callback;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    at = step_;
    callback = checkpoint_callback_;
  }
  CheckpointReport report{at, path, ""};
  try {
    if (!config_.output_dir.empty()) std::filesystem::create_directories(config_.output_dir);
    report.step = at = write_checkpoint(path, config_.checkpoint_replay_buffer);
  } catch (const std::exception& e) {
    report.error = e.what();
  }
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    last_checkpoint_error_ = report.error;
    if (report.error.empty()) last_checkpoint_step_ = at;
  }
  if (callback) callback(report);
  if (!report.error.empty()) throw std::runtime_error(report.error);
}

void Trainer::set_checkpoint_callback(std::function<void(const CheckpointReport&)> callback) {
  std::lock_guard<std::mutex> lock(state_mutex_);
  checkpoint_callback_ = std::move(callback);
}

void Trainer::start_episode() {
  obs_ = train_env_.reset(train_episode_seed(episodes_));
  episode_open_ = true;
  episode_return_ = 0;
  episode_length_ = 0;
}

void Trainer::training_step() {
  if (!episode_open_) start_episode();
  const int obs_dim = static_cast<int>(obs_f_.size());
  const int act_dim = static_cast<int>(action_f_.size());
  for (int i = 0; i < obs_dim; ++i) obs_f_[i] = static_cast<float>(obs_[i]);
  if (step_ < config_.random_steps) {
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
  if (step_ >= learning_starts_ && buffer_->size() >= static_cast<size_t>(batch)) {
    for (int k = 0; k < config_.updates_per_step; ++k) {
      buffer_->sample(batch, batch_);
      last_update_ = learner_.update(batch_);
      ++updates_;
    }
  }
  if (result.done()) finish_episode(result);
}

void Trainer::finish_episode(const StepResult& result) {
  last_episode_return_ = episode_return_;
  last_episode_length_ = episode_length_;
  ++episodes_;
  episode_open_ = false;
  if (episode_log_.is_open()) {
    episode_log_ << step_ << ',' << episodes_ << ',' << episode_return_ << ',' << episode_length_ << ','
                 << (result.terminal ? 1 : 0) << ',' << wall_seconds() << '\n';
    episode_log_.flush();
  }
}

EvaluationResult Trainer::evaluate(int episodes) {
  if (episodes < 1) throw std::invalid_argument("evaluate: episodes must be at least 1, got " + std::to_string(episodes));
  std::unique_ptr<Policy> policy;
  int64_t at;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    policy = std::make_unique<Policy>(learner_.policy_snapshot());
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
    if (eval_log_.is_open()) {
      eval_log_ << result.step << ',' << result.mean << ',' << result.std << ',' << result.min << ',' << result.max
                << ',' << result.wall_s << ',' << load_per_core() << '\n';
      eval_log_.flush();
    }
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
  if (values_log_.is_open()) {
    values_log_ << row.step << ',' << row.estimate << ',' << row.ret << ',' << row.bias << ',' << row.critic_std << ','
                << row.alpha << ',' << row.entropy << '\n';
    values_log_.flush();
  }
}

void Trainer::open_logs() {
  if (config_.output_dir.empty() || eval_log_.is_open()) return;
  std::filesystem::create_directories(config_.output_dir);
  {
    std::ofstream yaml(config_.output_dir + "/config.yaml");
    yaml << "# opac run configuration\ncode_version: " << code_version() << "\n"
         << run_config_yaml(config_, learner_.config());
  }
  auto open_csv = [](std::ofstream& f, const std::string& path, const char* header) {
    const bool fresh = !std::filesystem::exists(path) || std::filesystem::file_size(path) == 0;
    f.open(path, std::ios::app);
    if (!f) throw std::runtime_error("cannot open log file '" + path + "'");
    f.precision(10);
    if (fresh) f << header << '\n';
  };
  open_csv(eval_log_, config_.output_dir + "/eval.csv", "step,mean,std,min,max,wall_s,load_per_core");
  open_csv(episode_log_, config_.output_dir + "/episodes.csv", "step,episode,return,length,terminal,wall_s");
  if (config_.value_episodes > 0) {
    open_csv(values_log_, config_.output_dir + "/values.csv", "step,estimate,return,bias,critic_std,alpha,entropy");
  }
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

std::string Trainer::default_checkpoint_path() const {
  return (config_.output_dir.empty() ? std::string(".") : config_.output_dir) + "/checkpoint.bin";
}

std::string Trainer::best_checkpoint_path() const {
  return (config_.output_dir.empty() ? std::string(".") : config_.output_dir) + "/best.bin";
}

RunState Trainer::run_state(bool include_replay_buffer) const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  return run_state_locked(include_replay_buffer);
}

RunState Trainer::run_state_locked(bool include_replay_buffer) const {
  RunState s;
  s.task = config_.task;
  s.spec_hash = spec_hash_;
  s.spec_file = spec_file_;
  s.spec_text = spec_text_;
  s.preset = learner_.config().preset;
  s.learner_yaml = learner_.config().to_yaml();
  s.learner = learner_.save_state();
  s.step = step_;
  s.episodes = episodes_;
  s.learning_starts = learning_starts_;
  s.updates = updates_;
  s.last_episode_return = last_episode_return_;
  s.last_episode_length = last_episode_length_;
  s.wall_s = wall_seconds();
  s.rng = rng_;
  s.evaluations = evaluations_;
  if (include_replay_buffer) s.replay_buffer = buffer_;
  return s;
}

void Trainer::save_checkpoint(const std::string& path, bool include_replay_buffer) {
  write_checkpoint(path, include_replay_buffer);
}

int64_t Trainer::write_checkpoint(const std::string& path, bool include_replay_buffer, int keep) {
  std::vector<uint8_t> bytes;
  int64_t at;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    if (!diverged_) {
      // The state load_checkpoint would refuse is never written.
      const std::string part = learner_.non_finite_part();
      if (!part.empty()) mark_diverged(part + ": it holds a non-finite value");
    }
    if (diverged_) {
      throw std::logic_error("cannot save a checkpoint of a diverged state (" + divergence_ +
                             "); the last good checkpoint is kept");
    }
    bytes = encode_run_state(run_state_locked(include_replay_buffer));
    at = step_;
  }
  write_checkpoint_file(path.empty() ? default_checkpoint_path() : path, bytes, keep > 0 ? keep : config_.checkpoint_keep);
  return at;
}

CheckpointChoice Trainer::load_latest_checkpoint(const std::string& path) {
  const std::vector<std::string> candidates = existing_generations(path);
  if (candidates.empty()) throw std::runtime_error("no checkpoint at '" + path + "' (nor older generations of it)");
  CheckpointChoice choice;
  for (const std::string& candidate : candidates) {
    try {
      choice.note = load_checkpoint(candidate);
      choice.path = candidate;
      return choice;
    } catch (const std::runtime_error& e) {
      choice.refused.push_back(e.what());
    }
  }
  std::string message = "no generation of checkpoint '" + path + "' loads:";
  for (const std::string& why : choice.refused) message += "\n  " + why;
  throw std::runtime_error(message);
}

std::string Trainer::load_checkpoint(const std::string& path) {
  if (training_.load()) throw std::logic_error("cannot load a checkpoint while training; stop training first");
  RunState s;
  LearnerState<float> learner_state;
  try {
    s = decode_run_state(read_checkpoint_file(path), buffer_->obs_dim(), buffer_->act_dim(), config_.replay_capacity);
    if (s.task != config_.task) {
      throw std::runtime_error("it is for task " + printable(s.task) + ", this trainer runs task " + config_.task);
    }
    if (!s.spec_hash.empty() && !spec_hash_.empty() && s.spec_hash != spec_hash_) {
      throw std::runtime_error("it was trained on another spec of task " + config_.task + " (spec hash " +
                               printable(s.spec_hash) + ", from " + printable(s.spec_file) + "); this trainer's spec " +
                               spec_file_ + " has hash " + spec_hash_ + ": the task's terms differ");
    }
    if (s.preset != learner_.config().preset) {
      throw std::runtime_error("it is for preset " + printable(s.preset) + ", this trainer runs preset " +
                               learner_.config().preset);
    }
    // Read and check the learner's state before touching anything.
    learner_state = learner_.read_state(s.learner);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot load checkpoint '" + path + "': " + e.what());
  }

  // Everything checked: commit.
  std::lock_guard<std::mutex> lock(state_mutex_);
  if (training_.load()) throw std::logic_error("cannot load a checkpoint while training; stop training first");
  learner_.adopt_state(std::move(learner_state));
  const bool has_buffer = s.replay_buffer != nullptr;
  buffer_ = has_buffer ? std::move(s.replay_buffer)
                       : std::make_shared<ReplayBuffer>(buffer_->obs_dim(), buffer_->act_dim(), config_.replay_capacity,
                                                        mix(config_.seed, kReplayBufferTag));
  step_ = s.step;
  episodes_ = s.episodes;
  learning_starts_ = has_buffer ? s.learning_starts : s.step + config_.random_steps;
  updates_ = s.updates;
  last_episode_return_ = s.last_episode_return;
  last_episode_length_ = s.last_episode_length;
  wall_offset_s_ = s.wall_s;
  session_start_ = std::chrono::steady_clock::now();
  rng_ = s.rng;
  evaluations_ = std::move(s.evaluations);
  value_rows_.clear();
  episode_open_ = false;
  diverged_ = false;
  divergence_.clear();
  return learner_.load_note().empty() ? std::string() : "checkpoint '" + path + "': " + learner_.load_note();
}

}  // namespace opac
