#include "opac/training/run_defaults.hpp"

#include <map>
#include <sstream>
#include <stdexcept>

#include "opac/io/checkpoint_file.hpp"
#include "opac/nn/gemm_bf16.hpp"
#include "opac/training/run_state.hpp"

namespace opac {

int64_t paper_budget(const std::string& task) {
  static const std::map<std::string, int64_t> budgets = {
      {"hopper", 1000000},      {"inverted_pendulum", 1000000}, {"ant", 3000000},
      {"half_cheetah", 3000000}, {"walker2d", 3000000},          {"humanoid", 10000000}};
  const auto it = budgets.find(task);
  return it == budgets.end() ? 1000000 : it->second;
}

LearnerConfig run_learner_config(const std::string& preset, int obs_dim, int act_dim) {
  LearnerConfig c = LearnerConfig::preset_config(preset, obs_dim, act_dim);
  c.threads = kRunLearnerThreads;
  use_run_precision(c);
  return c;
}

void use_run_precision(LearnerConfig& c) { c.set("precision", bf16::support().ok ? "bf16_fp32_edges" : "fp32"); }

void resume_precision(const std::string& checkpoint, LearnerConfig& c) {
  LearnerConfig trained;
  try {
    trained = checkpoint_learner_config(summarize_run_state(read_checkpoint_file(checkpoint)).state);
  } catch (const std::exception&) {
    return;
  }
  if (trained.precision == Precision::kBf16 && !bf16::support().ok) {
    c.set("precision", "fp32");
    return;
  }
  c.set("precision", precision_name(trained));
  c.bf16_fp32_actor_gradient = trained.bf16_fp32_actor_gradient;
}

TrainerConfig run_trainer_config(const std::string& task) {
  TrainerConfig c;
  c.task = task;
  c.total_steps = paper_budget(task);
  c.checkpoint_interval = kRunCheckpointInterval;
  return c;
}

LearnerConfig fit_learner_config(LearnerConfig c, const EnvironmentInfo& info, const TrainerConfig& t) {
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

std::string run_config_yaml(const TrainerConfig& trainer, const LearnerConfig& learner) {
  std::ostringstream yaml;
  yaml << "trainer:\n";
  std::istringstream t(trainer.to_yaml());
  for (std::string line; std::getline(t, line);) yaml << "  " << line << "\n";
  yaml << "learner:\n";
  std::istringstream l(learner.to_yaml());
  for (std::string line; std::getline(l, line);) yaml << "  " << line << "\n";
  return yaml.str();
}

std::string run_config_json(const TrainerConfig& trainer, const LearnerConfig& learner) {
  return "{\"trainer\": {" + TrainerConfig::settings().json_members(trainer) + "},\n \"learner\": {" +
         learner.json_members() + "}}\n";
}

}  // namespace opac
