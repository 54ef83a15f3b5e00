#include "opac/rl/trainer.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "opac/io/byte_stream.hpp"
#include "opac/io/checkpoint_file.hpp"
#include "opac/util/code_version.hpp"
#include "opac/util/finite.hpp"
#include "opac/util/printable.hpp"

namespace opac {
namespace {

constexpr char kSectionName[] = "opac-trainer";

uint64_t mix(uint64_t a, uint64_t b) {
  uint64_t z = a * 0x9e3779b97f4a7c15ULL + b + 0x632be59bd9b4e019ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

void require(bool ok, const std::string& field, const std::string& why) {
  if (!ok) throw std::invalid_argument("trainer config: " + field + " " + why);
}

// The learner configuration with the task's sizes and the run's seed.
LearnerConfig fitted(LearnerConfig c, const Environment& env, const TrainerConfig& t) {
  const EnvironmentInfo& info = env.info();
  if (c.obs_dim != 0 && c.obs_dim != info.obs_dim) {
    throw std::invalid_argument("learner config: obs_dim " + std::to_string(c.obs_dim) + " does not fit task " +
                                info.name + " (" + std::to_string(info.obs_dim) + ")");
  }
  if (c.act_dim != 0 && c.act_dim != info.act_dim) {
    throw std::invalid_argument("learner config: act_dim " + std::to_string(c.act_dim) + " does not fit task " +
                                info.name + " (" + std::to_string(info.act_dim) + ")");
  }
  c.obs_dim = info.obs_dim;
  c.act_dim = info.act_dim;
  c.seed = t.seed;
  return c;
}

const TrainerConfig& validated(const TrainerConfig& c) {
  c.validate();
  return c;
}

EvaluationResult summarize(int64_t step, std::vector<double> returns, std::vector<int> lengths) {
  EvaluationResult r;
  r.step = step;
  const double n = static_cast<double>(returns.size());
  double sum = 0;
  for (double x : returns) sum += x;
  r.mean = sum / n;
  double sq = 0;
  for (double x : returns) sq += (x - r.mean) * (x - r.mean);
  r.std = std::sqrt(sq / n);  // population std over the episodes, as numpy's default
  r.min = *std::min_element(returns.begin(), returns.end());
  r.max = *std::max_element(returns.begin(), returns.end());
  r.returns = std::move(returns);
  r.lengths = std::move(lengths);
  return r;
}

void put_evaluation(ByteWriter& out, const EvaluationResult& e) {
  out.put(e.step);
  out.put(e.mean);
  out.put(e.std);
  out.put(e.min);
  out.put(e.max);
  out.put(e.wall_s);
  out.put_array(e.returns.data(), e.returns.size());
  out.put_array(e.lengths.data(), e.lengths.size());
}

EvaluationResult get_evaluation(ByteReader& in) {
  EvaluationResult e;
  e.step = in.get<int64_t>();
  e.mean = in.get<double>();
  e.std = in.get<double>();
  e.min = in.get<double>();
  e.max = in.get<double>();
  e.wall_s = in.get<double>();
  const auto n = in.get<uint64_t>();
  if (n > in.remaining() / sizeof(double)) throw std::runtime_error("checkpoint evaluation record is truncated");
  e.returns.resize(n);
  in.get_bytes(e.returns.data(), n * sizeof(double));
  const auto m = in.get<uint64_t>();
  if (m > in.remaining() / sizeof(int)) throw std::runtime_error("checkpoint evaluation record is truncated");
  e.lengths.resize(m);
  in.get_bytes(e.lengths.data(), m * sizeof(int));
  const double figures[] = {e.mean, e.std, e.min, e.max, e.wall_s};
  require_finite(figures, 5, "checkpoint evaluation record at step " + std::to_string(e.step));
  require_finite(e.returns.data(), e.returns.size(), "checkpoint evaluation returns at step " + std::to_string(e.step));
  if (e.step < 0 || e.returns.size() != e.lengths.size() ||
      std::any_of(e.lengths.begin(), e.lengths.end(), [](int n) { return n < 1; })) {
    throw std::runtime_error("checkpoint evaluation record at step " + std::to_string(e.step) + " is inconsistent");
  }
  return e;
}

}  // namespace

// ---- TrainerConfig ---------------------------------------------------------
void TrainerConfig::validate() const {
  require(total_steps > 0, "total_steps", "must be positive, got " + std::to_string(total_steps));
  require(random_steps >= 0, "random_steps", "must be >= 0");
  require(updates_per_step >= 1, "updates_per_step", "must be at least 1");
  require(eval_interval >= 0, "eval_interval", "must be >= 0 (0 = never)");
  require(eval_episodes >= 1, "eval_episodes", "must be at least 1, got " + std::to_string(eval_episodes));
  require(value_episodes >= 0, "value_episodes", "must be >= 0 (0 = no value diagnostics)");
  require(value_horizon >= 1, "value_horizon", "must be at least 1");
  require(checkpoint_interval >= 0, "checkpoint_interval", "must be >= 0 (0 = never)");
  require(replay_capacity > 0, "replay_capacity", "must be positive");
  require(std::isfinite(progress_interval_s) && progress_interval_s > 0, "progress_interval_s", "must be positive");
}

std::string TrainerConfig::to_yaml() const {
  std::ostringstream o;
  o << "task: " << task << "\n";
  o << "total_steps: " << total_steps << "\n";
  o << "random_steps: " << random_steps << "\n";
  o << "updates_per_step: " << updates_per_step << "\n";
  o << "eval_interval: " << eval_interval << "\n";
  o << "eval_episodes: " << eval_episodes << "\n";
  o << "value_episodes: " << value_episodes << "\n";
  o << "value_horizon: " << value_horizon << "\n";
  o << "checkpoint_interval: " << checkpoint_interval << "\n";
  o << "checkpoint_replay_buffer: " << (checkpoint_replay_buffer ? "true" : "false") << "\n";
  o << "replay_capacity: " << replay_capacity << "\n";
  o << "seed: " << seed << "\n";
  o << "output_dir: \"" << output_dir << "\"\n";
  o << "progress_interval_s: " << progress_interval_s << "\n";
  return o.str();
}

void TrainerConfig::set(const std::string& key, const std::string& value) {
  auto integer = [&](long long lo, long long hi = LLONG_MAX) {
    size_t used = 0;
    long long x = 0;
    try {
      x = std::stoll(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != value.size() || x < lo || x > hi) {
      throw std::invalid_argument("trainer config: " + key + " = '" + value + "' is not an integer in [" +
                                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return x;
  };
  if (key == "task") {
    task = value;
  } else if (key == "total_steps") {
    total_steps = integer(1);
  } else if (key == "random_steps") {
    random_steps = integer(0);
  } else if (key == "updates_per_step") {
    updates_per_step = static_cast<int>(integer(1, INT_MAX));
  } else if (key == "eval_interval") {
    eval_interval = integer(0);
  } else if (key == "eval_episodes") {
    eval_episodes = static_cast<int>(integer(1, INT_MAX));
  } else if (key == "value_episodes") {
    value_episodes = static_cast<int>(integer(0, INT_MAX));
  } else if (key == "value_horizon") {
    value_horizon = static_cast<int>(integer(1, INT_MAX));
  } else if (key == "checkpoint_interval") {
    checkpoint_interval = integer(0);
  } else if (key == "checkpoint_replay_buffer") {
    if (value != "true" && value != "false") throw std::invalid_argument("trainer config: " + key + " must be true or false");
    checkpoint_replay_buffer = value == "true";
  } else if (key == "replay_capacity") {
    replay_capacity = static_cast<size_t>(integer(1));
  } else if (key == "seed") {
    seed = static_cast<uint64_t>(integer(0));
  } else if (key == "output_dir") {
    // to_yaml writes the folder in quotes.
    output_dir = value.size() >= 2 && value.front() == '"' && value.back() == '"' ? value.substr(1, value.size() - 2)
                                                                                  : value;
  } else if (key == "progress_interval_s") {
    size_t used = 0;
    double x = 0;
    try {
      x = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != value.size() || !(x > 0)) {
      throw std::invalid_argument("trainer config: progress_interval_s = '" + value + "' is not a positive number");
    }
    progress_interval_s = x;
  } else {
    throw std::invalid_argument("trainer config: unknown field '" + key + "'");
  }
}

// ---- Trainer ---------------------------------------------------------------
Trainer::Trainer(const TrainerConfig& config, const LearnerConfig& learner_config, Environment& train_env,
                 Environment& eval_env)
    : config_(validated(config)),
      train_env_(train_env),
      eval_env_(eval_env),
      learner_(fitted(learner_config, train_env, config)),
      buffer_(std::make_unique<ReplayBuffer>(train_env.info().obs_dim, train_env.info().act_dim,
                                             config.replay_capacity, mix(config.seed, 2))),
      rng_(mix(config.seed, 1)) {
  if (&train_env == &eval_env) throw std::invalid_argument("Trainer: training and evaluation need two environments");
  const EnvironmentInfo& a = train_env.info();
  const EnvironmentInfo& b = eval_env.info();
  if (a.name != b.name || a.obs_dim != b.obs_dim || a.act_dim != b.act_dim) {
    throw std::invalid_argument("Trainer: the evaluation environment (" + b.name + ") differs from the training one (" +
                                a.name + ")");
  }
  if (config_.task.empty()) config_.task = a.name;
  learning_starts_ = config_.random_steps;
  obs_f_.resize(a.obs_dim);
  next_obs_f_.resize(a.obs_dim);
  action_f_.resize(a.act_dim);
  action_.resize(a.act_dim);
  session_start_ = std::chrono::steady_clock::now();
  last_report_ = session_start_;
}

Trainer::~Trainer() = default;

uint64_t Trainer::train_episode_seed(int64_t k) const { return mix(config_.seed, 0x7472616eULL + 2 * static_cast<uint64_t>(k)); }
uint64_t Trainer::eval_episode_seed(int i) const { return mix(config_.seed ^ 0x6576616cULL, static_cast<uint64_t>(i)); }
uint64_t Trainer::value_episode_seed(int i) const { return mix(config_.seed ^ 0x76616c75ULL, static_cast<uint64_t>(i)); }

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
    if (step_ >= config_.total_steps) {
      throw std::logic_error("training is complete: step " + std::to_string(step_) + " of total_steps " +
                             std::to_string(config_.total_steps));
    }
    start = step_;
    target_step_ = steps == 0 ? config_.total_steps : std::min(config_.total_steps, step_ + steps);
    training_.store(true);
    stop_.store(false);
    last_report_ = std::chrono::steady_clock::now();
    last_report_step_ = step_;
    last_report_updates_ = updates_;
  }
  struct Done {
    std::atomic<bool>& flag;
    ~Done() { flag.store(false); }
  } done{training_};
  open_logs();

  for (;;) {
    int64_t now;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      if (stop_.load() || step_ >= target_step_) break;
      training_step();
      now = step_;
    }
    if (config_.eval_interval > 0 && now % config_.eval_interval == 0) {
      std::unique_ptr<Policy> policy;
      std::unique_ptr<ValueProbe> probe;
      {
        std::lock_guard<std::mutex> lock(state_mutex_);
        policy = std::make_unique<Policy>(learner_.policy_snapshot());
        if (config_.value_episodes > 0) probe = std::make_unique<ValueProbe>(learner_);
      }
      record_evaluation(run_evaluation(*policy, config_.eval_episodes, now));
      if (probe) record_values(measure_values_at(std::move(probe), now));
    }
    if (config_.checkpoint_interval > 0 && now % config_.checkpoint_interval == 0) {
      save_checkpoint(default_checkpoint_path(), config_.checkpoint_replay_buffer);
    }
    report_progress(false);
  }
  training_.store(false);
  report_progress(true);
  return step() - start;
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
  }
  for (int k = 0; k < act_dim; ++k) action_[k] = action_f_[k];

