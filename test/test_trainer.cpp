// The trainer loop (src/training/trainer.cpp) and the checkpoint container
// (src/io/checkpoint_file.cpp) on the in-process InvertedPendulum task with
// small networks and short runs.
//
//   Config*        TrainerConfig::validate / set, LearnerConfig::set
//   ShortRun       step counts, periodic evaluations, the random_steps phase,
//                  train(0), completion, the run files (config.yaml,
//                  eval.csv, episodes.csv), periodic checkpoints
//   Determinism    same seed: same evaluations and learner bytes; other
//                  seed: different
//   Evaluate       the evaluation protocol and that it leaves training alone
//   Checkpoint*    save / load round trips with and without the replay
//                  buffer, exact continuation, atomic writes, bad loads
//   WhileTraining  refusals from inside the progress callback, request_stop,
//                  a stopped and resumed run equals an unstopped one
//   Environments   the trainer refuses one object for both roles and an
//                  evaluation environment of another task
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "opac/io/checkpoint_file.hpp"
#include "opac/learner/learner.hpp"
#include "opac/learner/learner_config.hpp"
#include "opac/training/run_state.hpp"
#include "opac/training/trainer.hpp"
#include "opac/sim/task_registry.hpp"
#include "opac/util/code_version.hpp"
#include "core_test_support.hpp"
#include "trainer_rig.hpp"

namespace opac {
namespace {

namespace fs = std::filesystem;
using opac_test::contains;
using opac_test::expect_throw_with;
using opac_test::read_bytes;
using opac_test::temp_files;
using opac_test::TempDir;
using opac_test::write_bytes;
using opac_test::kEpisodeLimit;
using opac_test::Rig;
using opac_test::small_config;
using opac_test::small_learner;

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, sep);) parts.push_back(item);
  return parts;
}

void expect_same_evaluation(const EvaluationResult& a, const EvaluationResult& b) {
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.returns, b.returns);
  EXPECT_EQ(a.lengths, b.lengths);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.std, b.std);
  EXPECT_EQ(a.min, b.min);
  EXPECT_EQ(a.max, b.max);
}

// The summary statistics of an evaluation recomputed from its returns.
void expect_consistent(const EvaluationResult& e, int episodes) {
  ASSERT_EQ(e.returns.size(), static_cast<size_t>(episodes));
  ASSERT_EQ(e.lengths.size(), static_cast<size_t>(episodes));
  double sum = 0, lo = e.returns[0], hi = e.returns[0];
  for (double r : e.returns) {
    sum += r;
    lo = std::min(lo, r);
    hi = std::max(hi, r);
  }
  const double mean = sum / episodes;
  double sq = 0;
  for (double r : e.returns) sq += (r - mean) * (r - mean);
  const double std = std::sqrt(sq / episodes);  // population std
  EXPECT_NEAR(e.mean, mean, 1e-9 * std::max(1.0, std::abs(mean)));
  EXPECT_NEAR(e.std, std, 1e-9 * std::max(1.0, std));
  EXPECT_EQ(e.min, lo);
  EXPECT_EQ(e.max, hi);
  for (int i = 0; i < episodes; ++i) {
    // InvertedPendulum pays 1 per step.
    EXPECT_EQ(e.returns[i], static_cast<double>(e.lengths[i])) << "episode " << i;
    EXPECT_GE(e.lengths[i], 1);
    EXPECT_LE(e.lengths[i], kEpisodeLimit);
  }
}

// ---------------------------------------------------------------------------
// Configuration
// ---------------------------------------------------------------------------

TEST(ConfigTrainer, DefaultsAndSmallConfigAreValid) {
  EXPECT_NO_THROW(TrainerConfig().validate());
  EXPECT_EQ(TrainerConfig().checkpoint_keep, 3);
  EXPECT_NO_THROW(small_config().validate());
}

TEST(ConfigTrainer, ValidateRefusesEachBadFieldNamingIt) {
  struct Case {
    const char* field;
    void (*spoil)(TrainerConfig&);
  };
  const Case cases[] = {
      {"total_steps", [](TrainerConfig& c) { c.total_steps = 0; }},
      {"total_steps", [](TrainerConfig& c) { c.total_steps = -5; }},
      {"random_steps", [](TrainerConfig& c) { c.random_steps = -1; }},
      {"updates_per_step", [](TrainerConfig& c) { c.updates_per_step = 0; }},
      {"updates_per_step", [](TrainerConfig& c) { c.updates_per_step = -2; }},
      {"eval_interval", [](TrainerConfig& c) { c.eval_interval = -1; }},
      {"eval_episodes", [](TrainerConfig& c) { c.eval_episodes = 0; }},
      {"checkpoint_interval", [](TrainerConfig& c) { c.checkpoint_interval = -1; }},
      {"checkpoint_keep", [](TrainerConfig& c) { c.checkpoint_keep = 0; }},
      {"checkpoint_keep", [](TrainerConfig& c) { c.checkpoint_keep = 1001; }},
      {"replay_capacity", [](TrainerConfig& c) { c.replay_capacity = 0; }},
      {"progress_interval_s", [](TrainerConfig& c) { c.progress_interval_s = 0; }},
      {"progress_interval_s", [](TrainerConfig& c) { c.progress_interval_s = -1; }},
      {"progress_interval_s", [](TrainerConfig& c) { c.progress_interval_s = std::nan(""); }},
      {"progress_interval_s", [](TrainerConfig& c) { c.progress_interval_s = INFINITY; }},
  };
  for (const Case& k : cases) {
    TrainerConfig c = small_config();
    k.spoil(c);
    SCOPED_TRACE(k.field);
    expect_throw_with<std::invalid_argument>([&] { c.validate(); }, {k.field});
  }
  // Zero is fine where it means "never" or "no random phase".
  TrainerConfig c = small_config();
  c.random_steps = 0;
  c.eval_interval = 0;
  c.checkpoint_interval = 0;
  EXPECT_NO_THROW(c.validate());
}

TEST(ConfigTrainer, TrainerConstructorValidates) {
  auto a = make_task("inverted_pendulum", "", kEpisodeLimit);
  auto b = make_task("inverted_pendulum", "", kEpisodeLimit);
  TrainerConfig c = small_config();
  c.eval_episodes = 0;
  expect_throw_with<std::invalid_argument>([&] { Trainer t(c, small_learner(), *a, *b); }, {"eval_episodes"});
}

