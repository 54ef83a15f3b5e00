// SALE in the learner (representation: sale; the td7 and opac_sale
// presets): the critics' and the actor's gradients through the embeddings
// against finite differences in double, the encoder trained first and its
// copies refreshed in TD7's order, the state through save and load and a
// state of another representation refused naming both, the policy snapshot
// acting as the learner does, and bf16. SALE's networks on their own are in
// test_sale; the trainer's resume under td7 is in test_trainer.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "gradient_check.hpp"
#include "learner_probe.hpp"
#include "opac/learner/learner.hpp"
#include "opac/learner/learner_config.hpp"
#include "opac/nn/gemm_bf16.hpp"
#include "opac/util/random.hpp"

namespace opac {
namespace {

using Mat = MatrixT<double>;
using Vec = VectorT<double>;
using Row = RowVectorT<double>;
using namespace gradient_check;

constexpr int kObs = 3;
constexpr int kAct = 2;
constexpr int kBatch = 5;

LearnerConfig small_sale(const std::string& preset) {
  LearnerConfig c = LearnerConfig::preset_config(preset, kObs, kAct);
  EXPECT_EQ(c.representation, Representation::kSale) << preset;
  c.sale_zs_dim = 4;
  c.sale_hidden = 8;
  c.batch_size = kBatch;
  c.target_refresh_interval = 3;
  return c;
}

Batch<double> random_batch(Random& rng) {
  Batch<double> b;
  b.obs = random_normal(rng, kObs, kBatch);
  b.action = random_normal(rng, kAct, kBatch, 0.5).cwiseMax(-1.0).cwiseMin(1.0);
  b.reward = random_normal(rng, 1, kBatch, 1.0);
  b.next_obs = random_normal(rng, kObs, kBatch);
  b.done = Row::Zero(kBatch);
  b.done(1) = 1;
  return b;
}

Batch<float> as_float(const Batch<double>& d) {
  Batch<float> b;
  b.obs = d.obs.cast<float>();
  b.action = d.action.cast<float>();
  b.reward = d.reward.cast<float>();
  b.next_obs = d.next_obs.cast<float>();
  b.done = d.done.cast<float>();
  return b;
}

// A float learner of `preset` at small SALE sizes.
LearnerConfig small_float_sale(const std::string& preset) {
  LearnerConfig c = LearnerConfig::preset_config(preset, kObs, kAct);
  c.sale_zs_dim = 4;
  c.sale_hidden = 8;
  c.batch_size = kBatch;
  return c;
}

// Central differences of loss() in the parameters of `net`, set through
// set_parameters as an optimiser step would.
Vec parameter_differences(Mlp<double>& net, const std::function<double()>& loss) {
  Vec p = net.parameters();
  const Vec original = p;
  Vec g = numeric_gradient(p, [&] {
    net.set_parameters(p);
    return loss();
  });
  net.set_parameters(original);
  return g;
}

// A few updates, so that no network is at its initialisation (the copies
// then differ from their networks).
void warm_up(BasicLearner<double>& learner, Random& rng, int updates) {
  for (int k = 0; k < updates; ++k) learner.update(random_batch(rng));
}

TEST(SaleLearner, CriticGradientsThroughTheFixedEncodersEmbeddingsMatchFiniteDifferences) {
  for (const char* preset : {"td7", "opac_sale"}) {
    SCOPED_TRACE(preset);
    BasicLearner<double> learner(small_sale(preset));
    Random rng(21);
    warm_up(learner, rng, 4);
    const Batch<double> batch = random_batch(rng);
    const Row y = random_normal(rng, 1, kBatch, 2.0);
    auto loss = [&] { return learner.critic_loss_and_gradients(batch, y); };
    loss();
    const SaleWork<double> work = LearnerProbe<double>::sale_work(learner);
    SaleModel<double>& m = *learner.sale_model();
    for (int i = 0; i < m.num_critics(); ++i) {
      for (int p = 0; p < m.critic(i).num_parts(); ++p) {
        SCOPED_TRACE("critic " + std::to_string(i + 1) + " " + m.critic(i).part_name(p));
        EXPECT_TRUE(gradients_match(work.critic_gradients[i][p], parameter_differences(m.critic(i).part(p), loss)));
      }
    }
    // The loss reads the fixed encoder: the trained encoder does not enter it.
    const double before = loss();
    Vec f = m.encoder().f().parameters();
    f.array() += 0.3;
    m.encoder().f().set_parameters(f);
    EXPECT_EQ(loss(), before);
  }
}

TEST(SaleLearner, ActorGradientsFollowTheActionIntoTheCriticsHeadAndIntoZsa) {
  for (const char* preset : {"td7", "opac_sale"}) {
    SCOPED_TRACE(preset);
    BasicLearner<double> learner(small_sale(preset));
    Random rng(22);
    warm_up(learner, rng, 4);
    const Mat obs = random_normal(rng, kObs, kBatch);
    const Mat noise = random_normal(rng, kAct, kBatch);
    auto loss = [&] { return learner.actor_loss_and_gradients(obs, noise); };
    loss();
    const SaleWork<double> work = LearnerProbe<double>::sale_work(learner);
    SaleModel<double>& m = *learner.sale_model();
    for (int p = 0; p < m.actor().num_parts(); ++p) {
      SCOPED_TRACE("actor " + m.actor().part_name(p));
      EXPECT_TRUE(gradients_match(work.actor_gradients[p], parameter_differences(m.actor().part(p), loss)));
    }
    // The action's path through zsa = g~(zs, a) carries part of the
    // gradient: without it the loss would not move with g~'s action rows.
    Vec g = m.fixed_encoder().g().parameters();
    const double before = loss();
    g.array() *= 1.5;
    m.fixed_encoder().g().set_parameters(g);
    EXPECT_NE(loss(), before);
  }
}

TEST(SaleLearner, TheEncoderStepsEveryUpdateAndItsCopiesFollowAtEachRefreshInTd7sOrder) {
  BasicLearner<double> learner(small_sale("td7"));
  SaleModel<double>& m = *learner.sale_model();
  auto params = [](const SaleEncoder<double>& e) {
    return std::vector<Vec>{e.f().parameters(), e.g().parameters()};
  };
  // All three start as one network (TD7's copies of its initialisation).
  EXPECT_EQ(params(m.fixed_encoder()), params(m.encoder()));
  EXPECT_EQ(params(m.fixed_target_encoder()), params(m.encoder()));
  Random rng(23);
  std::vector<Vec> fixed = params(m.fixed_encoder()), fixed_target = params(m.fixed_target_encoder());
  for (int k = 1; k <= 7; ++k) {
    const std::vector<Vec> encoder_before = params(m.encoder());
    const UpdateStats<double> stats = learner.update(random_batch(rng));
    EXPECT_GT(stats.encoder_loss, 0.0);
    EXPECT_NE(params(m.encoder()), encoder_before) << "update " << k;
    if (k % 3 == 0) {
      EXPECT_TRUE(stats.refreshed);
      EXPECT_EQ(params(m.fixed_target_encoder()), fixed) << "update " << k;  // the fixed encoder before
      EXPECT_EQ(params(m.fixed_encoder()), params(m.encoder())) << "update " << k;
    } else {
      EXPECT_EQ(params(m.fixed_target_encoder()), fixed_target) << "update " << k;
      EXPECT_EQ(params(m.fixed_encoder()), fixed) << "update " << k;
    }
    fixed = params(m.fixed_encoder());
    fixed_target = params(m.fixed_target_encoder());
  }
}

TEST(SaleLearner, TheStateCarriesEveryNetworkAndTheNextUpdatesAgreeBitForBit) {
  for (const char* preset : {"td7", "opac_sale"}) {
    SCOPED_TRACE(preset);
    BasicLearner<double> a(small_sale(preset));
    Random rng(24);
    warm_up(a, rng, 5);
    const std::vector<uint8_t> bytes = a.save_state();
    BasicLearner<double> b(small_sale(preset));
    b.load_state(bytes);
    EXPECT_EQ(b.save_state(), bytes);
    EXPECT_EQ(b.network_names(), a.network_names());
    Random r1(4), r2(4);
    for (int k = 0; k < 5; ++k) {
      const UpdateStats<double> sa = a.update(random_batch(r1)), sb = b.update(random_batch(r2));
      EXPECT_EQ(sa.critic_loss, sb.critic_loss) << k;
      EXPECT_EQ(sa.encoder_loss, sb.encoder_loss) << k;
      EXPECT_EQ(sa.actor_loss, sb.actor_loss) << k;
      EXPECT_EQ(a.last_td_errors(), b.last_td_errors()) << k;
    }
    EXPECT_EQ(a.save_state(), b.save_state());
  }
}

TEST(SaleLearner, AStateOfAnotherRepresentationIsRefusedNamingBothAndChangesNothing) {
  LearnerConfig sale = small_sale("td7");
  LearnerConfig none = sale;
  none.representation = Representation::kNone;  // the same preset name, without SALE
  none.hidden = {8, 8};
  BasicLearner<double> with(sale), without(none);
  for (auto [from, to, theirs, ours] : {std::tuple(&with, &without, "sale", "none"),
                                        std::tuple(&without, &with, "none", "sale")}) {
    const std::vector<uint8_t> before = to->save_state();
    try {
      to->load_state(from->save_state());
      ADD_FAILURE() << "loaded a state of representation " << theirs;
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(std::string("representation ") + theirs), std::string::npos) << what;
      EXPECT_NE(what.find(std::string("this learner ") + ours), std::string::npos) << what;
    }
    EXPECT_EQ(to->save_state(), before);
  }
  // And SALE of other sizes names them.
  LearnerConfig wider = sale;
  wider.sale_zs_dim = 6;
  BasicLearner<double> other(wider);
  try {
    other.load_state(with.save_state());
    ADD_FAILURE() << "loaded a state of other SALE sizes";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("sale_zs_dim 4"), std::string::npos) << e.what();
  }
}