  const StepResult result = train_env_.step(action_);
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
  EvaluationResult result = run_evaluation(*policy, episodes, at);
  std::function<void(const EvaluationResult&)> callback;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    callback = evaluation_callback_;
  }
  if (callback) callback(result);
  return result;
}

EvaluationResult Trainer::run_evaluation(Policy policy, int episodes, int64_t step) {
  std::lock_guard<std::mutex> lock(eval_mutex_);
  std::vector<double> returns;
  std::vector<int> lengths;
  std::vector<double> action;
  for (int i = 0; i < episodes; ++i) {
    std::vector<double> obs = eval_env_.reset(eval_episode_seed(i));
    double total = 0;
    int length = 0;
    for (;;) {
      policy.act(obs, action);
      const StepResult r = eval_env_.step(action);
      total += r.reward;
      ++length;
      if (r.done()) break;
      obs = eval_env_.observation();
    }
    returns.push_back(total);
    lengths.push_back(length);
  }
  EvaluationResult result = summarize(step, std::move(returns), std::move(lengths));
  result.wall_s = wall_seconds();
  return result;
}

void Trainer::record_evaluation(const EvaluationResult& result) {
  std::function<void(const EvaluationResult&)> callback;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    evaluations_.push_back(result);
    if (eval_log_.is_open()) {
      eval_log_ << result.step << ',' << result.mean << ',' << result.std << ',' << result.min << ',' << result.max
                << ',' << result.wall_s << '\n';
      eval_log_.flush();
    }
    callback = evaluation_callback_;
  }
  if (callback) callback(result);
}