TEST(ConfigTrainer, SetParsesEveryField) {
  TrainerConfig c;
  c.set("task", "hopper");
  c.set("total_steps", "1234");
  c.set("random_steps", "0");
  c.set("updates_per_step", "3");
  c.set("eval_interval", "0");
  c.set("eval_episodes", "7");
  c.set("checkpoint_interval", "500");
  c.set("checkpoint_replay_buffer", "true");
  c.set("checkpoint_keep", "5");
  c.set("replay_capacity", "999");
  c.set("seed", "42");
  c.set("output_dir", "/tmp/somewhere");
  c.set("progress_interval_s", "0.25");
  EXPECT_EQ(c.task, "hopper");
  EXPECT_EQ(c.total_steps, 1234);
  EXPECT_EQ(c.random_steps, 0);
  EXPECT_EQ(c.updates_per_step, 3);
  EXPECT_EQ(c.eval_interval, 0);
  EXPECT_EQ(c.eval_episodes, 7);
  EXPECT_EQ(c.checkpoint_interval, 500);
  EXPECT_TRUE(c.checkpoint_replay_buffer);
  EXPECT_EQ(c.checkpoint_keep, 5);
  EXPECT_EQ(c.replay_capacity, 999u);
  EXPECT_EQ(c.seed, 42u);
  EXPECT_EQ(c.output_dir, "/tmp/somewhere");
  EXPECT_DOUBLE_EQ(c.progress_interval_s, 0.25);
  c.set("checkpoint_replay_buffer", "false");
  EXPECT_FALSE(c.checkpoint_replay_buffer);
  EXPECT_NO_THROW(c.validate());

  // to_yaml writes every field.
  const std::string yaml = c.to_yaml();
  for (const char* key : {"task", "total_steps", "random_steps", "updates_per_step", "eval_interval", "eval_episodes",
                          "checkpoint_interval", "checkpoint_replay_buffer", "checkpoint_keep", "replay_capacity",
                          "seed", "output_dir",
                          "progress_interval_s"}) {
    EXPECT_TRUE(contains(yaml, std::string(key) + ": ")) << key;
  }
}

TEST(ConfigTrainer, SetRefusesUnknownKeysAndBadValuesChangingNothing) {
  const TrainerConfig before = small_config();
  struct Case {
    const char* key;
    const char* value;
  };
  const Case cases[] = {
      {"total_steps", "0"},        {"total_steps", "abc"},       {"total_steps", ""},
      {"total_steps", "10x"},      {"total_steps", "1.5"},       {"random_steps", "-1"},
      {"updates_per_step", "0"},   {"eval_interval", "-3"},      {"eval_episodes", "0"},
      {"eval_episodes", "two"},    {"checkpoint_interval", "-1"}, {"checkpoint_replay_buffer", "maybe"},
      {"checkpoint_replay_buffer", "2"}, {"checkpoint_keep", "0"}, {"checkpoint_keep", "1001"},
      {"checkpoint_keep", "2.5"},  {"replay_capacity", "0"}, {"seed", "-1"},
      {"seed", "x"},               {"progress_interval_s", "0"}, {"progress_interval_s", "-1"},
      {"progress_interval_s", "abc"}, {"progress_interval_s", "1s"},
  };
  for (const Case& k : cases) {
    TrainerConfig c = before;
    SCOPED_TRACE(std::string(k.key) + " = '" + k.value + "'");
    expect_throw_with<std::invalid_argument>([&] { c.set(k.key, k.value); }, {k.key});
    EXPECT_EQ(c.to_yaml(), before.to_yaml());
  }
  TrainerConfig c = before;
  expect_throw_with<std::invalid_argument>([&] { c.set("nope", "1"); }, {"nope"});
  expect_throw_with<std::invalid_argument>([&] { c.set("batch_size", "32"); }, {"batch_size"});  // a learner field
  EXPECT_EQ(c.to_yaml(), before.to_yaml());
}

// One parser of booleans for every setting: the trainer's and the
// learner's fields take the same spellings.
TEST(ConfigTrainer, BooleansReadAsTheLearnersDo) {
  for (const char* yes : {"true", "True", "yes", "1"}) {
    TrainerConfig t = small_config();
    LearnerConfig l = LearnerConfig::preset_config("opac_mean", 4, 1);
    t.set("checkpoint_replay_buffer", yes);
    l.set("entropy", "false");
    l.set("entropy", yes);
    EXPECT_TRUE(t.checkpoint_replay_buffer) << yes;
    EXPECT_TRUE(l.entropy) << yes;
  }
  for (const char* no : {"false", "False", "no", "0"}) {
    TrainerConfig t = small_config();
    LearnerConfig l = LearnerConfig::preset_config("opac_mean", 4, 1);
    t.set("checkpoint_replay_buffer", "true");
    t.set("checkpoint_replay_buffer", no);
    l.set("entropy", no);
    EXPECT_FALSE(t.checkpoint_replay_buffer) << no;
    EXPECT_FALSE(l.entropy) << no;
  }
}

// The int fields must not wrap: 2^32 + 1 is not a valid eval_episodes (it
// would silently become 1), nor 2^32 a valid updates_per_step.
TEST(ConfigTrainer, SetRefusesIntegersOutOfRangeOfTheField) {
  TrainerConfig c = small_config();
  const TrainerConfig before = c;
  expect_throw_with<std::invalid_argument>([&] { c.set("eval_episodes", "4294967297"); }, {"eval_episodes"});
  EXPECT_EQ(c.eval_episodes, before.eval_episodes);
  expect_throw_with<std::invalid_argument>([&] { c.set("updates_per_step", "4294967297"); }, {"updates_per_step"});
  EXPECT_EQ(c.updates_per_step, before.updates_per_step);
}

TEST(ConfigLearner, SetParsesAndRefuses) {
  LearnerConfig c = LearnerConfig::preset_config("opac_mean", 4, 1);
  c.set("hidden", "64,64");
  EXPECT_EQ(c.hidden, (std::vector<int>{64, 64}));
  c.set("hidden", "[32, 16, 8]");
  EXPECT_EQ(c.hidden, (std::vector<int>{32, 16, 8}));
  c.set("gamma", "0.5");
  EXPECT_DOUBLE_EQ(c.gamma, 0.5);
  c.set("batch_size", "64");
  EXPECT_EQ(c.batch_size, 64);
  c.set("entropy", "false");
  EXPECT_FALSE(c.entropy);
  c.set("seed", "9");
  EXPECT_EQ(c.seed, 9u);

  const std::string before = c.to_yaml();
  expect_throw_with<std::invalid_argument>([&] { c.set("gamma", "abc"); }, {"gamma", "abc"});
  expect_throw_with<std::invalid_argument>([&] { c.set("gamma", "0.9x"); }, {"gamma"});
  expect_throw_with<std::invalid_argument>([&] { c.set("nope", "1"); }, {"nope"});
  expect_throw_with<std::invalid_argument>([&] { c.set("batch_size", "1.5"); }, {"batch_size"});
  expect_throw_with<std::invalid_argument>([&] { c.set("batch_size", "99999999999"); }, {"batch_size"});
  expect_throw_with<std::invalid_argument>([&] { c.set("hidden", "64,x"); }, {"hidden"});
  expect_throw_with<std::invalid_argument>([&] { c.set("hidden", "[]"); }, {"hidden"});
  expect_throw_with<std::invalid_argument>([&] { c.set("entropy", "maybe"); }, {"entropy"});
  expect_throw_with<std::invalid_argument>([&] { c.set("actor_kind", "banana"); }, {"actor_kind"});
  expect_throw_with<std::invalid_argument>([&] { c.set("seed", "-1"); }, {"seed"});
  EXPECT_EQ(c.to_yaml(), before);
}