TEST(SaleLearner, ThePolicySnapshotActsAsTheLearnerDoesDeterministically) {
  for (const char* preset : {"td7", "opac_sale"}) {
    SCOPED_TRACE(preset);
    Learner learner(small_float_sale(preset));
    Random rng(25);
    for (int k = 0; k < 3; ++k) learner.update(as_float(random_batch(rng)));
    Policy policy = learner.policy_snapshot();
    EXPECT_TRUE(policy.sale());
    for (int k = 0; k < 4; ++k) {
      std::vector<double> obs(kObs), action;
      std::vector<float> obs_f(kObs), action_f(kAct);
      for (int i = 0; i < kObs; ++i) obs_f[i] = static_cast<float>(obs[i] = rng.normal());
      policy.act(obs, action);
      learner.act(obs_f.data(), action_f.data(), /*deterministic=*/true);
      ASSERT_EQ(action.size(), static_cast<size_t>(kAct));
      for (int j = 0; j < kAct; ++j) EXPECT_NEAR(action[j], action_f[j], 1e-5) << k << " " << j;
    }
  }
}

TEST(SaleLearner, ALoadedLearnerExploresAsTheOneItWasSavedFrom) {
  for (const char* preset : {"td7", "opac_sale"}) {
    SCOPED_TRACE(preset);
    const LearnerConfig c = small_float_sale(preset);
    Learner a(c);
    Random rng(27);
    for (int k = 0; k < 3; ++k) a.update(as_float(random_batch(rng)));
    Learner b(c);
    b.load_state(a.save_state());
    for (int k = 0; k < 5; ++k) {
      std::vector<float> obs(kObs), action_a(kAct), action_b(kAct);
      for (auto& x : obs) x = static_cast<float>(rng.normal());
      a.act(obs.data(), action_a.data(), false);
      b.act(obs.data(), action_b.data(), false);
      EXPECT_EQ(action_a, action_b) << k;
    }
  }
}

