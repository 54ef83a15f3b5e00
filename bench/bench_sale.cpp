// Benchmark (not a test): what one TD7 update costs against one of
// today's learner, before SALE is in the rule. It times, at Walker2d's
// sizes (obs 17, act 6), TD7's settings (batch 256, 256-wide SALE
// networks, two critics, the actor every second update) and in fp32 on one
// thread, every pass of a TD7 update made of SALE's parts
// (opac/learner/sale.hpp):
//   the encoder: zs(s') without gradient, the loss g(f(s), a) against it
//     and its gradients into f and g, an Adam step of each;
//   the target: the target encoder's zs(s') and zsa(zs', a'), the target
//     actor on (s', zs'), two target critics;
//   the critics: the fixed encoder's zs(s) and zsa(zs, a), two critics
//     forward and backward, an Adam step of each part;
//   every second update, the actor: forward, the fixed encoder's
//     zsa(zs, pi(s)), critic 1, dQ/da through its head and g, the actor's
//     backward and Adam steps;
// and, alternately in the same process, the learner's update of a preset
// (--preset, default opac_mean, at its own settings, fp32). The ratio is
// the figure to quote: how much a TD7 update costs in today's terms.
//
// usage: opac_bench_sale [--seconds S] [--round S] [--preset NAME]
// prints:
//   bench sale td7_passes updates_per_s=<x>
//   bench sale preset=<name> updates_per_s=<y>
//   bench sale ratio td7_over_<name>=<y / x>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "opac/learner/learner.hpp"
#include "opac/learner/sale.hpp"
#include "opac/nn/adam.hpp"
#include "opac/util/blas_threads.hpp"
#include "random_transitions.hpp"

namespace {

using opac::MatrixT;
using opac::RowVectorT;

// Adam for every part of a SALE component.
template <typename Parts>
std::vector<opac::Adam<float>> adams_of(const Parts& parts) {
  std::vector<opac::Adam<float>> out;
  for (int i = 0; i < parts.num_parts(); ++i) out.emplace_back(parts.part(i).parameters().size(), opac::AdamConfig{});
  return out;
}

template <typename Parts>
void adam_steps(Parts& parts, std::vector<opac::Adam<float>>& adams, const opac::SaleGradients<float>& g) {
  for (int i = 0; i < parts.num_parts(); ++i) {
    auto edit = parts.part(i).edit_parameters();
    adams[static_cast<size_t>(i)].step(edit.values(), g[static_cast<size_t>(i)]);
  }
}

// TD7's update made of SALE's parts, timed pass for pass.
struct Td7Passes {
  explicit Td7Passes(const opac::SaleSizes& s)
      : encoder(s), target_encoder(s), fixed_encoder(s), actor(s), target_actor(s) {
    opac::Random rng(3);
    encoder.initialize(rng);
    target_encoder = encoder;
    fixed_encoder = encoder;
    actor.initialize(rng);
    target_actor = actor;
    for (int k = 0; k < 2; ++k) {
      critics.emplace_back(s);
      critics.back().initialize(rng);
      target_critics.push_back(critics.back());
      critic_passes.emplace_back();
      target_passes.emplace_back();
      critic_gradients.push_back(critics.back().make_gradients());
      critic_adams.push_back(adams_of(critics.back()));
    }
    encoder_ws = encoder.make_workspace();
    encoder_adams = adams_of(encoder);
    actor_gradients = actor.make_gradients();
    actor_adams = adams_of(actor);
  }

  void update(const opac::Batch<float>& b) {
    const Eigen::Index n = b.size();
    // The encoder's loss against zs(s'), without gradient into zs(s').
    const MatrixT<float> next_zs = encoder.zs(b.next_obs, state_pass);
    encoder.loss_and_gradients(encoder_ws, b.obs, b.action, next_zs, 1.0f / static_cast<float>(n));
    adam_steps(encoder, encoder_adams, encoder_ws.gradients);
    // The target: the target encoder and actor on s', two target critics.
    const MatrixT<float> zs_next = target_encoder.zs(b.next_obs, target_state_pass);
    const MatrixT<float> a_next = target_actor.forward(b.next_obs, zs_next, target_actor_pass);
    const MatrixT<float> zsa_next = target_encoder.zsa(zs_next, a_next, target_zsa_pass);
    RowVectorT<float> y = b.reward;
    for (int k = 0; k < 2; ++k) {
      const MatrixT<float>& q = target_critics[k].forward(b.next_obs, a_next, zsa_next, zs_next, target_passes[k]);
      y = k == 0 ? RowVectorT<float>(q) : RowVectorT<float>(y.cwiseMin(q));
    }
    y = b.reward.array() + 0.99f * y.array();
    // The critics on the fixed encoder's embeddings of (s, a).
    const MatrixT<float> zs = fixed_encoder.zs(b.obs, fixed_state_pass);
    const MatrixT<float> zsa = fixed_encoder.zsa(zs, b.action, fixed_zsa_pass);
    for (int k = 0; k < 2; ++k) {
      const MatrixT<float>& q = critics[k].forward(b.obs, b.action, zsa, zs, critic_passes[k]);
      const RowVectorT<float> d_q = (q - y) * (1.0f / static_cast<float>(n));
      critics[k].backward(critic_passes[k], d_q, critic_gradients[k], /*accumulate=*/false);
      adam_steps(critics[k], critic_adams[k], critic_gradients[k]);
    }
    // Every second update, the actor against critic 1 through both paths of a.
    if (++updates % 2 == 0) {
      const MatrixT<float> a = actor.forward(b.obs, zs, actor_pass);
      const MatrixT<float> zsa_pi = fixed_encoder.zsa(zs, a, policy_zsa_pass);
      critics[0].forward(b.obs, a, zsa_pi, zs, policy_pass);
      const RowVectorT<float> d_q = RowVectorT<float>::Constant(n, -1.0f / static_cast<float>(n));
      MatrixT<float> d_a = MatrixT<float>::Zero(a.rows(), n);
      opac::add_sale_action_gradient(critics[0], policy_pass, fixed_encoder, policy_zsa_pass, d_q, d_a);
      actor.backward(actor_pass, d_a, actor_gradients, /*accumulate=*/false);
      adam_steps(actor, actor_adams, actor_gradients);
    }
  }