// Every field name is settable from the text to_yaml writes, and setting
// them all on another preset reproduces the configuration.
TEST(ConfigLearner, EveryFieldRoundTripsThroughSet) {
  LearnerConfig source = LearnerConfig::preset_config("td3", 11, 3);
  source.hidden = {48, 24};
  source.gamma = 0.987654321;
  source.batch_size = 77;
  source.seed = 123;
  std::map<std::string, std::string> values;
  for (const auto& line : split(source.to_yaml(), '\n')) {
    const auto colon = line.find(": ");
    ASSERT_NE(colon, std::string::npos) << line;
    values[line.substr(0, colon)] = line.substr(colon + 2);
  }
  LearnerConfig copy = LearnerConfig::preset_config("sac", 11, 3);
  copy.preset = source.preset;
  for (const auto& name : LearnerConfig::field_names()) {
    ASSERT_TRUE(values.count(name)) << "to_yaml lacks " << name;
    copy.set(name, values[name]);
  }
  EXPECT_EQ(copy.to_yaml(), source.to_yaml());
}

// ---------------------------------------------------------------------------
// A short run
// ---------------------------------------------------------------------------

TEST(ShortRun, StepsEvaluationsRandomPhaseAndFiles) {
  TempDir dir;
  TrainerConfig config = small_config();
  config.output_dir = dir.file("run");  // created by the trainer
  config.progress_interval_s = 1e-9;     // a progress report after every step
  Rig rig(config, small_learner());
  Trainer& t = *rig;
  EXPECT_EQ(t.config().task, "inverted_pendulum");  // filled in from the environment
  EXPECT_EQ(t.step(), 0);
  EXPECT_TRUE(t.evaluations().empty());

  int64_t reports = 0, random_phase_reports = 0;
  int64_t last_step = -1;
  bool monotone = true;
  std::vector<int64_t> targets;
  t.set_progress_callback([&](const TrainerProgress& p) {
    ++reports;
    if (p.step < config.random_steps) {
      ++random_phase_reports;
      EXPECT_EQ(p.updates, 0) << "update before random_steps at step " << p.step;
    } else {
      // From random_steps on: updates_per_step updates per step.
      EXPECT_EQ(p.updates, (p.step - config.random_steps + 1) * config.updates_per_step) << "step " << p.step;
    }
    if (p.step < last_step) monotone = false;
    last_step = p.step;
    if (p.training) targets.push_back(p.target_step);
    EXPECT_EQ(p.total_steps, config.total_steps);
  });
  int evaluation_callbacks = 0;
  t.set_evaluation_callback([&](const EvaluationResult&) { ++evaluation_callbacks; });

  // First chunk: stops inside the random phase.
  EXPECT_EQ(t.train(config.random_steps - 1), config.random_steps - 1);
  EXPECT_EQ(t.step(), config.random_steps - 1);
  EXPECT_EQ(t.progress().updates, 0);
  EXPECT_FALSE(t.training());
  // Second chunk: the step that reaches random_steps is the first to update.
  EXPECT_EQ(t.train(1), 1);
  EXPECT_EQ(t.progress().updates, config.updates_per_step);
  // train(0): the rest of the run.
  EXPECT_EQ(t.train(0), config.total_steps - config.random_steps);
  EXPECT_EQ(t.step(), config.total_steps);
  EXPECT_THROW(t.train(1), std::logic_error);
  EXPECT_THROW(t.train(0), std::logic_error);
  EXPECT_THROW(t.train(-1), std::invalid_argument);
  EXPECT_EQ(t.step(), config.total_steps);

  EXPECT_GT(reports, 3);
  EXPECT_GT(random_phase_reports, 0);
  EXPECT_TRUE(monotone);
  for (int64_t target : targets) EXPECT_LE(target, config.total_steps);

  const TrainerProgress p = t.progress();
  EXPECT_EQ(p.step, config.total_steps);
  EXPECT_EQ(p.updates, (config.total_steps - config.random_steps + 1) * config.updates_per_step);
  EXPECT_FALSE(p.training);
  EXPECT_GT(p.episodes, 0);
  EXPECT_TRUE(p.has_evaluation);

  // Periodic evaluations at every eval_interval steps.
  const auto evals = t.evaluations();
  ASSERT_EQ(evals.size(), static_cast<size_t>(config.total_steps / config.eval_interval));
  EXPECT_EQ(evaluation_callbacks, static_cast<int>(evals.size()));
  for (size_t i = 0; i < evals.size(); ++i) {
    SCOPED_TRACE("evaluation " + std::to_string(i));
    EXPECT_EQ(evals[i].step, static_cast<int64_t>(i + 1) * config.eval_interval);
    expect_consistent(evals[i], config.eval_episodes);
    if (i > 0) {
      EXPECT_GE(evals[i].wall_s, evals[i - 1].wall_s);
    }
  }
  expect_same_evaluation(p.last_evaluation, evals.back());

  // config.yaml: the trainer's and every learner field, and the preset.
  const std::string yaml = read_text(config.output_dir + "/config.yaml");
  ASSERT_FALSE(yaml.empty());
  EXPECT_TRUE(contains(yaml, "code_version: " + std::string(code_version()) + "\n"));
  EXPECT_NE(std::string(code_version()), "");
  EXPECT_TRUE(contains(yaml, "task: inverted_pendulum"));
  EXPECT_TRUE(contains(yaml, "total_steps: 600"));
  EXPECT_TRUE(contains(yaml, "preset: opac_mean"));
  EXPECT_TRUE(contains(yaml, "hidden: [32, 32]"));
  for (const auto& name : LearnerConfig::field_names()) {
    EXPECT_TRUE(contains(yaml, name + ": ")) << "config.yaml lacks " << name;
  }

  // eval.csv: the header and one row per evaluation.
  const auto eval_lines = lines_of(config.output_dir + "/eval.csv");
  ASSERT_EQ(eval_lines.size(), evals.size() + 1);
  EXPECT_EQ(eval_lines[0], "step,mean,std,min,max,wall_s,load_per_core");
  for (size_t i = 0; i < evals.size(); ++i) {
    const auto cols = split(eval_lines[i + 1], ',');
    ASSERT_EQ(cols.size(), 7u) << eval_lines[i + 1];
    // The machine's load per core, as /proc/loadavg and the core count give it.
    EXPECT_GE(std::stod(cols[6]), 0.0) << eval_lines[i + 1];
    EXPECT_EQ(std::stoll(cols[0]), evals[i].step);
    EXPECT_NEAR(std::stod(cols[1]), evals[i].mean, 1e-6 * std::max(1.0, evals[i].mean));
    EXPECT_NEAR(std::stod(cols[2]), evals[i].std, 1e-6 * std::max(1.0, evals[i].std));
    EXPECT_EQ(std::stod(cols[3]), evals[i].min);
    EXPECT_EQ(std::stod(cols[4]), evals[i].max);
  }

  // episodes.csv: one row per finished episode; return = length; steps add up.
  const auto episode_lines = lines_of(config.output_dir + "/episodes.csv");
  ASSERT_EQ(episode_lines.size(), static_cast<size_t>(p.episodes) + 1);
  EXPECT_EQ(episode_lines[0], "step,episode,return,length,terminal,wall_s");
  int64_t steps = 0;
  for (size_t i = 1; i < episode_lines.size(); ++i) {
    const auto cols = split(episode_lines[i], ',');
    ASSERT_EQ(cols.size(), 6u) << episode_lines[i];
    const int length = std::stoi(cols[3]);
    steps += length;
    EXPECT_EQ(std::stoll(cols[0]), steps) << episode_lines[i];
    EXPECT_EQ(std::stoll(cols[1]), static_cast<int64_t>(i));
    EXPECT_EQ(std::stod(cols[2]), static_cast<double>(length)) << episode_lines[i];
    EXPECT_GE(length, 1);
    EXPECT_LE(length, kEpisodeLimit);
    EXPECT_EQ(cols[4], length < kEpisodeLimit ? "1" : "0") << episode_lines[i];
  }
  EXPECT_LE(steps, config.total_steps);
  const auto last = split(episode_lines.back(), ',');
  EXPECT_EQ(std::stod(last[2]), p.last_episode_return);
  EXPECT_EQ(std::stoi(last[3]), p.last_episode_length);

  // No checkpoint without checkpoint_interval.
  EXPECT_FALSE(fs::exists(t.default_checkpoint_path()));
  EXPECT_EQ(t.default_checkpoint_path(), config.output_dir + "/checkpoint.bin");
}

