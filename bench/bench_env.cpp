// Benchmark (not a test): control steps per second of every task under
// uniform random actions (resetting when an episode ends), beside the raw
// mj_step rate of the same model replaying the very same controls and
// episode starts, measured in the same run and divided by the frame skip.
// The difference is what our task code (action checks and scaling,
// observation, reward, termination, mj_rnePostConstraint, reset noise) costs.
// The two alternate over nine rounds and the medians are printed (overhead:
// the median of the per-round ratios), since a VM's speed drifts.
//
// usage: opac_bench_env [--seconds S] [--task NAME]
// prints one line per task:
//   bench env task=<name> steps_per_s=<x> raw_steps_per_s=<y> overhead_pct=<z>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "opac/sim/task_registry.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

struct EpisodeStart {
  long step;  // the control step before which the episode (re)started
  std::vector<double> qpos, qvel;
};

struct Recording {
  std::vector<std::vector<double>> actions;
  std::vector<EpisodeStart> starts;
};

std::vector<std::vector<double>> random_actions(int n, int dim, uint64_t seed) {
  opac::Random rng(seed);
  std::vector<std::vector<double>> actions(n, std::vector<double>(dim));
  for (auto& a : actions)
    for (auto& x : a) x = rng.uniform(-1, 1);
  return actions;
}

EpisodeStart start_of(const opac::MujocoTask& task, long step) {
  const mjModel* m = task.model();
  const mjData* d = task.data();
  return {step, std::vector<double>(d->qpos, d->qpos + m->nq), std::vector<double>(d->qvel, d->qvel + m->nv)};
}

// Runs the task over `actions`, returning the rate and recording where
// episodes started.
double task_rate(opac::MujocoTask& task, Recording& rec) {
  uint64_t episode = 0;
  task.reset(episode);
  rec.starts.push_back(start_of(task, 0));
  const long n = static_cast<long>(rec.actions.size());
  const auto start = Clock::now();
  for (long i = 0; i < n; ++i) {
    if (task.step(rec.actions[i]).done()) {
      task.reset(++episode);
      rec.starts.push_back(start_of(task, i + 1));
    }
  }
  return n / seconds_since(start);
}

// Replays the same controls and episode starts with bare mj_step.
double raw_rate(const opac::MujocoTask& task, const Recording& rec) {
  const mjModel* m = task.model();
  mjData* d = mj_makeData(m);
  const auto& low = task.info().ctrl_low;
  const auto& high = task.info().ctrl_high;
  const int skip = task.frame_skip();
  const long n = static_cast<long>(rec.actions.size());
  size_t next_start = 0;
  const auto start = Clock::now();
  for (long i = 0; i < n; ++i) {
    if (next_start < rec.starts.size() && rec.starts[next_start].step == i) {
      mj_resetData(m, d);
      mju_copy(d->qpos, rec.starts[next_start].qpos.data(), m->nq);
      mju_copy(d->qvel, rec.starts[next_start].qvel.data(), m->nv);
      ++next_start;
    }
    const auto& a = rec.actions[i];
    for (int k = 0; k < m->nu; ++k) d->ctrl[k] = low[k] + (a[k] + 1.0) * 0.5 * (high[k] - low[k]);
    for (int s = 0; s < skip; ++s) mj_step(m, d);
  }
  const double rate = n / seconds_since(start);
  mj_deleteData(d);
  return rate;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 2.0;
  std::vector<std::string> tasks = opac::task_names();
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--seconds" && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else if (arg == "--task" && i + 1 < argc) {
      tasks = {argv[++i]};
    } else {
      std::fprintf(stderr, "usage: %s [--seconds S] [--task NAME]\n", argv[0]);
      return 2;
    }
  }
  constexpr int kRounds = 9;  // alternate ours and raw, take the medians: the VM's speed drifts
  for (const auto& name : tasks) {
    auto task = opac::make_task(name);
    // A short calibration run sizes each round to about seconds / kRounds.
    Recording probe;
    probe.actions = random_actions(500, task->info().act_dim, 2);
    const double guess = task_rate(*task, probe);
    std::vector<double> ours, raw, ratio;
    for (int r = 0; r < kRounds; ++r) {
      Recording rec;
      rec.actions = random_actions(static_cast<int>(guess * seconds / kRounds) + 1, task->info().act_dim, 1 + r);
      ours.push_back(task_rate(*task, rec));
      raw.push_back(raw_rate(*task, rec));
      ratio.push_back(raw.back() / ours.back());
    }
    std::printf("bench env task=%s steps_per_s=%.0f raw_steps_per_s=%.0f overhead_pct=%.1f\n", name.c_str(),
                median(ours), median(raw), 100.0 * (median(ratio) - 1.0));
    std::fflush(stdout);
  }
  return 0;
}
