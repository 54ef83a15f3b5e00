// opac_agent: the core's Trainer over a training and an evaluation sim.
//
// Parameters (private, ~name; every one optional): AgentNodeConfig::settings()
// (agent_node_config.cpp) describes each, once; docs/ros_api.md's table is
// generated from it. Besides them, ~learner/<field> is any LearnerConfig
// field (over the preset's, config/algorithms.yaml) and ~trainer/<field> any
// TrainerConfig field (over run_trainer_config). A leading ~ of log_dir,
// checkpoint_dir, checkpoint and the services' paths is the home folder.
//
// An invalid parameter (wrong type or value, a mode other than train, a task
// that is not the sims') or a sim that does not come up is logged with
// ROS_FATAL and the node exits with status 1. Unknown private parameters are
// warned about.
#include "opac/ros/agent_node.hpp"

#include <chrono>
#include <cstdlib>
#include <stdexcept>

#include "opac/Status.h"
#include "opac/io/checkpoint_sandbox.hpp"
#include "opac/training/progress_line.hpp"
#include "opac/training/training_state.hpp"
#include "opac/ros/agent_node_config.hpp"
#include "opac/ros/config_params.hpp"
#include "opac/training/run_defaults.hpp"
#include "opac/util/printable.hpp"
#include "opac/ros/ros_task.hpp"
#include "opac/sim/task_registry.hpp"

