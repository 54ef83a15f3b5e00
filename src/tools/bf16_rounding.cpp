// opac_bf16_rounding: which of bf16's roundings bends the update, measured
// on a trained learner instead of in training runs.
//
//   opac_bf16_rounding CHECKPOINT [--batches N] [--seed S]
//
// CHECKPOINT is an opac_train or agent checkpoint written with its replay
// buffer (--checkpoint-buffer). Its learner state is loaded into one learner
// per variant: fp32; bf16; bf16 with each of the products that the learner
// fields bf16_fp32_first_layer, bf16_fp32_critic_output and
// bf16_fp32_actor_gradient keep in fp32; bf16 with the first two (a run's
// precision on a CPU with bf16, run_defaults.hpp); and bf16 with all three. Every
// variant gets the same N batches of the checkpoint's batch size from the
// replay buffer and the same noise, and computes the parts of one update
// from the same state: the target y, the critics' gradients (with its own y)
// and the actor's gradient. Printed per variant, against fp32: the relative
// RMS error of y, and for each gradient the relative error of the whole
// vector |g - g_fp32| / |g_fp32| and 1 - its cosine with g_fp32, each the
// mean over the batches. A variant whose errors fall far below bf16's names
// the rounding that costs; fp32 against itself prints zeros.
//
// Exit code: 0 done, 2 bad usage or a checkpoint that cannot serve (no
// replay buffer, unreadable), 1 bf16 unsupported on this CPU.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "opac/io/checkpoint_file.hpp"
#include "opac/nn/gemm_bf16.hpp"
#include "opac/learner/learner.hpp"
#include "opac/training/run_state.hpp"
#include "opac/util/random.hpp"

namespace {

using opac::Batch;
using opac::Learner;
using opac::LearnerConfig;
using opac::MatrixT;
using opac::RowVectorT;
using opac::VectorT;

struct Variant {
  std::string name;
  bool bf16, first_layer, critic_output, actor_gradient;
};

struct Draw {
  Batch<float> batch;
  MatrixT<float> policy_noise, smoothing_noise, actor_noise;
};

// One variant's parts of an update on one draw.
struct Parts {
  RowVectorT<float> y;
  VectorT<float> critic_gradient, actor_gradient;
};

MatrixT<float> normal(opac::Random& rng, Eigen::Index rows, Eigen::Index cols) {
  MatrixT<float> m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.normal());
  return m;
}

Parts parts_of(Learner& learner, const Draw& d) {
  Parts p;
  learner.compute_target(d.batch, d.policy_noise, d.smoothing_noise, p.y);
  learner.critic_loss_and_gradients(d.batch, p.y);
  std::vector<float> critic;
  for (int i = 0; i < learner.critics().size(); ++i) {
    const VectorT<float>& g = learner.critics().critic(i).gradients();
    critic.insert(critic.end(), g.data(), g.data() + g.size());
  }
  p.critic_gradient = Eigen::Map<VectorT<float>>(critic.data(), static_cast<Eigen::Index>(critic.size()));
  learner.actor_loss_and_gradients(d.batch.obs, d.actor_noise);
  p.actor_gradient = learner.actor_network().gradients();
  return p;
}

double relative_error(const Eigen::Ref<const Eigen::VectorXd>& a, const Eigen::Ref<const Eigen::VectorXd>& ref) {
  const double n = ref.norm();
  return n > 0 ? (a - ref).norm() / n : 0.0;
}

double one_minus_cosine(const Eigen::Ref<const Eigen::VectorXd>& a, const Eigen::Ref<const Eigen::VectorXd>& ref) {
  const double n = a.norm() * ref.norm();
  return n > 0 ? 1.0 - a.dot(ref) / n : 0.0;
}

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr, "opac_bf16_rounding: %s\nusage: opac_bf16_rounding CHECKPOINT [--batches N] [--seed S]\n",
               why.c_str());
  std::exit(2);
}

