// opac_train: the headless trainer. The same trainer loop as the opac_agent
// node, over the in-process MuJoCo task, with no ROS master.
//
// usage: opac_train --task NAME|SPEC.yaml [--preset opac_mean] [--model PATH] [--resume CHECKPOINT]
//          [--TRAINER-SETTING VALUE ...] [--set [trainer.|learner.]field=value ...]
//          [--print-config [--json]]
//        opac_train --config RUN/config.yaml --output DIR [any option above]
//        opac_train --describe CHECKPOINT
//        opac_train --list-presets
//
// Every option that sets something names a setting of the trainer's or the
// learner's table (TrainerConfig::settings(), LearnerConfig::settings()):
// each trainer setting is an option of its name with dashes (--random-steps,
// --eval-interval, --updates-per-step, --replay-capacity, ...), with the
// short forms --steps (total_steps), --output (output_dir),
// --checkpoint-buffer (checkpoint_replay_buffer = true) and
// --progress-interval (progress_interval_s); --threads is the learner's.
// --set takes any field of either table ("trainer.seed", "learner.hidden",
// or a bare name: the learner's where it has one). --help lists them all.
//
// --config remakes a run as it was made: every trainer and learner setting
// of that run's config.yaml (its task, preset, seed, budget, precision,
// threads, ...), then the other options over it (e.g. a shorter --steps).
// The config's own output folder is never written: give --output.
//
// Defaults: the preset's learner settings with 2 threads, the task's paper
// budget (--steps), a checkpoint every 50,000 steps: the same as the agent
// node's (run_defaults.hpp). --print-config prints the trainer and learner
// sections of the config.yaml the run would write (with --json, the same as
// one JSON object {"trainer": {...}, "learner": {...}}, every value typed),
// and exits. --list-presets prints the presets' names, one a line.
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
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "opac/training/checkpoint_description.hpp"
#include "opac/training/progress_line.hpp"
#include "opac/training/run_defaults.hpp"
#include "opac/training/run_state.hpp"
#include "opac/training/trainer.hpp"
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
  bool json = false;  // --print-config as JSON
};

// A bad command line: main() prints it with the usage and exits 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

[[noreturn]] void usage(const std::string& error) { throw UsageError(error); }

// An option that sets one setting: every trainer setting as --NAME with
// dashes (--random-steps N), the short forms runs have always used, and the
// learner's --threads. `value` is what a switch sets (--checkpoint-buffer);
// "" for an option that takes one.
struct SettingOption {
  std::string flag;
  bool learner;
  std::string key;
  std::string value;
};

std::string dashed(std::string name) {
  std::replace(name.begin(), name.end(), '_', '-');
  return name;
}

const std::vector<SettingOption>& setting_options() {
  static const std::vector<SettingOption> options = [] {
    std::vector<SettingOption> o = {{"--steps", false, "total_steps", ""},
                                    {"--output", false, "output_dir", ""},
                                    {"--checkpoint-buffer", false, "checkpoint_replay_buffer", "true"},
                                    {"--progress-interval", false, "progress_interval_s", ""},
                                    {"--threads", true, "threads", ""}};
    // --task names a task or a spec file; the trainer's task is that spec's name.
    for (const auto& s : opac::TrainerConfig::settings().settings()) {
      if (s.name != "task") o.push_back({"--" + dashed(s.name), false, s.name, ""});
    }
    return o;
  }();
  return options;
}

const SettingOption* find_setting_option(const std::string& flag) {
  for (const SettingOption& o : setting_options()) {
    if (o.flag == flag) return &o;
  }
  return nullptr;
}

// Learner fields a run sets itself: the task's sizes, and the seed, which
// is the trainer's (--seed).
bool run_sets_learner_field(const std::string& key) { return key == "obs_dim" || key == "act_dim" || key == "seed"; }

// --set KEY=VALUE: "trainer.KEY", "learner.KEY", or a bare KEY, which is
// the learner's when it has one (but seed, the run's), else the trainer's.
void add_set(Options& o, const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos) usage("--set takes field=value, got '" + kv + "'");
  std::string key = kv.substr(0, eq);
  const std::string value = kv.substr(eq + 1);
  const auto& learner = opac::LearnerConfig::settings();
  const auto& trainer = opac::TrainerConfig::settings();
  int section = 0;  // 1 learner, 2 trainer
  if (key.rfind("learner.", 0) == 0) {
    key.erase(0, 8);
    section = 1;
  } else if (key.rfind("trainer.", 0) == 0) {
    key.erase(0, 8);
    section = 2;
  } else {
    section = learner.find(key) != nullptr && !run_sets_learner_field(key) ? 1 : trainer.find(key) != nullptr ? 2 : 1;
  }
  if (section == 1 && run_sets_learner_field(key)) {
    usage("--set learner." + key + ": a run sets it (the task's sizes; the seed is the trainer's: --seed)");
  }
  if (section == 2 && key == "task") usage("--set trainer.task: the task is --task's");
  (section == 1 ? o.learner_fields : o.trainer_fields).emplace_back(key, value);
}

