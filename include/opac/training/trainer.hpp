// The trainer loop (collect, update, evaluate, checkpoint), written against
// the abstract Environment so that the headless trainer (in-process tasks)
// and the ROS agent node (sim nodes over topics) run the same code.
//
// One training step: act (uniform random for the first random_steps steps,
// then a sample of the policy), step the training environment, store the
// transition (terminal and truncated kept apart), then, from random_steps
// on, updates_per_step gradient updates on uniform batches. An episode that
// ends starts the next with reset(episode seed). Every eval_interval steps
// the paper's protocol: eval_episodes deterministic episodes of a snapshot of
// the policy on the evaluation environment, with the same seeds every time.
//
// Under TD7's policy checkpoints (the learner's policy_checkpoints; see
// policy_checkpoints.hpp) the updates are made in batches instead: an
// episode's end owes updates_per_step updates for every step since the last
// batch, which the following loop turns make one at a time (each between
// two checks for a stop) before the next step. Random actions last until the
// end of the episode in progress at random_steps, and the episodes judged
// are those begun from learning_starts on. Evaluations (periodic ones,
// evaluate(), best.bin) take the policy the rule kept, and the current one
// until it keeps one.
//
// Thread safety: train() runs in one thread; evaluate(), save_checkpoint(),
// load_checkpoint(), progress() and request_stop() may be called from others.
// They take the state lock between training steps, so they see (and write)
// a consistent state; evaluations are serialised on the evaluation
// environment and run without holding the training state.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "opac/learner/learner.hpp"
#include "opac/learner/replay_buffer.hpp"
#include "opac/sim/environment.hpp"
#include "opac/training/evaluation.hpp"
#include "opac/training/policy_checkpoints.hpp"
#include "opac/training/run_log.hpp"
#include "opac/training/run_state.hpp"
#include "opac/training/trainer_config.hpp"
#include "opac/training/value_diagnostics.hpp"
#include "opac/util/random.hpp"

namespace opac {

// The reset seed of evaluation episode i of a run of seed `run_seed`: the
// protocol's episodes are the same at every evaluation of the run.
uint64_t evaluation_episode_seed(uint64_t run_seed, int i);

// Why the last train() call ended.
enum class StopReason {
  kNone,           // no train() call has ended yet (or one is running)
  kReachedTarget,  // its steps are done
  kStopRequested,  // request_stop()
  kDiverged,       // a NaN or an infinity in a loss, a gradient or the parameters
};
const char* to_string(StopReason reason);

// The outcome of one run checkpoint (save_run_checkpoint, periodic ones).
struct CheckpointReport {
  int64_t step = 0;
  std::string path;
  std::string error;  // "": written
};

struct TrainerProgress {
  int64_t step = 0;
  int64_t target_step = 0;  // where the current train() call stops
  int64_t total_steps = 0;
  int64_t episodes = 0;
  double last_episode_return = 0;
  int last_episode_length = 0;
  bool has_evaluation = false;
  EvaluationResult last_evaluation;
  bool has_value = false;
  ValueRow last_value;  // the value-bias row of the last periodic evaluation
  int64_t updates = 0;
  int64_t interruptions = 0;  // training steps the environment interrupted (episodes dropped)
  double alpha = 0;
  double critic_loss = 0;
  double actor_loss = 0;
  double env_steps_per_s = 0;
  double updates_per_s = 0;
  double eta_s = 0;
  double wall_s = 0;
  bool training = false;
  StopReason stop_reason = StopReason::kNone;  // of the last train() call
  int64_t last_checkpoint_step = -1;           // of the last run checkpoint written (-1: none yet)
  std::string last_checkpoint_error;           // why the last run checkpoint failed ("": it did not)
  bool diverged = false;                       // training stopped on a non-finite value
  std::string divergence;                      // "training diverged at step S: <network>: <what>"
  // The best periodic evaluation so far (highest mean; the earliest of ties)
  // and the policy checkpoint kept of it (best_checkpoint_path()).
  bool has_best = false;
  EvaluationResult best_evaluation;
  int64_t best_checkpoint_step = -1;  // of the best checkpoint written (-1: none yet)
  std::string best_checkpoint_error;  // why writing the last best checkpoint failed ("": it did not)
};

// What load_latest_checkpoint loaded.
struct CheckpointChoice {
  std::string path;                  // the generation loaded
  std::vector<std::string> refused;  // each newer generation's refusal, newest first
  std::string note;                  // what load_checkpoint said of it ("" = nothing)
};

class Trainer {
 public:
  // `train_env` and `eval_env` must outlive the trainer and be distinct.
  Trainer(const TrainerConfig& config, const LearnerConfig& learner_config, Environment& train_env,
          Environment& eval_env);
  // With several evaluation environments (at least one, each distinct from
  // the others and from train_env, all of its task): an evaluation runs its
  // episodes on all of them at once, one thread each, each episode on the
  // next free one. Its result is the same as on one environment (an episode
  // is its reset seed's, whichever environment runs it). The value probes
  // run on the first.
  Trainer(const TrainerConfig& config, const LearnerConfig& learner_config, Environment& train_env,
          const std::vector<Environment*>& eval_envs);
  ~Trainer();
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;