long positive(const char* text, const char* what) {
  char* end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || v <= 0) usage(std::string(what) + " must be a positive integer, got '" + text + "'");
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path;
  long batches = 20, seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--batches" || a == "--seed") && i + 1 < argc) {
      (a == "--batches" ? batches : seed) = positive(argv[++i], a.c_str());
    } else if (!a.empty() && a[0] != '-' && path.empty()) {
      path = a;
    } else {
      usage("unexpected argument '" + a + "'");
    }
  }
  if (path.empty()) usage("no checkpoint given");
  if (!opac::bf16::support().ok) {
    std::fprintf(stderr, "opac_bf16_rounding: %s\n", opac::bf16::support().reason.c_str());
    return 1;
  }
  opac::RunState state;
  LearnerConfig base;
  try {
    const std::vector<uint8_t> payload = opac::read_checkpoint_file(path);
    const opac::RunStateSummary summary = opac::summarize_run_state(payload);
    if (!summary.has_replay_buffer) usage(path + " holds no replay buffer (write it with --checkpoint-buffer)");
    base = opac::checkpoint_learner_config(summary.state);
    state = opac::decode_run_state(payload, summary.replay_obs_dim, summary.replay_act_dim, summary.replay_capacity);
  } catch (const std::exception& e) {
    usage(path + ": " + e.what());
  }

  // The draws, shared by every variant.
  opac::Random rng(static_cast<uint64_t>(seed));
  std::vector<Draw> draws(static_cast<size_t>(batches));
  for (Draw& d : draws) {
    state.replay_buffer->sample(base.batch_size, d.batch);
    d.policy_noise = normal(rng, base.act_dim, base.batch_size);
    d.smoothing_noise = normal(rng, base.act_dim, base.batch_size);
    d.actor_noise = normal(rng, base.act_dim, base.batch_size);
  }

  const std::vector<Variant> variants = {
      {"fp32", false, false, false, false},
      {"bf16", true, false, false, false},
      {"bf16, first layers fp32", true, true, false, false},
      {"bf16, critic outputs fp32", true, false, true, false},
      {"bf16, actor gradient fp32", true, false, false, true},
      {"bf16, first + outputs fp32", true, true, true, false},
      {"bf16, all three fp32", true, true, true, true},
  };
  std::printf("checkpoint %s: preset %s, step %lld, hidden", path.c_str(), base.preset.c_str(),
              static_cast<long long>(state.step));
  for (int h : base.hidden) std::printf(" %d", h);
  std::printf(", batch %d, %ld batches, trained in %s\n", base.batch_size, batches,
              base.precision == opac::Precision::kBf16 ? "bf16" : "fp32");
  std::printf("%-28s %12s %14s %16s %14s %16s\n", "variant", "y rel. RMS", "critic rel.", "critic 1-cos",
              "actor rel.", "actor 1-cos");
  std::vector<Parts> reference;
  for (const Variant& v : variants) {
    LearnerConfig c = base;
    c.precision = v.bf16 ? opac::Precision::kBf16 : opac::Precision::kFp32;
    c.bf16_fp32_first_layer = v.first_layer;
    c.bf16_fp32_critic_output = v.critic_output;
    c.bf16_fp32_actor_gradient = v.actor_gradient;
    Learner learner(c);
    learner.load_state(state.learner);
    double y_err = 0, c_rel = 0, c_cos = 0, a_rel = 0, a_cos = 0;
    for (size_t b = 0; b < draws.size(); ++b) {
      Parts p = parts_of(learner, draws[b]);
      if (reference.size() < draws.size()) reference.push_back(p);
      const Parts& r = reference[b];
      const Eigen::VectorXd y = p.y.transpose().cast<double>(), yr = r.y.transpose().cast<double>();
      y_err += relative_error(y, yr);
      const Eigen::VectorXd cg = p.critic_gradient.cast<double>(), cr = r.critic_gradient.cast<double>();
      c_rel += relative_error(cg, cr);
      c_cos += one_minus_cosine(cg, cr);
      const Eigen::VectorXd ag = p.actor_gradient.cast<double>(), ar = r.actor_gradient.cast<double>();
      a_rel += relative_error(ag, ar);
      a_cos += one_minus_cosine(ag, ar);
    }
    const double n = static_cast<double>(draws.size());
    std::printf("%-28s %12.3e %14.3e %16.3e %14.3e %16.3e\n", v.name.c_str(), y_err / n, c_rel / n, c_cos / n,
                a_rel / n, a_cos / n);
  }
  return 0;
}
