// opac_train: the headless trainer. The same trainer loop as the opac_agent
// node, over the in-process MuJoCo task, with no ROS master.
//
// usage: opac_train --task NAME [--preset opac_mean] [--seed 0] [--steps N]
//          [--random-steps 10000] [--eval-interval 5000] [--eval-episodes 20]
//          [--value-episodes 5] [--value-horizon 300]
//          [--threads 2] [--output DIR] [--checkpoint-interval N]
//          [--checkpoint-buffer] [--resume CHECKPOINT] [--model PATH]
//          [--set learner_field=value ...] [--progress-interval S]
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "opac/rl/progress_line.hpp"
#include "opac/rl/trainer.hpp"
#include "opac/sim/task_registry.hpp"

namespace {

struct Options {
  std::string task;
  std::string preset = "opac_mean";
  std::string model;
  std::string resume;
  opac::TrainerConfig trainer;
  std::vector<std::pair<std::string, std::string>> learner_fields;
  int threads = 2;
};

[[noreturn]] void usage(const std::string& error) {
  std::cerr << "opac_train: " << error << "\n"
            << "usage: opac_train --task NAME [--preset opac_mean|opac_median|sac|td3] [--seed S] [--steps N]\n"
               "         [--random-steps N] [--eval-interval N] [--eval-episodes N] [--threads N]\n"
               "         [--value-episodes N] [--value-horizon N]\n"
               "         [--output DIR] [--checkpoint-interval N] [--checkpoint-buffer] [--resume FILE]\n"
               "         [--model FILE] [--set learner_field=value ...] [--progress-interval S]\n";
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  o.trainer.checkpoint_interval = 100000;
  auto value = [&](int& i) -> std::string {
    if (i + 1 >= argc) usage(std::string(argv[i]) + " needs a value");
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--task") o.task = value(i);
    else if (a == "--preset") o.preset = value(i);
    else if (a == "--model") o.model = value(i);
    else if (a == "--resume") o.resume = value(i);
    else if (a == "--seed") o.trainer.set("seed", value(i));
    else if (a == "--steps") o.trainer.set("total_steps", value(i));
    else if (a == "--random-steps") o.trainer.set("random_steps", value(i));
    else if (a == "--eval-interval") o.trainer.set("eval_interval", value(i));
    else if (a == "--eval-episodes") o.trainer.set("eval_episodes", value(i));
    else if (a == "--value-episodes") o.trainer.set("value_episodes", value(i));
    else if (a == "--value-horizon") o.trainer.set("value_horizon", value(i));
    else if (a == "--output") o.trainer.set("output_dir", value(i));
    else if (a == "--checkpoint-interval") o.trainer.set("checkpoint_interval", value(i));
    else if (a == "--checkpoint-buffer") o.trainer.checkpoint_replay_buffer = true;
    else if (a == "--progress-interval") o.trainer.set("progress_interval_s", value(i));
    else if (a == "--threads") o.threads = std::atoi(value(i).c_str());
    else if (a == "--set") {
      const std::string kv = value(i);
      const auto eq = kv.find('=');
      if (eq == std::string::npos) usage("--set takes field=value, got '" + kv + "'");
      o.learner_fields.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
    } else if (a == "-h" || a == "--help") usage("help");
    else usage("unknown option '" + a + "'");
  }
  if (o.task.empty()) usage("--task is required");
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    Options o = parse(argc, argv);
    auto train_env = opac::make_task(o.task, o.model);
    auto eval_env = opac::make_task(o.task, o.model);
    opac::LearnerConfig learner = opac::LearnerConfig::preset_config(o.preset, train_env->info().obs_dim,
                                                                     train_env->info().act_dim);
    learner.threads = o.threads;
    for (const auto& [key, val] : o.learner_fields) learner.set(key, val);
    o.trainer.task = o.task;
    opac::Trainer trainer(o.trainer, learner, *train_env, *eval_env);
    if (!o.resume.empty()) {
      const std::string note = trainer.load_checkpoint(o.resume);
      std::cerr << "opac_train: resumed from " << o.resume << " at step " << trainer.step() << "\n";
      if (!note.empty()) std::cerr << "opac_train: note: " << note << "\n";
    }
    opac::ProgressLine line(std::cerr, isatty(fileno(stderr)) != 0);
    trainer.set_progress_callback([&](const opac::TrainerProgress& p) { line.show(p); });
    trainer.set_evaluation_callback([&](const opac::EvaluationResult& e) { line.evaluation(e); });
    if (trainer.step() < o.trainer.total_steps) trainer.train(0);
    line.finish();
    if (!o.trainer.output_dir.empty()) {
      trainer.save_checkpoint(trainer.default_checkpoint_path(), o.trainer.checkpoint_replay_buffer);
      std::ofstream(o.trainer.output_dir + "/DONE") << trainer.step() << "\n";
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "opac_train: error: " << e.what() << "\n";
    return 1;
  }
}