TEST(ShortRun, NoOutputDirWritesNoFilesAndNoEvaluationsWithoutInterval) {
  TrainerConfig config = small_config();
  config.total_steps = 150;
  config.eval_interval = 0;
  Rig rig(config, small_learner());
  EXPECT_EQ(rig->train(0), 150);
  EXPECT_TRUE(rig->evaluations().empty());
  EXPECT_FALSE(rig->progress().has_evaluation);
  EXPECT_EQ(rig->default_checkpoint_path(), "./checkpoint.bin");
}

TEST(ShortRun, UpdatesPerStepAndPeriodicCheckpoints) {
  TempDir dir;
  TrainerConfig config = small_config();
  config.total_steps = 250;
  config.random_steps = 50;
  config.updates_per_step = 2;
  config.eval_interval = 0;
  config.checkpoint_interval = 100;
  config.checkpoint_replay_buffer = true;
  config.output_dir = dir.path();
  Rig rig(config, small_learner());
  EXPECT_EQ(rig->train(0), 250);
  EXPECT_EQ(rig->progress().updates, (250 - 50 + 1) * 2);
  EXPECT_EQ(rig->learner().num_updates(), (250 - 50 + 1) * 2);
  // The last periodic checkpoint is of step 200.
  ASSERT_TRUE(fs::exists(rig->default_checkpoint_path()));
  EXPECT_TRUE(temp_files(dir.path()).empty());
  config.output_dir = "";
  Rig other(config, small_learner());
  other->load_checkpoint(rig->default_checkpoint_path());
  EXPECT_EQ(other->step(), 200);
  EXPECT_EQ(other->progress().updates, (200 - 50 + 1) * 2);
}

// ---------------------------------------------------------------------------
// Determinism
// ---------------------------------------------------------------------------

TEST(Determinism, SameSeedSameRunOtherSeedOtherRun) {
  TrainerConfig config = small_config(11);
  config.total_steps = 400;
  Rig a(config, small_learner());
  Rig b(config, small_learner());
  Rig c(small_config(12), small_learner());
  // Different chunking must not matter either.
  EXPECT_EQ(a->train(0), 400);
  EXPECT_EQ(b->train(150), 150);
  EXPECT_EQ(b->train(250), 250);
  EXPECT_EQ(c->train(400), 400);

  EXPECT_EQ(a->learner().save_state(), b->learner().save_state());
  const auto ea = a->evaluations(), eb = b->evaluations(), ec = c->evaluations();
  ASSERT_EQ(ea.size(), 2u);
  ASSERT_EQ(eb.size(), 2u);
  for (size_t i = 0; i < ea.size(); ++i) expect_same_evaluation(ea[i], eb[i]);
  EXPECT_EQ(a->progress().episodes, b->progress().episodes);
  EXPECT_EQ(a->progress().last_episode_return, b->progress().last_episode_return);
  expect_same_evaluation(a->evaluate(4), b->evaluate(4));

  EXPECT_NE(a->learner().save_state(), c->learner().save_state());
  EXPECT_NE(a->train_episode_seed(0), c->train_episode_seed(0));
  EXPECT_NE(a->eval_episode_seed(0), c->eval_episode_seed(0));
}

// ---------------------------------------------------------------------------
// Evaluation protocol
// ---------------------------------------------------------------------------

TEST(Evaluate, ProtocolIsDeterministicAndLeavesTrainingAlone) {
  TrainerConfig config = small_config(3);
  config.total_steps = 500;
  config.eval_interval = 0;
  Rig a(config, small_learner());
  Rig b(config, small_learner());  // the twin that never evaluates
  ASSERT_EQ(a->train(250), 250);
  ASSERT_EQ(b->train(250), 250);

  EXPECT_THROW(a->evaluate(0), std::invalid_argument);
  EXPECT_THROW(a->evaluate(-3), std::invalid_argument);

  int callbacks = 0;
  a->set_evaluation_callback([&](const EvaluationResult& e) {
    ++callbacks;
    EXPECT_EQ(e.step, 250);
  });
  const std::vector<uint8_t> bytes = a->learner().save_state();
  const TrainerProgress before = a->progress();
  const EvaluationResult first = a->evaluate(5);
  const EvaluationResult second = a->evaluate(5);
  const EvaluationResult one = a->evaluate(1);
  EXPECT_EQ(callbacks, 3);
  EXPECT_EQ(first.step, 250);
  expect_consistent(first, 5);
  expect_consistent(one, 1);
  EXPECT_EQ(one.std, 0.0);
  expect_same_evaluation(first, second);
  // Episode i has the same seed in every evaluation.
  EXPECT_EQ(one.returns[0], first.returns[0]);
  EXPECT_EQ(one.lengths[0], first.lengths[0]);

  // Nothing of the training state moved.
  EXPECT_EQ(a->learner().save_state(), bytes);
  EXPECT_EQ(a->step(), 250);
  EXPECT_EQ(a->progress().episodes, before.episodes);
  EXPECT_EQ(a->progress().updates, before.updates);
  EXPECT_TRUE(a->evaluations().empty());  // evaluate() is not a periodic evaluation

  // And the run goes on exactly as its twin's.
  ASSERT_EQ(a->train(0), 250);
  ASSERT_EQ(b->train(0), 250);
  EXPECT_EQ(a->learner().save_state(), b->learner().save_state());
}

// ---------------------------------------------------------------------------
// Checkpoints
// ---------------------------------------------------------------------------

