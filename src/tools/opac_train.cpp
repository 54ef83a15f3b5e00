// opac_train: the headless trainer. The same trainer loop as the opac_agent
// node, over the in-process MuJoCo task, with no ROS master.
//
// usage: opac_train --task NAME [--preset opac_mean] [--seed 0] [--steps N]
//          [--random-steps 10000] [--eval-interval 5000] [--eval-episodes 20]
//          [--value-episodes 5] [--value-horizon 300]
//          [--threads 2] [--output DIR] [--checkpoint-interval N]
//          [--checkpoint-buffer] [--checkpoint-keep K] [--resume CHECKPOINT]
//          [--model PATH] [--set learner_field=value ...] [--progress-interval S]
//          [--print-config]
//        opac_train --config RUN/config.yaml --output DIR [any option above]
//        opac_train --describe CHECKPOINT
//
// --config remakes a run as it was made: every trainer and learner setting
// of that run's config.yaml (its task, preset, seed, budget, precision,
// threads, ...), then the other options over it (e.g. a shorter --steps).
// The config's own output folder is never written: give --output.
//
// Defaults: the preset's learner settings with 2 threads, the task's paper
// budget (--steps), a checkpoint every 50,000 steps: the same as the agent
// node's (opac/rl/run_defaults.hpp). --print-config prints the trainer and
// learner sections of the config.yaml the run would write, and exits.
//
// --describe prints what a checkpoint holds as JSON (its container, task,
// preset, learner settings, counters, evaluations and replay buffer) and
// exits: 0, or 1 for a file that is not a whole, intact checkpoint.
//
// SIGINT and SIGTERM: the training episode in progress finishes (at most the
// task's episode limit of steps), a final checkpoint is written (with the
// replay buffer under --checkpoint-buffer: then --resume continues exactly
// as if the run had not stopped), and it exits 0; a second signal exits at
// once with 128 + the signal. Exit status 1: an error; 2: bad arguments;
// 3: training diverged (the last good checkpoint is kept).
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "opac/rl/checkpoint_description.hpp"
#include "opac/rl/progress_line.hpp"
#include "opac/rl/run_defaults.hpp"
#include "opac/rl/run_state.hpp"
#include "opac/rl/trainer.hpp"
#include "opac/sim/task_registry.hpp"
#include "opac/util/stop_signals.hpp"

namespace {

struct Options {
  std::string config;  // --config: a run's config.yaml, applied first
  std::string task;
  std::string preset = "opac_mean";
  std::string model;
  std::string resume;
  std::vector<std::pair<std::string, std::string>> trainer_fields;  // over run_trainer_config(task)
  std::vector<std::pair<std::string, std::string>> learner_fields;  // over run_learner_config(preset)
  bool print_config = false;
  std::string threads;  // "": the run default (kRunLearnerThreads)
};

// A bad command line: main() prints it with the usage and exits 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

[[noreturn]] void usage(const std::string& error) { throw UsageError(error); }

void print_usage(const std::string& error) {
  std::cerr << "opac_train: " << error << "\n"
            << "usage: opac_train --task NAME [--preset opac_mean|opac_median|sac|td3] [--seed S] [--steps N]\n"
               "         [--config RUN/config.yaml (a run's settings, remade; then the options over them)]\n"
               "         [--random-steps N] [--eval-interval N] [--eval-episodes N] [--threads N]\n"
               "         [--value-episodes N] [--value-horizon N]\n"
               "         [--output DIR] [--checkpoint-interval N] [--checkpoint-buffer] [--checkpoint-keep K]\n"
               "         [--resume FILE]\n"
               "         [--model FILE] [--set learner_field=value ...] [--progress-interval S] [--print-config]\n"
               "       opac_train --describe CHECKPOINT\n";
}

// A run's config.yaml (as open_logs writes it): its trainer and learner
// sections, each "key: value" line two spaces in.
struct ConfigFile {
  std::vector<std::pair<std::string, std::string>> trainer;
  std::string learner_lines;  // unindented, for learner_config_from_lines
  std::string preset;
};

ConfigFile read_config_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) usage("--config: cannot read '" + path + "'");
  ConfigFile c;
  std::string section;
  int n = 0;
  for (std::string line; std::getline(in, line);) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    if (line[0] != ' ') {
      section = line.substr(0, line.find(':'));
      continue;
    }
    const auto colon = line.find(':');
    if (line.compare(0, 2, "  ") != 0 || colon == std::string::npos) {
      usage("--config: " + path + ":" + std::to_string(n) + " is not a 'key: value' line of config.yaml");
    }
    const std::string key = line.substr(2, colon - 2);
    std::string value = line.substr(colon + 1);
    while (!value.empty() && value.front() == ' ') value.erase(value.begin());
    if (section == "trainer") {
      c.trainer.emplace_back(key, value);
    } else if (section == "learner") {
      if (key == "preset") c.preset = value;
      c.learner_lines += key + ": " + value + "\n";
    }
  }
  if (c.trainer.empty() || c.preset.empty()) usage("--config: " + path + " has no trainer and learner sections");
  return c;
}