ValueRow Trainer::measure_values() {
  std::unique_ptr<ValueProbe> probe;
  int64_t at;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    probe = std::make_unique<ValueProbe>(learner_);
    at = step_;
  }
  return measure_values_at(std::move(probe), at);
}

ValueRow Trainer::measure_values_at(std::unique_ptr<ValueProbe> probe, int64_t step) {
  std::vector<uint64_t> seeds;
  for (int i = 0; i < config_.value_episodes; ++i) seeds.push_back(value_episode_seed(i));
  // The policy's noise comes from a generator of its own, seeded by the step,
  // so the diagnostics never change the training run.
  Random rng(mix(config_.seed ^ 0x76616c75ULL, static_cast<uint64_t>(step) + 0x100000000ULL));
  std::lock_guard<std::mutex> lock(eval_mutex_);
  return probe->measure(step, eval_env_, seeds, rng, config_.value_horizon);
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
    yaml << "# opac run configuration\ncode_version: " << code_version() << "\ntrainer:\n";
    std::istringstream t(config_.to_yaml());
    for (std::string line; std::getline(t, line);) yaml << "  " << line << "\n";
    yaml << "learner:\n";
    std::istringstream l(learner_.config().to_yaml());
    for (std::string line; std::getline(l, line);) yaml << "  " << line << "\n";
  }
  auto open_csv = [](std::ofstream& f, const std::string& path, const char* header) {
    const bool fresh = !std::filesystem::exists(path) || std::filesystem::file_size(path) == 0;
    f.open(path, std::ios::app);
    if (!f) throw std::runtime_error("cannot open log file '" + path + "'");
    f.precision(10);
    if (fresh) f << header << '\n';
  };
  open_csv(eval_log_, config_.output_dir + "/eval.csv", "step,mean,std,min,max,wall_s");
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
  p.alpha = last_update_.alpha;
  p.critic_loss = last_update_.critic_loss;
  p.actor_loss = last_update_.actor_loss;
  p.env_steps_per_s = env_rate_;
  p.updates_per_s = update_rate_;
  p.eta_s = env_rate_ > 0 ? static_cast<double>(p.target_step - step_) / env_rate_ : 0.0;
  p.wall_s = wall_seconds();
  p.training = training_.load();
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