TEST(SaleLearner, Bf16RunsSaleAndKeepsCloseToFp32) {
  if (!bf16::support().ok) GTEST_SKIP() << bf16::support().reason;
  LearnerConfig c = LearnerConfig::preset_config("td7", 17, 6);
  c.batch_size = 64;
  LearnerConfig b16 = c;
  b16.set("precision", "bf16_fp32_edges");
  Learner fp32(c), bf16_learner(b16);
  Random rng(26);
  for (int k = 0; k < 6; ++k) {
    Batch<float> batch;
    batch.obs = random_normal(rng, 17, 64).cast<float>();
    batch.action = random_normal(rng, 6, 64, 0.5).cwiseMax(-1.0).cwiseMin(1.0).cast<float>();
    batch.reward = random_normal(rng, 1, 64).cast<float>();
    batch.next_obs = random_normal(rng, 17, 64).cast<float>();
    batch.done = RowVectorT<float>::Zero(64);
    const UpdateStats<float> a = fp32.update(batch), b = bf16_learner.update(batch);
    ASSERT_TRUE(std::isfinite(b.critic_loss) && std::isfinite(b.encoder_loss) && std::isfinite(b.actor_loss));
    // The same networks at the start: the losses differ by bf16's rounding only.
    EXPECT_NEAR(b.encoder_loss, a.encoder_loss, 0.05 * std::abs(a.encoder_loss) + 1e-3) << k;
    EXPECT_NEAR(b.critic_loss, a.critic_loss, 0.05 * std::abs(a.critic_loss) + 1e-3) << k;
  }
}

}  // namespace
}  // namespace opac