  // Trains for `steps` environment steps (0: up to total_steps), or until
  // request_stop(), or until training diverges. Returns the steps taken;
  // progress().stop_reason says why it ended. Throws std::logic_error if a
  // training run is already going on, total_steps is reached, or training
  // has diverged (load a checkpoint to go on).
  //
  // Periodic checkpoints (checkpoint_interval) go through
  // save_run_checkpoint(); one that fails does not end training: it is in
  // progress().last_checkpoint_error and the checkpoint callback, and the
  // next interval tries again. A periodic evaluation that a stop request
  // meets is abandoned; the next train() call (after a resume, too) runs it
  // first.
  //
  // Divergence: a NaN or an infinity in a target, a loss, a gradient, the
  // temperature or an action ends training before it reaches the networks
  // (see DivergenceError); progress() then has diverged and divergence
  // ("training diverged at step S: critic 2: its loss is +inf"), no
  // checkpoint of that state is written, and save_checkpoint() refuses.
  // evaluate() and progress() still work.
  int64_t train(int64_t steps);
  // Asks the current train() call to return after its step. If none is
  // running, the next train() call returns at once, without a step: each
  // request ends one call. Safe from any thread and from a signal-waiting
  // thread (it only sets a flag).
  void request_stop() { stop_.store(true); }
  // Asks the current train() call to return at the end of the training
  // episode in progress (at once between episodes), so that a checkpoint
  // written then resumes exactly: a checkpoint holds no environment state,
  // and a run resumed from one taken mid-episode starts a new episode where
  // the uninterrupted run would have gone on. request_stop() still stops
  // after the current step. Safe from any thread, as request_stop().
  void request_stop_at_episode_end() { stop_at_episode_end_.store(true); }
  bool training() const { return training_.load(); }
  bool diverged() const;

  // The paper's evaluation of a snapshot of the current policy; `episodes`
  // >= 1 (throws std::invalid_argument otherwise).
  EvaluationResult evaluate(int episodes);

  // Checkpoint of the whole training state (learner, counters, generator,
  // optionally the replay buffer), written atomically and durably, keeping
  // the checkpoint_keep - 1 generations before it (path.1, path.2, ...; see
  // io/checkpoint_generations.hpp). Throws on failure, leaving the previous
  // files intact.
  void save_checkpoint(const std::string& path, bool include_replay_buffer);
  // Loads a checkpoint; throws std::runtime_error, changing nothing, for a
  // missing or damaged file or one of another task, preset or network size.
  // Without a stored replay buffer, learning resumes after refilling the
  // buffer with random_steps steps of the loaded policy. Returns a note for
  // people, or "": a checkpoint of the other precision (fp32 / bf16) loads,
  // and the note says so.
  std::string load_checkpoint(const std::string& path);
  // The state a checkpoint written now would hold (with the replay buffer:
  // the trainer's own, shared, not a copy).
  RunState run_state(bool include_replay_buffer) const;
  // Loads the newest generation of `path` that loads: path, else path.1,
  // path.2, ... Returns the file loaded, why each newer one was refused, and
  // load_checkpoint's note. Throws std::runtime_error, changing nothing, if
  // none exists or none loads (the message lists every refusal).
  CheckpointChoice load_latest_checkpoint(const std::string& path);
  // Default checkpoint path: <output_dir>/checkpoint.bin (or ./checkpoint.bin).
  std::string default_checkpoint_path() const;
  // The policy to deploy: <output_dir>/best.bin, a checkpoint (without the
  // replay buffer) of the step whose periodic evaluation has the highest
  // mean so far, written atomically after that evaluation. Its evaluations'
  // last row is that evaluation. A run without output_dir keeps none.
  std::string best_checkpoint_path() const;
  // The run's checkpoint: save_checkpoint(default_checkpoint_path(),
  // checkpoint_replay_buffer), creating output_dir if it is missing. What
  // periodic checkpoints do, and what a final save after a stop calls.
  // Records the outcome in progress() (last_checkpoint_step or
  // last_checkpoint_error), tells the checkpoint callback, and throws
  // std::runtime_error on failure.
  void save_run_checkpoint();

  TrainerProgress progress() const;
  // Called from the training thread every progress_interval_s and at the end
  // of train().
  void set_progress_callback(std::function<void(const TrainerProgress&)> callback);
  // Called after every evaluation (periodic ones and evaluate()).
  void set_evaluation_callback(std::function<void(const EvaluationResult&)> callback);
  // Called after every run checkpoint (save_run_checkpoint, periodic ones),
  // written or failed, from the thread that wrote it.
  void set_checkpoint_callback(std::function<void(const CheckpointReport&)> callback);

  const TrainerConfig& config() const { return config_; }
  const Learner& learner() const { return learner_; }
  int64_t step() const;
  std::vector<EvaluationResult> evaluations() const;