std::string unquoted(std::string s) {
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
  return s;
}

// The config's settings go first, so that every other option overrides
// them; its output folder is dropped (the run that made it owns it).
void apply_config_file(Options& o) {
  const ConfigFile c = read_config_file(o.config);
  std::vector<std::pair<std::string, std::string>> trainer;
  for (const auto& [key, value] : c.trainer) {
    if (key == "task") {
      if (o.task.empty()) o.task = unquoted(value);
    } else if (key != "output_dir") {
      trainer.emplace_back(key, value);
    }
  }
  o.trainer_fields.insert(o.trainer_fields.begin(), trainer.begin(), trainer.end());
  o.preset = c.preset;
  opac::LearnerConfig learner;
  try {
    learner = opac::learner_config_from_lines(c.preset, c.learner_lines);
  } catch (const std::exception& e) {
    usage("--config: " + o.config + ": " + e.what());
  }
  // Every learner setting as the run had it (the precision variant and
  // threads included), then --threads and --set over them.
  std::vector<std::pair<std::string, std::string>> fields;
  std::istringstream yaml(learner.to_yaml());
  for (std::string line; std::getline(yaml, line);) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = line.substr(0, colon);
    if (key == "preset" || key == "obs_dim" || key == "act_dim" || key == "seed") continue;
    std::string value = line.substr(colon + 1);
    while (!value.empty() && value.front() == ' ') value.erase(value.begin());
    fields.emplace_back(key, value);
  }
  o.learner_fields.insert(o.learner_fields.begin(), fields.begin(), fields.end());
}

Options parse(int argc, char** argv) {
  Options o;
  auto value = [&](int& i) -> std::string {
    if (i + 1 >= argc) usage(std::string(argv[i]) + " needs a value");
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--config") o.config = value(i);
    else if (a == "--task") o.task = value(i);
    else if (a == "--preset") o.preset = value(i);
    else if (a == "--model") o.model = value(i);
    else if (a == "--resume") o.resume = value(i);
    else if (a == "--seed") o.trainer_fields.emplace_back("seed", value(i));
    else if (a == "--steps") o.trainer_fields.emplace_back("total_steps", value(i));
    else if (a == "--random-steps") o.trainer_fields.emplace_back("random_steps", value(i));
    else if (a == "--eval-interval") o.trainer_fields.emplace_back("eval_interval", value(i));
    else if (a == "--eval-episodes") o.trainer_fields.emplace_back("eval_episodes", value(i));
    else if (a == "--value-episodes") o.trainer_fields.emplace_back("value_episodes", value(i));
    else if (a == "--value-horizon") o.trainer_fields.emplace_back("value_horizon", value(i));
    else if (a == "--output") o.trainer_fields.emplace_back("output_dir", value(i));
    else if (a == "--checkpoint-interval") o.trainer_fields.emplace_back("checkpoint_interval", value(i));
    else if (a == "--checkpoint-buffer") o.trainer_fields.emplace_back("checkpoint_replay_buffer", "true");
    else if (a == "--print-config") o.print_config = true;
    else if (a == "--checkpoint-keep") o.trainer_fields.emplace_back("checkpoint_keep", value(i));
    else if (a == "--progress-interval") o.trainer_fields.emplace_back("progress_interval_s", value(i));
    else if (a == "--threads") o.threads = value(i);
    else if (a == "--set") {
      const std::string kv = value(i);
      const auto eq = kv.find('=');
      if (eq == std::string::npos) usage("--set takes field=value, got '" + kv + "'");
      o.learner_fields.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
    } else if (a == "-h" || a == "--help") usage("help");
    else usage("unknown option '" + a + "'");
  }
  if (!o.config.empty()) apply_config_file(o);
  if (o.task.empty()) usage("--task is required");
  return o;
}

constexpr int kDiverged = 3;