std::vector<uint8_t> Trainer::serialize(bool include_replay_buffer) const {
  ByteWriter out;
  out.put_string(kSectionName);
  out.put_string(config_.task);
  out.put_string(learner_.config().preset);
  out.put_string(learner_.config().to_yaml());
  const std::vector<uint8_t> learner = learner_.save_state();
  out.put_array(learner.data(), learner.size());
  out.put(step_);
  out.put(episodes_);
  out.put(learning_starts_);
  out.put(updates_);
  out.put(last_episode_return_);
  out.put<int32_t>(last_episode_length_);
  out.put(wall_seconds());
  rng_.save(out);
  out.put<uint64_t>(evaluations_.size());
  for (const auto& e : evaluations_) put_evaluation(out, e);
  out.put<uint8_t>(include_replay_buffer ? 1 : 0);
  if (include_replay_buffer) buffer_->save(out);
  return out.take();
}

void Trainer::save_checkpoint(const std::string& path, bool include_replay_buffer) {
  std::vector<uint8_t> bytes;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    bytes = serialize(include_replay_buffer);
  }
  write_checkpoint_file(path.empty() ? default_checkpoint_path() : path, bytes);
}

void Trainer::load_checkpoint(const std::string& path) {
  if (training_.load()) throw std::logic_error("cannot load a checkpoint while training; stop training first");
  const std::vector<uint8_t> bytes = read_checkpoint_file(path);
  std::lock_guard<std::mutex> lock(state_mutex_);
  if (training_.load()) throw std::logic_error("cannot load a checkpoint while training; stop training first");
  ByteReader in(bytes);
  try {
    if (in.get_string(64) != kSectionName) throw std::runtime_error("it holds no trainer state");
    const std::string task = in.get_string(256);
    if (task != config_.task) {
      throw std::runtime_error("it is for task " + printable(task) + ", this trainer runs task " + config_.task);
    }
    const std::string preset = in.get_string(256);
    if (preset != learner_.config().preset) {
      throw std::runtime_error("it is for preset " + printable(preset) + ", this trainer runs preset " +
                               learner_.config().preset);
    }
    in.get_string();  // the learner configuration, for people reading the file
    const auto learner_size = in.get<uint64_t>();
    if (learner_size > in.remaining()) throw std::runtime_error("the learner state is truncated");
    std::vector<uint8_t> learner_bytes(learner_size);
    in.get_bytes(learner_bytes.data(), learner_size);
    {
      // Validate on a scratch learner before touching ours.
      LearnerConfig scratch_config = learner_.config();
      scratch_config.threads = 1;
      Learner scratch(scratch_config);
      scratch.load_state(learner_bytes);
    }
    const auto step = in.get<int64_t>();
    const auto episodes = in.get<int64_t>();
    const auto learning_starts = in.get<int64_t>();
    const auto updates = in.get<int64_t>();
    const auto last_return = in.get<double>();
    const auto last_length = in.get<int32_t>();
    const auto wall = in.get<double>();
    Random rng;
    rng.load(in);
    const auto n_evals = in.get<uint64_t>();
    if (n_evals > in.remaining()) throw std::runtime_error("the evaluation history is truncated");
    std::vector<EvaluationResult> evaluations;
    for (uint64_t i = 0; i < n_evals; ++i) evaluations.push_back(get_evaluation(in));
    const auto buffer_flag = in.get<uint8_t>();
    if (buffer_flag > 1) throw std::runtime_error("its replay buffer flag is neither 0 nor 1");
    const bool has_buffer = buffer_flag == 1;
    auto buffer = std::make_unique<ReplayBuffer>(buffer_->obs_dim(), buffer_->act_dim(), config_.replay_capacity,
                                                 mix(config_.seed, 2));
    if (has_buffer) buffer->load(in);
    if (in.remaining() != 0) throw std::runtime_error("it has trailing bytes");
    if (step < 0 || episodes < 0 || episodes > step || learning_starts < 0 || updates < 0 || last_length < 0 ||
        !std::isfinite(last_return) || !std::isfinite(wall) || wall < 0) {
      throw std::runtime_error("its counters are invalid");
    }
    if (has_buffer && buffer->size() > static_cast<uint64_t>(step)) {
      throw std::runtime_error("its replay buffer holds more transitions than steps were taken");
    }

    // Everything checked: commit.
    learner_.load_state(learner_bytes);
    buffer_ = std::move(buffer);
    step_ = step;
    episodes_ = episodes;
    learning_starts_ = has_buffer ? learning_starts : step + config_.random_steps;
    updates_ = updates;
    last_episode_return_ = last_return;
    last_episode_length_ = last_length;
    wall_offset_s_ = wall;
    session_start_ = std::chrono::steady_clock::now();
    rng_ = rng;
    evaluations_ = std::move(evaluations);
    value_rows_.clear();
    episode_open_ = false;
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot load checkpoint '" + path + "': " + e.what());
  }
}

}  // namespace opac