  opac::SaleEncoder<float> encoder, target_encoder, fixed_encoder;
  opac::SaleActor<float> actor, target_actor;
  std::vector<opac::SaleCritic<float>> critics, target_critics;
  std::vector<opac::SaleCriticPass<float>> critic_passes, target_passes;
  std::vector<opac::SaleGradients<float>> critic_gradients;
  std::vector<std::vector<opac::Adam<float>>> critic_adams;
  opac::SaleEncoderWorkspace<float> encoder_ws;
  std::vector<opac::Adam<float>> encoder_adams, actor_adams;
  opac::SaleGradients<float> actor_gradients;
  opac::SaleStatePass<float> state_pass, target_state_pass, fixed_state_pass;
  opac::SaleStateActionPass<float> target_zsa_pass, fixed_zsa_pass, policy_zsa_pass;
  opac::SaleActorPass<float> actor_pass, target_actor_pass;
  opac::SaleCriticPass<float> policy_pass;
  long updates = 0;
};

}  // namespace

int main(int argc, char** argv) {
  double seconds = 3.0, round = 0.25;
  std::string preset = "opac_mean";
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--seconds" && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else if (arg == "--round" && i + 1 < argc) {
      round = std::atof(argv[++i]);
    } else if (arg == "--preset" && i + 1 < argc) {
      preset = argv[++i];
    } else {
      std::fprintf(stderr, "usage: %s [--seconds S] [--round S] [--preset NAME]\n", argv[0]);
      return 2;
    }
  }
  if (!(seconds > 0) || !(round > 0)) {
    std::fprintf(stderr, "--seconds and --round must be positive\n");
    return 2;
  }
  opac::set_blas_threads(1);
  const int obs = 17, act = 6;
  opac::ReplayBuffer buffer(obs, act, 10000, 1);
  opac_bench::fill_with_random_transitions(buffer, obs, act, 10000);
  opac::SaleSizes sizes;
  sizes.obs_dim = obs;
  sizes.act_dim = act;
  Td7Passes td7(sizes);
  opac::LearnerConfig config;
  try {
    config = opac::LearnerConfig::preset_config(preset, obs, act);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  opac::Learner learner(config);
  opac::Batch<float> td7_batch, batch;
  using clock = std::chrono::steady_clock;
  double t_td7 = 0, t_ours = 0;
  long n_td7 = 0, n_ours = 0;
  // Alternate rounds, so that a change of the machine's load reaches both alike.
  while (t_td7 < seconds || t_ours < seconds) {
    for (int which = 0; which < 2; ++which) {
      const auto start = clock::now();
      double spent = 0;
      while (spent < round) {
        if (which == 0) {
          buffer.sample(256, td7_batch);
          td7.update(td7_batch);
          ++n_td7;
        } else {
          buffer.sample(config.batch_size, batch);
          learner.update(batch);
          ++n_ours;
        }
        spent = std::chrono::duration<double>(clock::now() - start).count();
      }
      (which == 0 ? t_td7 : t_ours) += spent;
    }
  }
  const double td7_rate = n_td7 / t_td7, ours_rate = n_ours / t_ours;
  std::printf("bench sale td7_passes batch=256 hidden=256 zs=256 threads=1 precision=fp32 updates_per_s=%.1f\n", td7_rate);
  std::printf("bench sale preset=%s batch=%d threads=1 precision=fp32 updates_per_s=%.1f\n", preset.c_str(),
              config.batch_size, ours_rate);
  std::printf("bench sale ratio td7_over_%s=%.2f\n", preset.c_str(), ours_rate / td7_rate);
  return 0;
}