// Resumes from the newest generation of `path` that loads, saying which and
// why newer ones were refused; refuses a target below the checkpoint's step.
void resume(opac::Trainer& trainer, const std::string& path) {
  const opac::CheckpointChoice choice = trainer.load_latest_checkpoint(path);
  for (const std::string& why : choice.refused) std::cerr << "opac_train: skipped a damaged checkpoint: " << why << "\n";
  std::cerr << "opac_train: resumed from " << choice.path << " at step " << trainer.step() << "\n";
  if (!choice.note.empty()) std::cerr << "opac_train: note: " << choice.note << "\n";
  if (trainer.step() > trainer.config().total_steps) {
    usage("--steps " + std::to_string(trainer.config().total_steps) + " is below the step of the checkpoint (" +
          std::to_string(trainer.step()) + "); give --steps " + std::to_string(trainer.step()) + " or more");
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "--describe") {
    if (argc != 3) {
      print_usage("--describe takes one checkpoint file");
      return 2;
    }
    try {
      std::cout << opac::describe_checkpoint_json(argv[2]);
      return 0;
    } catch (const std::exception& e) {
      std::cerr << "opac_train: error: " << e.what() << "\n";
      return 1;
    }
  }
  try {
    // First, so that no signal of this run goes unhandled.
    opac::StopSignals signals("opac_train");
    Options o = parse(argc, argv);
    // Training steps the spec's randomisation; evaluations are nominal.
    auto train_env = opac::make_task(o.task, o.model, 0, true);
    // The same defaults as the agent node's (run_defaults.hpp), then the options.
    opac::LearnerConfig learner = opac::run_learner_config(o.preset, train_env->info().obs_dim, train_env->info().act_dim);
    for (const auto& [key, val] : o.learner_fields) learner.set(key, val);
    if (!o.threads.empty()) learner.set("threads", o.threads);
    if (!o.resume.empty() && std::none_of(o.learner_fields.begin(), o.learner_fields.end(),
                                          [](const auto& kv) { return kv.first == "precision"; })) {
      opac::resume_precision(o.resume, learner);
    }
    opac::TrainerConfig config = opac::run_trainer_config(train_env->info().name);
    for (const auto& [key, val] : o.trainer_fields) config.set(key, val);
    if (o.print_config) {
      learner.validate();
      config.validate();
      std::cout << opac::run_config_yaml(config, opac::fit_learner_config(learner, train_env->info(), config));
      return 0;
    }
    // Evaluations run on as many environments as the learner has threads
    // (validated first: 1 to 64), which wait while they run.
    learner.validate();
    std::vector<std::unique_ptr<opac::Environment>> eval_envs;
    std::vector<opac::Environment*> eval_env_list;
    for (int i = 0; i < learner.threads; ++i) {
      eval_envs.push_back(opac::make_task(o.task, o.model));
      eval_env_list.push_back(eval_envs.back().get());
    }
    opac::Trainer trainer(config, learner, *train_env, eval_env_list);
    if (!o.resume.empty()) resume(trainer, o.resume);
    const bool terminal = isatty(fileno(stderr)) != 0;
    opac::ProgressLine line(std::cerr, terminal);
    signals.on_stop([&](int signal) {
      std::cerr << (terminal ? "\n" : "") << "opac_train: " << opac::signal_name(signal)
                << ": stopping at the end of this episode, then a final checkpoint that resumes exactly (a second "
                   "signal exits at once)\n";
      trainer.request_stop_at_episode_end();
    });
    trainer.set_progress_callback([&](const opac::TrainerProgress& p) { line.show(p); });
    trainer.set_evaluation_callback([&](const opac::EvaluationResult& e) { line.evaluation(e); });
    trainer.set_checkpoint_callback([&](const opac::CheckpointReport& r) {
      if (r.error.empty() || trainer.diverged()) return;  // a divergence is told below
      line.finish();
      std::cerr << "opac_train: checkpoint at step " << r.step << " failed, training goes on and tries again at the "
                << "next interval: " << r.error << "\n";
    });
    if (trainer.step() < config.total_steps) trainer.train(0);
    line.finish();
    const opac::TrainerProgress p = trainer.progress();
    if (p.diverged) {
      std::cerr << "opac_train: " << p.divergence << "\nopac_train: no checkpoint of the diverged state was written; "
                << (p.last_checkpoint_step >= 0 ? "the last good one is of step " + std::to_string(p.last_checkpoint_step)
                                                : std::string("there was none this session"))
                << "\n";
      return kDiverged;
    }
    if (!config.output_dir.empty()) {
      // The final checkpoint, unless the last periodic one is of this step.
      if (p.last_checkpoint_step != trainer.step() || !p.last_checkpoint_error.empty()) trainer.save_run_checkpoint();
      if (trainer.step() >= config.total_steps) {
        std::ofstream done(config.output_dir + "/DONE");
        done << trainer.step() << "\n";
        if (!done.flush()) throw std::runtime_error("cannot write " + config.output_dir + "/DONE");
      }
    }
    if (signals.received() != 0) {
      std::cerr << "opac_train: stopped by " << opac::signal_name(signals.received()) << " at step " << trainer.step()
                << (config.output_dir.empty() ? std::string(" (no --output, no checkpoint)")
                                                 : "; final checkpoint " + trainer.default_checkpoint_path())
                << "\n";
    }
    return 0;
  } catch (const UsageError& e) {
    print_usage(e.what());
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "opac_train: error: " << e.what() << "\n";
    return 1;
  }
}