TEST(Checkpoint, RoundTripWithoutReplayBuffer) {
  TempDir dir;
  TrainerConfig config = small_config(5);
  config.total_steps = 700;
  Rig a(config, small_learner());
  ASSERT_EQ(a->train(300), 300);
  const std::string path = dir.file("a.bin");
  EXPECT_FALSE(fs::exists(path));
  a->save_checkpoint(path, false);
  EXPECT_TRUE(fs::exists(path));
  EXPECT_TRUE(temp_files(dir.path()).empty());

  Rig b(config, small_learner());
  b->load_checkpoint(path);
  EXPECT_EQ(b->step(), a->step());
  EXPECT_EQ(b->learner().save_state(), a->learner().save_state());
  EXPECT_EQ(b->progress().episodes, a->progress().episodes);
  EXPECT_EQ(b->progress().updates, a->progress().updates);
  EXPECT_EQ(b->progress().last_episode_return, a->progress().last_episode_return);
  EXPECT_EQ(b->progress().last_episode_length, a->progress().last_episode_length);
  const auto ea = a->evaluations(), eb = b->evaluations();
  ASSERT_EQ(ea.size(), eb.size());
  ASSERT_EQ(ea.size(), 1u);
  for (size_t i = 0; i < ea.size(); ++i) expect_same_evaluation(ea[i], eb[i]);
  expect_same_evaluation(a->evaluate(5), b->evaluate(5));

  // Without the buffer, learning resumes after random_steps refill steps.
  const int64_t updates = b->progress().updates;
  ASSERT_EQ(b->train(config.random_steps - 1), config.random_steps - 1);
  EXPECT_EQ(b->progress().updates, updates);
  ASSERT_EQ(b->train(1), 1);
  EXPECT_EQ(b->progress().updates, updates + config.updates_per_step);
  ASSERT_EQ(b->train(0), config.total_steps - 300 - config.random_steps);
  EXPECT_EQ(b->step(), config.total_steps);
}

TEST(Checkpoint, RoundTripWithReplayBufferContinuesExactly) {
  TempDir dir;
  TrainerConfig config = small_config(9);
  config.total_steps = 600;
  Rig a(config, small_learner());
  ASSERT_EQ(a->train(250), 250);
  const std::string path = dir.file("with_buffer.bin");
  const std::string path_small = dir.file("without_buffer.bin");
  a->save_checkpoint(path, true);
  a->save_checkpoint(path_small, false);
  EXPECT_GT(fs::file_size(path), fs::file_size(path_small));

  Rig b(config, small_learner());
  b->load_checkpoint(path);
  EXPECT_EQ(b->step(), 250);
  EXPECT_EQ(b->learner().save_state(), a->learner().save_state());
  expect_same_evaluation(a->evaluate(5), b->evaluate(5));

  // The in-progress episode is dropped on load, so continue from a trainer
  // that reloaded its own checkpoint (a) and one freshly loaded (b).
  a->load_checkpoint(path);
  EXPECT_EQ(a->step(), 250);
  // With the buffer, learning goes straight on (no refill phase).
  const int64_t updates = a->progress().updates;
  ASSERT_EQ(a->train(50), 50);
  ASSERT_EQ(b->train(50), 50);
  EXPECT_EQ(a->progress().updates, updates + 50 * config.updates_per_step);
  EXPECT_EQ(a->learner().save_state(), b->learner().save_state());
  ASSERT_EQ(a->train(0), 300);
  ASSERT_EQ(b->train(0), 300);
  EXPECT_EQ(a->learner().save_state(), b->learner().save_state());
  EXPECT_EQ(a->progress().episodes, b->progress().episodes);
  const auto ea = a->evaluations(), eb = b->evaluations();
  ASSERT_EQ(ea.size(), 3u);
  ASSERT_EQ(eb.size(), 3u);
  for (size_t i = 0; i < ea.size(); ++i) expect_same_evaluation(ea[i], eb[i]);
}

// A run of 500 steps interrupted at the end of the episode in progress at
// step 260 (a checkpoint holds no environment state) and resumed from its
// checkpoint with the buffer: the resumed run is the uninterrupted one bit
// for bit, learner state and evaluations. Returns the uninterrupted run.
std::unique_ptr<Rig> expect_exact_resume(const TrainerConfig& config, const LearnerConfig& learner,
                                         const TempDir& dir) {
  Rig a(config, learner);
  auto whole = std::make_unique<Rig>(config, learner);
  EXPECT_EQ(a->train(260), 260);
  a->request_stop_at_episode_end();
  const int64_t first = 260 + a->train(0);
  const std::string path = dir.file("resume.bin");
  a->save_checkpoint(path, true);
  Rig b(config, learner);
  b->load_checkpoint(path);
  EXPECT_EQ(b->learner().save_state(), a->learner().save_state());
  EXPECT_EQ(b->train(0), config.total_steps - first);
  EXPECT_EQ((*whole)->train(0), config.total_steps);
  EXPECT_EQ(b->learner().save_state(), (*whole)->learner().save_state());
  const auto eb = b->evaluations(), ew = (*whole)->evaluations();
  EXPECT_EQ(eb.size(), ew.size());
  for (size_t i = 0; i < std::min(eb.size(), ew.size()); ++i) expect_same_evaluation(eb[i], ew[i]);
  return whole;
}

// TD7's parts without SALE (LAP's priorities, the target clip, hard targets
// every 40 updates): the resume is exact, and the priorities moved off 1.
TEST(Checkpoint, ResumeUnderTd7sPartsContinuesExactly) {
  TempDir dir;
  TrainerConfig config = small_config(12);
  config.total_steps = 500;
  LearnerConfig learner = small_learner("inverted_pendulum", "td3");
  learner.replay = ReplayKind::kLap;
  learner.target_clip = true;
  learner.target_update = TargetUpdate::kHard;
  learner.target_refresh_interval = 40;
  const std::unique_ptr<Rig> whole = expect_exact_resume(config, learner, dir);
  EXPECT_GT((*whole)->learner().target_clip_range().hi, (*whole)->learner().target_clip_range().lo);
  // The run's own checkpoint holds its priorities: not all the entry one.
  const std::string last = dir.file("whole.bin");
  (*whole)->save_checkpoint(last, true);
  const RunState s = decode_run_state(read_checkpoint_file(last), 4, 1, config.replay_capacity);
  ASSERT_TRUE(s.replay_buffer && s.replay_buffer->prioritized());
  double highest = 0;
  for (size_t i = 0; i < s.replay_buffer->size(); ++i) highest = std::max(highest, s.replay_buffer->priority(i));
  EXPECT_GT(highest, 1.0);
}

// SALE's presets: the encoders, their copies, the priorities and the clip
// all resume.
TEST(Checkpoint, ResumeUnderTd7AndOpacSaleContinuesExactly) {
  for (const char* preset : {"td7", "opac_sale"}) {
    SCOPED_TRACE(preset);
    TempDir dir;
    TrainerConfig config = small_config(12);
    config.total_steps = 500;
    LearnerConfig learner = small_learner("inverted_pendulum", preset);
    learner.sale_zs_dim = 16;
    learner.sale_hidden = 32;
    learner.target_refresh_interval = 40;
    expect_exact_resume(config, learner, dir);
  }
}