  // Seeds of the environments' episodes: training episode k, evaluation
  // episode i, value-bias rollout i.
  uint64_t train_episode_seed(int64_t k) const;
  uint64_t eval_episode_seed(int i) const;
  uint64_t value_episode_seed(int i) const;

  // The rows of this session's periodic evaluations.
  std::vector<ValueRow> value_rows() const;

 private:
  void training_step();
  // Under policy checkpoints: one of the updates the last batch owes.
  void owed_update();
  // The update after `updates_` updates on a batch of the buffer.
  void update_once();
  // The policy an evaluation runs (the kept one under policy checkpoints,
  // once there is one), for a caller that holds state_mutex_.
  Policy evaluated_policy() const;
  void finish_episode(const StepResult& result);
  // After an update under replay: lap, the batch's new priorities.
  void update_priorities();
  void start_episode();
  // The protocol's episodes; nullopt if *abort is set meanwhile. Throws
  // DivergenceError for a non-finite action.
  std::optional<EvaluationResult> run_evaluation(const Policy& policy, int episodes, int64_t step,
                                                 const std::atomic<bool>* abort);
  // Evaluation episode `i` on `env`: (return, length); nullopt once *abort
  // or *cut is set.
  std::optional<std::pair<double, int>> run_evaluation_episode(Environment& env, Policy& policy, int i,
                                                               const std::atomic<bool>* abort,
                                                               const std::atomic<bool>& cut);
  // A periodic evaluation is due at `step` and not yet recorded.
  bool evaluation_due(int64_t step) const;
  void periodic_evaluation(int64_t now);
  void periodic_checkpoint();
  // Under state_mutex_: ends training on a divergence described by `what`.
  void mark_diverged(const std::string& what);
  void record_evaluation(const EvaluationResult& result);
  // After a periodic evaluation: best.bin, when it is the best so far.
  void keep_if_best(const EvaluationResult& result);
  ValueRow measure_values_at(std::unique_ptr<ValueProbe> probe, int64_t step);
  void record_values(const ValueRow& row);
  void open_logs();
  void report_progress(bool force);
  double wall_seconds() const;
  // save_checkpoint(), keeping `keep` generations (0: checkpoint_keep);
  // returns the step it wrote.
  int64_t write_checkpoint(const std::string& path, bool include_replay_buffer, int keep = 0);
  // run_state() for a caller that holds state_mutex_.
  RunState run_state_locked(bool include_replay_buffer) const;

  TrainerConfig config_;
  std::string spec_hash_, spec_file_, spec_text_;  // the task spec's, from the training environment
  Environment& train_env_;
  std::vector<Environment*> eval_envs_;  // at least one; the first runs the value probes
  Learner learner_;
  std::shared_ptr<ReplayBuffer> buffer_;  // shared with a RunState being written
  Random rng_;

  mutable std::mutex state_mutex_;  // everything below, between training steps
  std::mutex eval_mutex_;           // the evaluation environments
  std::atomic<bool> stop_{false};
  std::atomic<bool> stop_at_episode_end_{false};
  std::atomic<bool> training_{false};

  int64_t step_ = 0;
  int64_t episodes_ = 0;          // finished training episodes
  int64_t learning_starts_ = 0;   // first step that updates
  int64_t updates_ = 0;
  int64_t interruptions_ = 0;
  int64_t target_step_ = 0;
  bool episode_open_ = false;
  int64_t episode_start_step_ = 0;  // the step the episode in progress began at
  std::vector<double> obs_;
  std::vector<double> action_;
  std::vector<float> obs_f_, action_f_, next_obs_f_;
  double episode_return_ = 0;
  int episode_length_ = 0;
  double last_episode_return_ = 0;
  int last_episode_length_ = 0;
  UpdateStats<float> last_update_;
  Batch<float> batch_;
  std::vector<float> td_errors_;  // the last update's, for the buffer's priorities
  // Under policy checkpoints: the rule, the updates its last batch still
  // owes, and the policy it kept.
  std::optional<PolicyCheckpointRule> checkpoint_rule_;
  int64_t updates_owed_ = 0;
  std::optional<Policy> kept_policy_;
  std::vector<EvaluationResult> evaluations_;
  std::vector<ValueRow> value_rows_;
  double wall_offset_s_ = 0;  // wall time of earlier sessions (from checkpoints)
  std::chrono::steady_clock::time_point session_start_;

  // Rates over the last progress interval.
  std::chrono::steady_clock::time_point last_report_;
  int64_t last_report_step_ = 0;
  int64_t last_report_updates_ = 0;
  double env_rate_ = 0, update_rate_ = 0;

  StopReason stop_reason_ = StopReason::kNone;
  int64_t last_checkpoint_step_ = -1;
  std::string last_checkpoint_error_;
  int64_t best_checkpoint_step_ = -1;
  std::string best_checkpoint_error_;
  bool diverged_ = false;
  std::string divergence_;

  std::function<void(const TrainerProgress&)> progress_callback_;
  std::function<void(const EvaluationResult&)> evaluation_callback_;
  std::function<void(const CheckpointReport&)> checkpoint_callback_;
  RunLog run_log_;
};

}  // namespace opac
