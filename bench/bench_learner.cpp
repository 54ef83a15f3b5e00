// Benchmark (not a test): gradient updates per second of every preset at
// Walker2d sizes (obs 17, act 6, batch 256, 256-256 networks), on synthetic
// batches drawn from a filled replay buffer, and the achieved GFLOP/s.
//
// usage: opac_bench_learner [--seconds S] [--threads N] [--preset NAME]
// prints one line per preset:
//   bench learner preset=<name> threads=<n> updates_per_s=<x> gflops=<y>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "opac/rl/learner.hpp"
#include "opac/util/blas_threads.hpp"

namespace {

// Multiply-adds of one dense layer's forward pass over a batch, as FLOPs.
double dense_flops(int in, int out, int batch) { return 2.0 * in * out * batch; }

double mlp_forward_flops(const std::vector<int>& sizes, int batch) {
  double f = 0;
  for (size_t l = 0; l + 1 < sizes.size(); ++l) f += dense_flops(sizes[l], sizes[l + 1], batch);
  return f;
}

// Matrix-product FLOPs of one update, averaged over policy_delay steps:
// forward 1x, backward 2x (weights and inputs; no input gradient in layer 0
// for parameter-only passes).
double update_flops(const opac::LearnerConfig& c) {
  const int b = c.batch_size;
  std::vector<int> critic{c.obs_dim + c.act_dim};
  critic.insert(critic.end(), c.hidden.begin(), c.hidden.end());
  critic.push_back(1);
  std::vector<int> actor{c.obs_dim};
  actor.insert(actor.end(), c.hidden.begin(), c.hidden.end());
  actor.push_back(c.actor_kind == opac::ActorKind::kGaussian ? 2 * c.act_dim : c.act_dim);
  const double cf = mlp_forward_flops(critic, b);
  const double af = mlp_forward_flops(actor, b);
  const double critic_first = dense_flops(critic[0], critic[1], b);
  const double actor_first = dense_flops(actor[0], actor[1], b);
  double per_step = 0;
  per_step += af;                                    // target policy on s'
  per_step += c.num_critics * cf;                    // target critics
  per_step += c.num_critics * (3 * cf - critic_first);  // critic forward + backward
  const int policy_critics = c.policy_critics == opac::PolicyCritics::kFirst ? 1 : c.num_critics;
  double policy = af + (3 * af - actor_first) - af;  // actor forward + backward
  policy += policy_critics * (2 * cf);               // critic forward + input gradient
  per_step += policy / c.policy_delay;
  return per_step;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 3.0;
  int threads = 1;
  std::vector<std::string> presets = opac::LearnerConfig::preset_names();
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--seconds" && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else if (arg == "--threads" && i + 1 < argc) {
      threads = std::atoi(argv[++i]);
    } else if (arg == "--preset" && i + 1 < argc) {
      presets = {argv[++i]};
    } else {
      std::fprintf(stderr, "usage: %s [--seconds S] [--threads N] [--preset NAME]\n", argv[0]);
      return 2;
    }
  }
  // The learner's own threads split the batch; each runs single-threaded products.
  opac::set_blas_threads(1);
  const int obs = 17, act = 6, batch = 256;
  opac::ReplayBuffer buffer(obs, act, 10000, 1);
  {
    opac::Random rng(7);
    std::vector<float> s(obs), a(act), s2(obs);
    for (int i = 0; i < 10000; ++i) {
      for (auto& x : s) x = static_cast<float>(rng.normal());
      for (auto& x : a) x = static_cast<float>(rng.uniform(-1, 1));
      for (auto& x : s2) x = static_cast<float>(rng.normal());
      buffer.add(s.data(), a.data(), static_cast<float>(rng.normal()), s2.data(), rng.uniform() < 0.01, false);
    }
  }
  opac::Batch<float> b;
  for (const auto& name : presets) {
    opac::LearnerConfig config = opac::LearnerConfig::preset_config(name, obs, act);
    config.batch_size = batch;
    config.threads = threads;
    opac::Learner learner(config);
    for (int i = 0; i < 20; ++i) {  // warm-up: shapes the work space
      buffer.sample(batch, b);
      learner.update(b);
    }
    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    int n = 0;
    double elapsed = 0;
    do {
      for (int k = 0; k < 10; ++k, ++n) {
        buffer.sample(batch, b);
        learner.update(b);
      }
      elapsed = std::chrono::duration<double>(clock::now() - start).count();
    } while (elapsed < seconds);
    const double rate = n / elapsed;
    std::printf("bench learner preset=%s threads=%d updates_per_s=%.1f gflops=%.1f\n", name.c_str(), threads, rate,
                rate * update_flops(config) * 1e-9);
    std::fflush(stdout);
  }
  return 0;
}