TEST(Checkpoint, WritesAreAtomic) {
  TempDir dir;
  Rig a(small_config(), small_learner());
  ASSERT_EQ(a->train(120), 120);
  const std::string path = dir.file("ckpt.bin");
  a->save_checkpoint(path, true);
  ASSERT_TRUE(fs::exists(path));
  EXPECT_TRUE(temp_files(dir.path()).empty());

  // Overwriting replaces the file with the newer state.
  ASSERT_EQ(a->train(30), 30);
  a->save_checkpoint(path, false);
  EXPECT_TRUE(temp_files(dir.path()).empty());
  {
    Rig b(small_config(), small_learner());
    b->load_checkpoint(path);
    EXPECT_EQ(b->step(), 150);
  }

  // An unwritable path: throws naming it, leaves nothing behind.
  const std::string bad = "/nonexistent_dir/x.bin";
  expect_throw_with<std::runtime_error>([&] { a->save_checkpoint(bad, false); }, {bad});
  EXPECT_FALSE(fs::exists("/nonexistent_dir"));

  // A target that cannot be replaced (a non-empty folder): throws naming it,
  // the folder is untouched and no temporary file remains.
  const std::string folder = dir.file("occupied");
  fs::create_directories(folder + "/inside");
  expect_throw_with<std::runtime_error>([&] { a->save_checkpoint(folder, false); }, {folder});
  EXPECT_TRUE(fs::is_directory(folder + "/inside"));
  EXPECT_TRUE(temp_files(dir.path()).empty());
  // The good checkpoint is intact.
  Rig c(small_config(), small_learner());
  c->load_checkpoint(path);
  EXPECT_EQ(c->step(), 150);
}

// Periodic checkpoints keep checkpoint_keep generations; resuming takes the
// newest that loads and says why the newer ones were refused.
TEST(CheckpointGenerations, ResumeTakesTheNewestThatLoadsAndSaysWhy) {
  TempDir dir;
  TrainerConfig config = small_config(13);
  config.total_steps = 500;
  config.eval_interval = 0;
  config.checkpoint_interval = 100;
  config.checkpoint_keep = 3;
  config.output_dir = dir.path();
  Rig rig(config, small_learner());
  ASSERT_EQ(rig->train(0), 500);
  const std::string path = rig->default_checkpoint_path();
  ASSERT_TRUE(fs::exists(path));
  ASSERT_TRUE(fs::exists(path + ".1"));
  ASSERT_TRUE(fs::exists(path + ".2"));
  EXPECT_FALSE(fs::exists(path + ".3"));
  EXPECT_TRUE(temp_files(dir.path()).empty());

  config.output_dir = "";
  Rig other(config, small_learner());
  CheckpointChoice choice = other->load_latest_checkpoint(path);
  EXPECT_EQ(choice.path, path);
  EXPECT_TRUE(choice.refused.empty());
  EXPECT_EQ(other->step(), 500);

  // The newest damaged: the one before it, saying why.
  std::vector<uint8_t> bytes = read_bytes(path);
  bytes[bytes.size() / 2] ^= 0x01;
  write_bytes(path, bytes);
  choice = other->load_latest_checkpoint(path);
  EXPECT_EQ(choice.path, path + ".1");
  EXPECT_EQ(other->step(), 400);
  ASSERT_EQ(choice.refused.size(), 1u);
  EXPECT_TRUE(contains(choice.refused[0], path + "'")) << choice.refused[0];
  EXPECT_TRUE(contains(choice.refused[0], "checksum")) << choice.refused[0];

  // Two damaged: the third.
  bytes = read_bytes(path + ".1");
  write_bytes(path + ".1", std::vector<uint8_t>(bytes.begin(), bytes.begin() + 100));
  choice = other->load_latest_checkpoint(path);
  EXPECT_EQ(choice.path, path + ".2");
  EXPECT_EQ(other->step(), 300);
  ASSERT_EQ(choice.refused.size(), 2u);
  EXPECT_TRUE(contains(choice.refused[1], path + ".1")) << choice.refused[1];

  // All damaged: refused, listing each, and nothing changes.
  write_bytes(path + ".2", {});
  ASSERT_EQ(other->train(10), 10);
  const std::vector<uint8_t> state = other->learner().save_state();
  expect_throw_with<std::runtime_error>([&] { other->load_latest_checkpoint(path); },
                                        {"no generation", path + "'", path + ".1", path + ".2", "checksum"});
  EXPECT_EQ(other->step(), 310);
  EXPECT_EQ(other->learner().save_state(), state);
  expect_throw_with<std::runtime_error>([&] { other->load_latest_checkpoint(dir.file("nothing.bin")); },
                                        {"no checkpoint", dir.file("nothing.bin")});
}

// A failed load changes nothing and training still works after it.
class BadLoad : public ::testing::Test {
 protected:
  void SetUp() override {
    TrainerConfig config = small_config(21);
    rig_ = std::make_unique<Rig>(config, small_learner());
    ASSERT_EQ((*rig_)->train(150), 150);
    good_ = dir_.file("good.bin");
    (*rig_)->save_checkpoint(good_, true);
    // Move on so that a successful load would be visible.
    ASSERT_EQ((*rig_)->train(20), 20);
    step_ = (*rig_)->step();
    bytes_ = (*rig_)->learner().save_state();
    episodes_ = (*rig_)->progress().episodes;
    evaluations_ = (*rig_)->evaluations().size();
  }

  void expect_refused(const std::string& path, const std::vector<std::string>& parts) {
    Trainer& t = **rig_;
    expect_throw_with<std::runtime_error>([&] { t.load_checkpoint(path); }, parts);
    EXPECT_EQ(t.step(), step_);
    EXPECT_EQ(t.learner().save_state(), bytes_);
    EXPECT_EQ(t.progress().episodes, episodes_);
    EXPECT_EQ(t.evaluations().size(), evaluations_);
    EXPECT_FALSE(t.training());
    // Training still works.
    EXPECT_EQ(t.train(10), 10);
    EXPECT_EQ(t.step(), step_ + 10);
    EXPECT_NE(t.learner().save_state(), bytes_);
    // The new baseline for the next refusal in the same test.
    step_ = t.step();
    bytes_ = t.learner().save_state();
    episodes_ = t.progress().episodes;
  }

  TempDir dir_;
  std::unique_ptr<Rig> rig_;
  std::string good_;
  int64_t step_ = 0;
  std::vector<uint8_t> bytes_;
  int64_t episodes_ = 0;
  size_t evaluations_ = 0;
};

TEST_F(BadLoad, MissingFile) {
  const std::string path = dir_.file("missing.bin");
  expect_refused(path, {"cannot open", path});
}

TEST_F(BadLoad, Garbage) {
  const std::string path = dir_.file("garbage.bin");
  std::vector<uint8_t> garbage(4096);
  for (size_t i = 0; i < garbage.size(); ++i) garbage[i] = static_cast<uint8_t>((i * 2654435761u) >> 13);
  write_bytes(path, garbage);
  expect_refused(path, {"not an opac checkpoint", path});
  write_bytes(path, {});
  expect_refused(path, {"not an opac checkpoint"});
  write_bytes(path, {'O', 'P', 'A', 'C'});
  expect_refused(path, {"not an opac checkpoint"});
}

TEST_F(BadLoad, FlippedByte) {
  std::vector<uint8_t> bytes = read_bytes(good_);
  ASSERT_GT(bytes.size(), 100u);
  bytes[bytes.size() / 2] ^= 0x10;
  const std::string path = dir_.file("flipped.bin");
  write_bytes(path, bytes);
  expect_refused(path, {"corrupt", path});
}