// Every setting of `table`, with the options that set it.
template <typename Config>
void print_setting_lines(std::ostream& out, const opac::SettingTable<Config>& table) {
  for (const auto& s : table.settings()) {
    std::string flags;
    for (const SettingOption& o : setting_options()) {
      if (o.key == s.name && o.learner == std::is_same<Config, opac::LearnerConfig>::value) {
        flags += (flags.empty() ? "" : ", ") + o.flag + (o.value.empty() ? "" : " (= " + o.value + ")");
      }
    }
    out << "  " << s.name << (flags.empty() ? "" : " [" + flags + "]") << ": " << s.kind << "; " << s.help << "\n";
  }
}

void print_usage(const std::string& error) {
  std::cerr << "opac_train: " << error << "\n"
            << "usage: opac_train --task NAME|SPEC.yaml [--preset " << [] {
                 std::string names;
                 for (const auto& p : opac::LearnerConfig::preset_names()) names += (names.empty() ? "" : "|") + p;
                 return names;
               }() << "] [--model FILE] [--resume FILE]\n"
               "         [--config RUN/config.yaml (a run's settings, remade; then the options over them)]\n"
               "         [--TRAINER-SETTING VALUE ...] [--set [trainer.|learner.]field=value ...]\n"
               "         [--print-config [--json]]\n"
               "       opac_train --describe CHECKPOINT\n"
               "       opac_train --list-presets\n";
  if (error != "help") {
    std::cerr << "(--help lists every setting)\n";
    return;
  }
  std::cerr << "trainer settings (--set trainer.NAME=VALUE, or its option):\n";
  print_setting_lines(std::cerr, opac::TrainerConfig::settings());
  std::cerr << "learner settings (--set NAME=VALUE; the preset's, then these):\n";
  print_setting_lines(std::cerr, opac::LearnerConfig::settings());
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
  std::string section, lines;
  int n = 0;
  // Split into sections; each section's lines are read as settings.
  const auto end_section = [&] {
    for (const auto& [key, value] : opac::read_setting_lines(lines, 2)) {
      if (section == "trainer") {
        c.trainer.emplace_back(key, value);
      } else if (section == "learner") {
        if (key == "preset") c.preset = value;
        c.learner_lines += key + ": " + value + "\n";
      }
    }
    lines.clear();
  };
  for (std::string line; std::getline(in, line);) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    if (line[0] != ' ') {
      end_section();
      section = line.substr(0, line.find(':'));
      continue;
    }
    if (line.compare(0, 2, "  ") != 0 || line.find(':') == std::string::npos) {
      usage("--config: " + path + ":" + std::to_string(n) + " is not a 'key: value' line of config.yaml");
    }
    lines += line + "\n";
  }
  end_section();
  if (c.trainer.empty() || c.preset.empty()) usage("--config: " + path + " has no trainer and learner sections");
  return c;
}

// The config's settings go first, so that every other option overrides
// them; its output folder is dropped (the run that made it owns it).
void apply_config_file(Options& o) {
  const ConfigFile c = read_config_file(o.config);
  std::vector<std::pair<std::string, std::string>> trainer;
  for (const auto& [key, value] : c.trainer) {
    if (key == "task") {
      if (o.task.empty()) o.task = opac::trim_setting_text(value);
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
  for (const auto& s : opac::LearnerConfig::settings().settings()) {
    if (!run_sets_learner_field(s.name)) fields.emplace_back(s.name, opac::LearnerConfig::settings().text(learner, s.name));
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
    if (const SettingOption* s = find_setting_option(a)) {
      const std::string v = s->value.empty() ? value(i) : s->value;
      (s->learner ? o.learner_fields : o.trainer_fields).emplace_back(s->key, v);
    } else if (a == "--config") o.config = value(i);
    else if (a == "--task") o.task = value(i);
    else if (a == "--preset") o.preset = value(i);
    else if (a == "--model") o.model = value(i);
    else if (a == "--resume") o.resume = value(i);
    else if (a == "--print-config") o.print_config = true;
    else if (a == "--json") o.json = true;
    else if (a == "--set") add_set(o, value(i));
    else if (a == "-h" || a == "--help") usage("help");
    else usage("unknown option '" + a + "'");
  }
  if (o.json && !o.print_config) usage("--json goes with --print-config");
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
  if (argc == 2 && std::string(argv[1]) == "--list-presets") {
    for (const auto& name : opac::LearnerConfig::preset_names()) std::cout << name << "\n";
    return 0;
  }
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
    if (!o.resume.empty() && std::none_of(o.learner_fields.begin(), o.learner_fields.end(),
                                          [](const auto& kv) { return kv.first == "precision"; })) {
      opac::resume_precision(o.resume, learner);
    }
    opac::TrainerConfig config = opac::run_trainer_config(train_env->info().name);
    for (const auto& [key, val] : o.trainer_fields) config.set(key, val);
    if (o.print_config) {
      learner.validate();
      config.validate();
      const opac::LearnerConfig fitted = opac::fit_learner_config(learner, train_env->info(), config);
      std::cout << (o.json ? opac::run_config_json(config, fitted) : opac::run_config_yaml(config, fitted));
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