namespace opac {
namespace {

std::string default_log_dir(const std::string& task, const std::string& preset, uint64_t seed) {
  const char* ros_home = std::getenv("ROS_HOME");
  const char* home = std::getenv("HOME");
  const std::string base = ros_home ? std::string(ros_home) : std::string(home ? home : ".") + "/.ros";
  return base + "/opac/" + task + "_" + preset + "_seed" + std::to_string(seed);
}

std::string expand_home(const std::string& path) {
  const char* home = std::getenv("HOME");
  if (!path.empty() && path[0] == '~' && home != nullptr) return std::string(home) + path.substr(1);
  return path;
}

}  // namespace

AgentNode::AgentNode(ros::NodeHandle nh, ros::NodeHandle pnh) : nh_(nh), pnh_(pnh) {
  const AgentNodeConfig config = read_agent_node_config(pnh_);
  warn_unknown_params(pnh_, AgentNodeConfig::parameter_names(), "opac_agent");
  // A task's name or a spec's path; the task is the spec's name.
  task_spec_ = find_task_spec(config.task);
  task_ = task_spec_.name;
  preset_ = config.preset;
  log_dir_ = expand_home(config.log_dir);
  if (log_dir_.empty()) log_dir_ = default_log_dir(task_, preset_, config.seed);
  const std::string checkpoint = expand_home(config.checkpoint);
  std::string checkpoint_dir = expand_home(config.checkpoint_dir);
  if (checkpoint_dir.empty()) checkpoint_dir = log_dir_;
  sandbox_ = std::make_unique<CheckpointSandbox>(checkpoint_dir);

  // A child of nh: the services and the status timer run on nh's callback
  // queue (the nodelet gives the agent one of its own).
  services_ = ros::NodeHandle(nh_, config.service_namespace);
  {
    auto train = std::make_unique<RosEnvironment>(nh_, config.train_namespace, config.sim_timeout);
    auto eval = std::make_unique<RosEnvironment>(nh_, config.eval_namespace, config.sim_timeout);
    train_sim_ = train.get();
    eval_sim_ = eval.get();
    train_env_ = std::move(train);
    eval_env_ = std::move(eval);
  }
  if (train_env_->info().name != task_ || eval_env_->info().name != task_) {
    throw std::invalid_argument("~task is " + task_ + " but the sims run " + train_env_->info().name + " and " +
                                eval_env_->info().name);
  }

  // The same defaults as opac_train's (run_defaults.hpp), then the parameters.
  LearnerConfig learner = run_learner_config(preset_, train_env_->info().obs_dim, train_env_->info().act_dim);
  apply_learner_params(pnh_, learner);
  // A resumed run keeps its checkpoint's precision unless ~learner/precision says another.
  if (!checkpoint.empty() && !pnh_.hasParam("learner/precision")) {
    resume_precision(checkpoint, learner);
  }
  TrainerConfig trainer = run_trainer_config(task_);
  trainer.seed = config.seed;
  trainer.output_dir = log_dir_;
  apply_trainer_params(pnh_, trainer);
  trainer_ = std::make_unique<Trainer>(trainer, learner, *train_env_, *eval_env_);
  if (!checkpoint.empty()) {
    const std::string note = trainer_->load_checkpoint(checkpoint);
    ROS_INFO("opac_agent: loaded %s (step %lld)", checkpoint.c_str(), static_cast<long long>(trainer_->step()));
    if (!note.empty()) ROS_WARN("opac_agent: %s", note.c_str());
  }

  trainer_->set_progress_callback([](const TrainerProgress& p) { ROS_INFO("%s", format_progress(p).c_str()); });
  trainer_->set_evaluation_callback([](const EvaluationResult& e) { ROS_INFO("%s", format_evaluation(e).c_str()); });
  // A periodic checkpoint that fails (a full disk) does not end training;
  // it is said here and tried again at the next interval.
  trainer_->set_checkpoint_callback([](const CheckpointReport& r) {
    if (!r.error.empty()) ROS_ERROR("opac_agent: checkpoint at step %lld failed: %s", static_cast<long long>(r.step), r.error.c_str());
  });

  train_srv_ = services_.advertiseService("train", &AgentNode::on_train, this);
  pause_srv_ = services_.advertiseService("pause", &AgentNode::on_pause, this);
  evaluate_srv_ = services_.advertiseService("evaluate", &AgentNode::on_evaluate, this);
  save_srv_ = services_.advertiseService("save_checkpoint", &AgentNode::on_save, this);
  load_srv_ = services_.advertiseService("load_checkpoint", &AgentNode::on_load, this);
  status_pub_ = services_.advertise<opac::Status>("status", 10);
  status_timer_ = nh_.createWallTimer(ros::WallDuration(1.0 / config.status_rate), [this](const ros::WallTimerEvent&) {
    publish_status();
  });

  ROS_INFO("opac_agent: %s on %s, logs in %s", preset_.c_str(), task_.c_str(), log_dir_.c_str());
  if (config.autostart) {
    std::string message;
    if (!start_training(0, message)) throw std::runtime_error("autostart: " + message);
    ROS_INFO("opac_agent: %s", message.c_str());
  }
}

AgentNode::~AgentNode() {
  std::unique_lock<std::mutex> lock(worker_mutex_);
  stop_worker(lock);
}

void AgentNode::stop_and_checkpoint() {
  {
    std::unique_lock<std::mutex> lock(worker_mutex_);
    stop_worker(lock);
  }
  const TrainerProgress p = trainer_->progress();
  if (p.diverged) {
    ROS_WARN("opac_agent: %s; no final checkpoint, the last good one is kept", p.divergence.c_str());
    return;
  }
  try {
    trainer_->save_run_checkpoint();
    ROS_INFO("opac_agent: stopped at step %lld; final checkpoint %s%s", static_cast<long long>(p.step),
             trainer_->default_checkpoint_path().c_str(),
             trainer_->config().checkpoint_replay_buffer ? " (with the replay buffer)" : "");
  } catch (const std::exception&) {
    // Said by the checkpoint callback.
  }
}

void AgentNode::stop_worker(std::unique_lock<std::mutex>& lock) {
  // train() clears a stop requested before it began, so the request is
  // repeated until the worker is done.
  while (busy_.load()) {
    trainer_->request_stop();
    worker_done_.wait_for(lock, std::chrono::milliseconds(50), [this] { return !busy_.load(); });
  }
  if (worker_.joinable()) worker_.join();
}

bool AgentNode::start_training(uint64_t steps, std::string& message) {
  std::lock_guard<std::mutex> lock(worker_mutex_);
  if (busy_.load()) {
    message = "already training (step " + std::to_string(trainer_->step()) + "); wait for it to finish or call " +
              services_.resolveName("pause");
    return false;
  }
  const int64_t now = trainer_->step();
  const int64_t total = trainer_->config().total_steps;
  if (now >= total) {
    message = "training is complete (step " + std::to_string(now) + " of total_steps " + std::to_string(total) +
              "); raise ~trainer/total_steps to go on";
    return false;
  }
  if (steps > static_cast<uint64_t>(total)) {
    message = "steps " + std::to_string(steps) + " exceeds total_steps " + std::to_string(total);
    return false;
  }
  if (worker_.joinable()) worker_.join();
  const int64_t target = steps == 0 ? total : std::min<int64_t>(total, now + static_cast<int64_t>(steps));
  busy_.store(true);
  paused_.store(false);
  worker_ = std::thread([this, steps] {
    try {
      trainer_->train(static_cast<int64_t>(steps));
      const TrainerProgress p = trainer_->progress();
      if (p.diverged) ROS_ERROR("opac_agent: %s; the last good checkpoint is kept", p.divergence.c_str());
    } catch (const std::exception& e) {
      ROS_ERROR("opac_agent: training stopped: %s", e.what());
    }
    std::lock_guard<std::mutex> lock(worker_mutex_);
    busy_.store(false);
    worker_done_.notify_all();
  });
  message = "training from step " + std::to_string(now) + " to step " + std::to_string(target);
  return true;
}

bool AgentNode::on_train(opac::Train::Request& req, opac::Train::Response& res) {
  res.success = start_training(req.steps, res.message);
  return true;
}

bool AgentNode::on_pause(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  res.success = false;
  std::unique_lock<std::mutex> lock(worker_mutex_);
  if (!busy_.load()) {
    const TrainerProgress p = trainer_->progress();
    res.message = std::string("nothing to pause: the run is ") + to_string(training_state(p, false, paused_.load())) +
                  " at step " + std::to_string(p.step) + " of " + std::to_string(p.total_steps);
    return true;
  }
  stop_worker(lock);
  paused_.store(true);
  const TrainerProgress p = trainer_->progress();
  res.success = true;
  res.message = "paused at step " + std::to_string(p.step) + " of " + std::to_string(p.total_steps) + "; " +
                services_.resolveName("train") + " continues from there";
  ROS_INFO("opac_agent: %s", res.message.c_str());
  return true;
}

bool AgentNode::on_evaluate(opac::Evaluate::Request& req, opac::Evaluate::Response& res) {
  constexpr uint32_t kMaxEpisodes = 10000;
  if (req.episodes < 1 || req.episodes > kMaxEpisodes) {
    res.success = false;
    res.message = "episodes must be in [1, " + std::to_string(kMaxEpisodes) + "], got " + std::to_string(req.episodes);
    return true;
  }
  try {
    const EvaluationResult e = trainer_->evaluate(static_cast<int>(req.episodes));
    res.returns = e.returns;
    res.lengths.assign(e.lengths.begin(), e.lengths.end());
    res.mean = e.mean;
    res.std = e.std;
    res.success = true;
    res.message = format_evaluation(e);
  } catch (const std::exception& e) {
    res.success = false;
    res.message = std::string("evaluation failed: ") + e.what();
  }
  return true;
}

bool AgentNode::on_save(opac::SaveCheckpoint::Request& req, opac::SaveCheckpoint::Response& res) {
  try {
    const std::string path =
        req.path.empty() ? trainer_->default_checkpoint_path() : sandbox_->resolve_for_save(expand_home(req.path));
    trainer_->save_checkpoint(path, req.include_replay_buffer);
    res.success = true;
    res.path = path;
    res.message = "saved step " + std::to_string(trainer_->step()) + " to " + printable(path) +
                  (req.include_replay_buffer ? " with the replay buffer" : "");
  } catch (const std::exception& e) {
    res.success = false;
    res.message = e.what();
  }
  return true;
}

bool AgentNode::on_load(opac::LoadCheckpoint::Request& req, opac::LoadCheckpoint::Response& res) {
  if (req.path.empty()) {
    res.success = false;
    res.message = "path is empty";
    return true;
  }
  std::lock_guard<std::mutex> lock(worker_mutex_);
  if (busy_.load()) {
    res.success = false;
    res.message = "cannot load a checkpoint while training (step " + std::to_string(trainer_->step()) + "); call " +
                  services_.resolveName("pause") + " first";
    return true;
  }
  try {
    const std::string path = sandbox_->resolve_for_load(expand_home(req.path));
    const std::string note = trainer_->load_checkpoint(path);
    paused_.store(false);
    res.success = true;
    res.message = "loaded " + printable(path) + " at step " + std::to_string(trainer_->step());
    if (!note.empty()) {
      res.message += "; " + note;
      ROS_WARN("opac_agent: %s", note.c_str());
    }
  } catch (const std::exception& e) {
    res.success = false;
    res.message = e.what();
  }
  return true;
}

void AgentNode::publish_status() {
  const TrainerProgress p = trainer_->progress();
  opac::Status s;
  s.header.stamp = ros::Time::now();
  s.task = task_;
  s.preset = preset_;
  s.training = busy_.load();
  s.state = to_string(training_state(p, s.training, paused_.load()));
  s.step = static_cast<uint64_t>(p.step);
  s.total_steps = static_cast<uint64_t>(p.total_steps);
  s.percent = p.total_steps > 0 ? 100.0 * static_cast<double>(p.step) / static_cast<double>(p.total_steps) : 0.0;
  s.episode = static_cast<uint32_t>(p.episodes);
  s.last_episode_return = p.last_episode_return;
  s.last_episode_length = static_cast<uint32_t>(p.last_episode_length);
  if (p.has_evaluation) {
    s.last_evaluation_step = static_cast<uint64_t>(p.last_evaluation.step);
    s.last_evaluation_mean = p.last_evaluation.mean;
    s.last_evaluation_std = p.last_evaluation.std;
  }
  if (p.has_best) {
    s.best_evaluation_step = static_cast<uint64_t>(p.best_evaluation.step);
    s.best_evaluation_mean = p.best_evaluation.mean;
  }
  if (p.best_checkpoint_step >= 0) s.best_checkpoint = trainer_->best_checkpoint_path();
  if (p.has_value) {
    s.last_value_step = static_cast<uint64_t>(p.last_value.step);
    s.last_value_estimate = p.last_value.estimate;
    s.last_value_return = p.last_value.ret;
    s.last_value_bias = p.last_value.bias;
    s.last_value_critic_std = p.last_value.critic_std;
  }
  s.updates = static_cast<uint64_t>(p.updates);
  if (train_sim_ != nullptr && eval_sim_ != nullptr) {
    s.rejected_observations = train_sim_->rejected().total() + eval_sim_->rejected().total();
    s.train_sim_interruptions = static_cast<uint64_t>(p.interruptions);
    s.eval_sim_interruptions = eval_sim_->interruptions();
  }
  s.alpha = p.alpha;
  s.critic_loss = p.critic_loss;
  s.actor_loss = p.actor_loss;
  s.env_steps_per_s = p.env_steps_per_s;
  s.updates_per_s = p.updates_per_s;
  s.eta_s = p.eta_s;
  status_pub_.publish(s);
}

}  // namespace opac