TEST_F(BadLoad, Truncated) {
  std::vector<uint8_t> bytes = read_bytes(good_);
  const std::string path = dir_.file("truncated.bin");
  write_bytes(path, std::vector<uint8_t>(bytes.begin(), bytes.begin() + static_cast<long>(bytes.size() / 2)));
  expect_refused(path, {"truncated", path});
  write_bytes(path, std::vector<uint8_t>(bytes.begin(), bytes.end() - 1));
  expect_refused(path, {"truncated"});
}

TEST_F(BadLoad, ValidContainerWithoutTrainerState) {
  const std::string path = dir_.file("foreign_payload.bin");
  write_checkpoint_file(path, std::vector<uint8_t>(64, 0x5a));
  expect_refused(path, {path});
  write_checkpoint_file(path, {});
  expect_refused(path, {path});
}

TEST_F(BadLoad, AnotherTask) {
  const std::string path = dir_.file("hopper.bin");
  {
    TrainerConfig config = small_config(21);
    Rig hopper(config, small_learner("hopper"), "hopper");
    hopper->save_checkpoint(path, false);
  }
  expect_refused(path, {"hopper", "inverted_pendulum"});
}

// What a message quotes from a file is escaped: a task name of raw bytes
// never reaches the terminal as it is.
TEST_F(BadLoad, RawBytesOfTheFileAreEscapedInTheMessage) {
  const std::string path = dir_.file("raw_task.bin");
  {
    TrainerConfig config = small_config(21);
    config.task = "\xff\xfe\x1b[2J\\";
    Rig raw(config, small_learner());
    raw->save_checkpoint(path, false);
  }
  Trainer& t = **rig_;
  try {
    t.load_checkpoint(path);
    ADD_FAILURE() << "accepted";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_TRUE(contains(message, "task \\xff\\xfe\\x1b[2J\\\\,")) << message;
    for (const char c : message) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << "raw byte " << int(uint8_t(c)) << " in " << message;
  }
  expect_refused(path, {"inverted_pendulum"});
}

TEST_F(BadLoad, AnotherPreset) {
  const std::string path = dir_.file("sac.bin");
  {
    Rig sac(small_config(21), small_learner("inverted_pendulum", "sac"));
    sac->save_checkpoint(path, false);
  }
  expect_refused(path, {"sac", "opac_mean"});
}

TEST_F(BadLoad, AnotherLearnerOfTd7sParts) {
  const std::string path = dir_.file("lap.bin");
  {
    LearnerConfig lap = small_learner();
    lap.replay = ReplayKind::kLap;
    Rig other(small_config(21), lap);
    other->save_checkpoint(path, false);
  }
  expect_refused(path, {"replay lap, target_clip false, target_update polyak",
                        "replay uniform, target_clip false, target_update polyak"});
}

TEST_F(BadLoad, AnotherRepresentation) {
  const std::string path = dir_.file("sale.bin");
  {
    LearnerConfig sale = small_learner();  // the same preset, with SALE
    sale.representation = Representation::kSale;
    sale.sale_zs_dim = 8;
    sale.sale_hidden = 16;
    Rig other(small_config(21), sale);
    other->save_checkpoint(path, false);
  }
  expect_refused(path, {"representation sale, replay uniform", "representation none, replay uniform"});
}

TEST_F(BadLoad, AnotherLearnerOfPolicyCheckpoints) {
  const std::string path = dir_.file("policy_checkpoints.bin");
  {
    LearnerConfig kept = small_learner();  // the same preset, with TD7's policy checkpoints
    kept.policy_checkpoints = true;
    Rig other(small_config(21), kept);
    ASSERT_EQ(other->train(150), 150);
    other->save_checkpoint(path, false);
  }
  expect_refused(path, {"policy_checkpoints true", "policy_checkpoints false"});
}

TEST_F(BadLoad, AnotherNetworkSize) {
  const std::string path = dir_.file("wide.bin");
  {
    Rig wide(small_config(21), small_learner("inverted_pendulum", "opac_mean", {64, 64}));
    wide->save_checkpoint(path, false);
  }
  expect_refused(path, {"hidden layers 64,64, this learner 32,32", "hidden=64,64"});
  {
    Rig deep(small_config(21), small_learner("inverted_pendulum", "opac_mean", {32, 32, 32}));
    deep->save_checkpoint(path, false);
  }
  expect_refused(path, {"hidden layers"});
}

TEST_F(BadLoad, AnotherReplayCapacity) {
  const std::string path = dir_.file("capacity.bin");
  {
    TrainerConfig config = small_config(21);
    config.replay_capacity = 1234;
    Rig other(config, small_learner());
    ASSERT_EQ(other->train(40), 40);
    other->save_checkpoint(path, true);
  }
  expect_refused(path, {"capacity"});
}

TEST_F(BadLoad, GoodCheckpointStillLoadsAfterwards) {
  Trainer& t = **rig_;
  EXPECT_THROW(t.load_checkpoint(dir_.file("missing.bin")), std::runtime_error);
  t.load_checkpoint(good_);
  EXPECT_EQ(t.step(), 150);
  EXPECT_EQ(t.train(10), 10);
}

// ---------------------------------------------------------------------------
// While training
// ---------------------------------------------------------------------------

TEST(WhileTraining, RefusalsFromTheProgressCallback) {
  TempDir dir;
  TrainerConfig config = small_config(4);
  config.progress_interval_s = 1e-9;  // fires during training
  Rig rig(config, small_learner());
  Trainer& t = *rig;
  const std::string path = dir.file("before.bin");
  t.save_checkpoint(path, false);
  const std::string during = dir.file("during.bin");

  int checked = 0;
  int64_t saved_step = -1;
  t.set_progress_callback([&](const TrainerProgress& p) {
    if (!p.training || checked >= 3) return;
    ++checked;
    EXPECT_TRUE(t.training());
    EXPECT_EQ(p.target_step, 120);
    const int64_t step = t.step();
    const std::vector<uint8_t> bytes = t.learner().save_state();
    expect_throw_with<std::logic_error>([&] { t.train(10); }, {"already"});
    EXPECT_THROW(t.train(0), std::logic_error);
    expect_throw_with<std::logic_error>([&] { t.load_checkpoint(path); }, {"training"});
    EXPECT_EQ(t.step(), step);
    EXPECT_EQ(t.learner().save_state(), bytes);
    // Evaluations and checkpoints are allowed meanwhile.
    EXPECT_EQ(t.evaluate(2).returns.size(), 2u);
    if (saved_step < 0) {
      t.save_checkpoint(during, false);
      saved_step = step;
    }
  });
  EXPECT_EQ(t.train(120), 120);
  EXPECT_EQ(checked, 3);
  EXPECT_FALSE(t.training());
  EXPECT_EQ(t.step(), 120);

  // The checkpoint written from the callback holds the state of its step.
  ASSERT_GT(saved_step, 0);
  Rig other(config, small_learner());
  other->load_checkpoint(during);
  EXPECT_EQ(other->step(), saved_step);

  // After train() returned, loading is fine again.
  t.set_progress_callback(nullptr);
  t.load_checkpoint(path);
  EXPECT_EQ(t.step(), 0);
}

TEST(WhileTraining, RequestStopEndsTrainEarly) {
  TrainerConfig config = small_config(6);
  config.progress_interval_s = 1e-9;
  Rig rig(config, small_learner());
  Trainer& t = *rig;
  int64_t stop_at = -1;
  t.set_progress_callback([&](const TrainerProgress& p) {
    if (p.training && p.step >= 37 && stop_at < 0) {
      stop_at = p.step;
      t.request_stop();
    }
  });
  const int64_t taken = t.train(400);
  EXPECT_LT(taken, 400);
  EXPECT_EQ(taken, stop_at);
  EXPECT_EQ(t.step(), taken);
  EXPECT_FALSE(t.training());

  // A new train() call is not affected by the earlier stop.
  t.set_progress_callback(nullptr);
  EXPECT_EQ(t.train(50), 50);
  EXPECT_EQ(t.step(), taken + 50);
}

// A pause is request_stop() and a later train() for the rest: the run ends
// bit-identical to one that was never stopped.
TEST(WhileTraining, StoppedAndResumedRunEqualsAnUnstoppedOne) {
  TrainerConfig config = small_config(5);
  config.total_steps = 400;
  Rig straight(config, small_learner());
  EXPECT_EQ(straight->train(0), 400);

  config.progress_interval_s = 1e-9;
  Rig paused(config, small_learner());
  Trainer& t = *paused;
  t.set_progress_callback([&](const TrainerProgress& p) {
    if (p.training && p.step >= 137) t.request_stop();
  });
  const int64_t taken = t.train(0);
  ASSERT_GE(taken, 137);
  ASSERT_LT(taken, 400);
  t.set_progress_callback(nullptr);
  EXPECT_EQ(t.train(0), 400 - taken);

  EXPECT_EQ(t.learner().save_state(), straight->learner().save_state());
  const auto a = straight->evaluations(), b = t.evaluations();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) expect_same_evaluation(a[i], b[i]);
  EXPECT_EQ(t.progress().episodes, straight->progress().episodes);
  EXPECT_EQ(t.progress().updates, straight->progress().updates);
  EXPECT_EQ(t.progress().last_episode_return, straight->progress().last_episode_return);
}

// ---------------------------------------------------------------------------
// Environments
// ---------------------------------------------------------------------------

TEST(Environments, SameObjectForBothRolesIsRefused) {
  auto env = make_task("inverted_pendulum", "", kEpisodeLimit);
  EXPECT_THROW(Trainer(small_config(), small_learner(), *env, *env), std::invalid_argument);
}

// Several evaluation environments: each episode on the next free one, the
// same evaluations as on one, and training as without them.
TEST(Environments, SeveralEvaluationEnvironmentsGiveTheEvaluationsOfOne) {
  const TrainerConfig config = small_config(5);
  Rig one(config, small_learner());
  auto train_env = make_task("inverted_pendulum", "", kEpisodeLimit);
  std::vector<std::unique_ptr<Environment>> envs;
  std::vector<Environment*> list;
  for (int i = 0; i < 3; ++i) {
    envs.push_back(make_task("inverted_pendulum", "", kEpisodeLimit));
    list.push_back(envs.back().get());
  }
  Trainer three(config, small_learner(), *train_env, list);
  ASSERT_EQ(one->train(400), 400);
  ASSERT_EQ(three.train(400), 400);
  EXPECT_EQ(one->learner().save_state(), three.learner().save_state());
  const auto a = one->evaluations(), b = three.evaluations();
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  for (size_t i = 0; i < a.size(); ++i) expect_same_evaluation(a[i], b[i]);
  // More episodes than environments, and fewer.
  for (int episodes : {7, 2, 1}) expect_same_evaluation(one->evaluate(episodes), three.evaluate(episodes));
  EXPECT_EQ(one->value_rows().size(), three.value_rows().size());
  for (size_t i = 0; i < one->value_rows().size(); ++i) {
    EXPECT_EQ(one->value_rows()[i].estimate, three.value_rows()[i].estimate);
    EXPECT_EQ(one->value_rows()[i].ret, three.value_rows()[i].ret);
  }
}

TEST(Environments, AnEvaluationListThatCannotServeIsRefused) {
  auto train_env = make_task("inverted_pendulum", "", kEpisodeLimit);
  auto eval_env = make_task("inverted_pendulum", "", kEpisodeLimit);
  auto other = make_task("hopper", "", kEpisodeLimit);
  auto make = [&](std::vector<Environment*> list) { Trainer t(small_config(), small_learner(), *train_env, list); };
  expect_throw_with<std::invalid_argument>([&] { make({}); }, {"needs an environment"});
  expect_throw_with<std::invalid_argument>([&] { make({eval_env.get(), nullptr}); }, {"environment 2 is null"});
  expect_throw_with<std::invalid_argument>([&] { make({eval_env.get(), eval_env.get()}); }, {"given twice"});
  expect_throw_with<std::invalid_argument>([&] { make({eval_env.get(), train_env.get()}); }, {"two environments"});
  expect_throw_with<std::invalid_argument>([&] { make({eval_env.get(), other.get()}); }, {"differs"});
}

TEST(Environments, EvaluationEnvironmentOfAnotherTaskIsRefused) {
  {
    auto train_env = make_task("inverted_pendulum", "", kEpisodeLimit);
    auto eval_env = make_task("hopper", "", kEpisodeLimit);
    expect_throw_with<std::invalid_argument>([&] { Trainer t(small_config(), small_learner(), *train_env, *eval_env); },
                                             {"hopper", "inverted_pendulum"});
  }
  {
    // Same sizes (17 observations, 6 actions), other task.
    auto train_env = make_task("walker2d", "", kEpisodeLimit);
    auto eval_env = make_task("half_cheetah", "", kEpisodeLimit);
    ASSERT_EQ(train_env->info().obs_dim, eval_env->info().obs_dim);
    ASSERT_EQ(train_env->info().act_dim, eval_env->info().act_dim);
    expect_throw_with<std::invalid_argument>(
        [&] { Trainer t(small_config(), small_learner("walker2d"), *train_env, *eval_env); },
        {"half_cheetah", "walker2d"});
  }
}

TEST(Environments, LearnerSizesMustFitTheTask) {
  auto a = make_task("inverted_pendulum", "", kEpisodeLimit);
  auto b = make_task("inverted_pendulum", "", kEpisodeLimit);
  LearnerConfig l = small_learner();
  l.obs_dim = 5;
  expect_throw_with<std::invalid_argument>([&] { Trainer t(small_config(), l, *a, *b); }, {"obs_dim"});
  l = small_learner();
  l.obs_dim = 0;  // 0: taken from the task
  l.act_dim = 0;
  Trainer t(small_config(), l, *a, *b);
  EXPECT_EQ(t.learner().config().obs_dim, 4);
  EXPECT_EQ(t.learner().config().act_dim, 1);
  EXPECT_EQ(t.learner().config().seed, small_config().seed);
}

}  // namespace
}  // namespace opac
