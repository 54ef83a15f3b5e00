// Finite-difference checks (double precision) of TD7's SALE building blocks
// (learner/sale.hpp): the ELU Mlp, AvgL1Norm, the encoder loss into f's and
// g's parameters (the next state's embedding held fixed), the SALE critic's
// parameter gradient and its dQ/da through both of a's paths, and the SALE
// actor's parameter gradient; their forward passes against naive ones; the
// sizes of TD7's networks, save and load, and bad sizes and inputs refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "opac/io/byte_stream.hpp"
#include "opac/learner/sale.hpp"
#include "opac/nn/adam.hpp"
#include "opac/nn/avg_l1_norm.hpp"
#include "opac/nn/layers.hpp"
#include "opac/nn/mlp.hpp"
#include "opac/util/random.hpp"
#include "core_test_support.hpp"
#include "gradient_check.hpp"

namespace opac {
namespace {

using Mat = MatrixT<double>;
using Vec = VectorT<double>;
using Row = RowVectorT<double>;
using namespace gradient_check;
using opac_test::expect_throw_with;

constexpr int kObs = 3;
constexpr int kAct = 2;
constexpr int kZs = 4;
constexpr int kHidden = 6;
constexpr int kBatch = 5;

SaleSizes small_sizes() { return {kObs, kAct, kZs, kHidden}; }

Mat concat_rows(const std::vector<const Mat*>& blocks) {
  Eigen::Index rows = 0;
  for (const Mat* b : blocks) rows += b->rows();
  Mat m(rows, blocks.front()->cols());
  Eigen::Index row = 0;
  for (const Mat* b : blocks) {
    m.middleRows(row, b->rows()) = *b;
    row += b->rows();
  }
  return m;
}

double weighted_sum(const Mat& weights, const Mat& values) { return weights.cwiseProduct(values).sum(); }

// ---------------------------------------------------------------------------
// Naive reference computations, written from the paper's definitions, not
// from the code.
// ---------------------------------------------------------------------------

double naive_elu(double z) { return z > 0 ? z : std::exp(z) - 1; }

// x / max(mean |x|, 1e-8), column by column.
Mat naive_avg_l1_norm(const Mat& x) {
  Mat y(x.rows(), x.cols());
  for (Eigen::Index b = 0; b < x.cols(); ++b) {
    double m = 0;
    for (Eigen::Index i = 0; i < x.rows(); ++i) m += std::abs(x(i, b));
    m /= static_cast<double>(x.rows());
    for (Eigen::Index i = 0; i < x.rows(); ++i) y(i, b) = x(i, b) / std::max(m, 1e-8);
  }
  return y;
}

// Layer by layer with explicit sums; `elu` picks the hidden activation.
Mat naive_mlp(const Mlp<double>& net, const Mat& x, bool elu) {
  Mat h = x;
  for (int l = 0; l < net.num_layers(); ++l) {
    const auto w = net.weight(l);
    const auto bias = net.bias(l);
    Mat y(w.rows(), h.cols());
    for (Eigen::Index b = 0; b < h.cols(); ++b) {
      for (Eigen::Index o = 0; o < w.rows(); ++o) {
        double z = bias(o);
        for (Eigen::Index i = 0; i < w.cols(); ++i) z += w(o, i) * h(i, b);
        const bool hidden = l + 1 < net.num_layers();
        y(o, b) = !hidden ? z : elu ? naive_elu(z) : std::max(z, 0.0);
      }
    }
    h = y;
  }
  return h;
}

Mat naive_zs(const SaleEncoder<double>& e, const Mat& obs) { return naive_avg_l1_norm(naive_mlp(e.f(), obs, true)); }

Mat naive_zsa(const SaleEncoder<double>& e, const Mat& zs, const Mat& act) {
  return naive_mlp(e.g(), concat_rows({&zs, &act}), true);
}

// mean over samples and features of (g(zs(s), a) - next_zs)^2.
double naive_encoder_loss(const SaleEncoder<double>& e, const Mat& obs, const Mat& act, const Mat& next_zs) {
  const Mat diff = naive_zsa(e, naive_zs(e, obs), act) - next_zs;
  return diff.squaredNorm() / static_cast<double>(diff.size());
}

Mat naive_critic(const SaleCritic<double>& c, const Mat& obs, const Mat& act, const Mat& zsa, const Mat& zs) {
  const Mat h = naive_avg_l1_norm(naive_mlp(c.head(), concat_rows({&obs, &act}), false));
  return naive_mlp(c.body(), concat_rows({&h, &zsa, &zs}), true);
}

Mat naive_actor(const SaleActor<double>& a, const Mat& obs, const Mat& zs) {
  const Mat h = naive_avg_l1_norm(naive_mlp(a.head(), obs, false));
  return naive_mlp(a.body(), concat_rows({&h, &zs}), false).array().tanh().matrix();
}

std::vector<uint8_t> saved(const SaleParts<double>& net) {
  ByteWriter out;
  net.save(out);
  return out.take();
}

}  // namespace

// ---------------------------------------------------------------------------
// ELU and the ELU Mlp
// ---------------------------------------------------------------------------

TEST(Elu, ForwardAndBackwardMatchFiniteDifferences) {
  Random rng(3);
  Mat z = random_normal(rng, 6, 5, 2.0);
  z(0, 0) = 0.0;
  z(1, 0) = -30.0;  // saturated: ELU' ~ 0
  const Mat g = random_normal(rng, 6, 5);
  const auto loss = [&]() { return weighted_sum(g, z.unaryExpr([](double v) { return naive_elu(v); })); };

  Mat y = z;
  elu_forward(y);
  int positive = 0;
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    EXPECT_NEAR(y.data()[i], naive_elu(z.data()[i]), 1e-15) << i;
    positive += z.data()[i] > 0;
  }
  ASSERT_GT(positive, 5);
  ASSERT_LT(positive, 25);
  EXPECT_EQ(y(0, 0), 0.0);

  Mat dz = g;
  elu_backward(y, dz);
  EXPECT_TRUE(gradients_match(dz, numeric_gradient(z, loss)));
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    const double derivative = z.data()[i] > 0 ? 1.0 : std::exp(z.data()[i]);
    EXPECT_NEAR(dz.data()[i], g.data()[i] * derivative, 1e-15 * std::abs(g.data()[i])) << i;
  }
}

class EluMlp : public ::testing::Test {
 protected:
  EluMlp() : net({5, 7, 6, 3}, Activation::kElu), rng(11) {
    net.initialize(rng);
    input = random_normal(rng, 5, 4, 2.0);
    g = random_normal(rng, 3, 4);
  }

  Mlp<double> net;
  Random rng;
  Mat input;
  Mat g;
};

TEST_F(EluMlp, ParameterAndInputGradientsMatchFiniteDifferences) {
  EXPECT_EQ(net.activation(), Activation::kElu);
  EXPECT_EQ(to_string(net.activation()), "elu");
  MlpTape<double> tape;
  tape.input() = input;
  net.forward(tape);
  EXPECT_NEAR((tape.output() - naive_mlp(net, input, true)).norm(), 0.0, 1e-14);
  net.gradients().setConstant(3.0);
  net.zero_gradients();
  Mat d_input;
  net.backward(tape, g, &d_input, true);
  const Vec analytic = net.gradients();

  const auto f = [&]() { return weighted_sum(g, naive_mlp(net, input, true)); };
  EXPECT_TRUE(gradients_match(analytic, numeric_gradient(net.edit_parameters().values(), f)));
  EXPECT_TRUE(gradients_match(d_input, numeric_gradient(input, f)));
  EXPECT_GT(d_input.norm(), 0.01);
  Eigen::Index offset = 0;
  for (int l = 0; l < net.num_layers(); ++l) {
    const Eigen::Index n = static_cast<Eigen::Index>(net.sizes()[l]) * net.sizes()[l + 1] + net.sizes()[l + 1];
    EXPECT_GT(analytic.segment(offset, n).norm(), 1e-3) << "layer " << l;
    offset += n;
  }

  // backward_into a buffer, written over, agrees.
  Vec buffer = Vec::Constant(analytic.size(), 5.0);
  Mat d_input_again;
  net.backward_into(tape, g, &d_input_again, &buffer, false);
  EXPECT_TRUE(gradients_match(buffer, analytic, 1e-14, 1e-16));
  EXPECT_TRUE(gradients_match(d_input_again, d_input, 1e-14, 1e-16));
}

// The activation is the one difference: the same parameters as a ReLU
// network give another output, the same bytes, and Polyak averaging refuses
// to mix the two.
TEST_F(EluMlp, DiffersFromReluOnlyInTheActivation) {
  Mlp<double> relu({5, 7, 6, 3});
  EXPECT_EQ(relu.activation(), Activation::kRelu);
  EXPECT_EQ(to_string(relu.activation()), "relu");
  relu.set_parameters(net.parameters());
  MlpTape<double> a, b;
  a.input() = input;
  b.input() = input;
  net.forward(a);
  relu.forward(b);
  EXPECT_GT((a.output() - b.output()).norm(), 1e-3);
  EXPECT_NEAR((b.output() - naive_mlp(relu, input, false)).norm(), 0.0, 1e-14);

  ByteWriter elu_bytes, relu_bytes;
  net.save(elu_bytes);
  relu.save(relu_bytes);
  EXPECT_EQ(elu_bytes.bytes(), relu_bytes.bytes());
  // Mlp's format: the sizes, then the parameters.
  ByteWriter expected;
  expected.put_array(net.sizes().data(), net.sizes().size());
  expected.put_array(net.parameters().data(), static_cast<size_t>(net.parameters().size()));
  EXPECT_EQ(relu_bytes.bytes(), expected.bytes());

  expect_throw_with<std::invalid_argument>([&] { polyak_average(relu, net, 0.5); },
                                           {"polyak_average", "activation", "relu", "elu"});
  Mlp<double> other({5, 7, 6, 3}, Activation::kElu);
  polyak_average(other, net, 1.0);
  EXPECT_EQ(other.parameters(), net.parameters());
}

// ---------------------------------------------------------------------------
// AvgL1Norm
// ---------------------------------------------------------------------------

TEST(AvgL1Norm, ForwardIsXOverTheMeanAbsoluteValue) {
  Random rng(1);
  const Mat x = random_normal(rng, 7, 4, 3.0);
  Mat y(7, 4);
  Row mean_abs;
  avg_l1_norm_forward<double>(x, y, mean_abs);
  EXPECT_NEAR((y - naive_avg_l1_norm(x)).norm(), 0.0, 1e-14);
  for (int b = 0; b < 4; ++b) {
    EXPECT_NEAR(mean_abs(b), x.col(b).cwiseAbs().mean(), 1e-15);
    EXPECT_NEAR(y.col(b).cwiseAbs().mean(), 1.0, 1e-15) << b;  // what the norm is for
  }
  // Scale-free: AvgL1Norm(c x) = AvgL1Norm(x) for c > 0.
  Mat y_scaled(7, 4);
  avg_l1_norm_forward<double>(Mat(1e3 * x), y_scaled, mean_abs);
  EXPECT_NEAR((y_scaled - y).norm(), 0.0, 1e-13);

  // Into rows of a larger matrix (a network's input), leaving the others.
  Mat big = Mat::Constant(10, 4, 9.0);
  avg_l1_norm_forward<double>(x, big.middleRows(2, 7), mean_abs);
  EXPECT_EQ(big.middleRows(2, 7), y);
  EXPECT_EQ(big.row(0), Row::Constant(4, 9.0));
  EXPECT_EQ(big.row(9), Row::Constant(4, 9.0));
}

TEST(AvgL1Norm, BackwardMatchesFiniteDifferences) {
  Random rng(2);
  Mat x = random_normal(rng, 6, 5);
  x(3, 1) = 0.0;  // sign(0) = 0, as PyTorch's |x| differentiates (and a central difference agrees)
  // Column 4 below the clamp: mean |x| ~ 1e-10 < eps, so y = x / eps.
  x.col(4) = random_normal(rng, 6, 1, 1e-10);
  const Mat g = random_normal(rng, 6, 5);
  // L = sum(g .* AvgL1Norm(x)) with the columns in `cols` replaced.
  const auto loss_with = [&](const Mat& cols, Eigen::Index first) {
    Mat whole = x;
    whole.middleCols(first, cols.cols()) = cols;
    return weighted_sum(g, naive_avg_l1_norm(whole));
  };

  Mat y(6, 5);
  Row mean_abs;
  avg_l1_norm_forward<double>(x, y, mean_abs);
  ASSERT_LT(mean_abs(4), kAvgL1NormEpsilon);
  Mat dx(6, 5);
  avg_l1_norm_backward<double>(y, mean_abs, g, dx);
  Mat unclamped = x.leftCols(4);
  EXPECT_TRUE(gradients_match(dx.leftCols(4), numeric_gradient(unclamped, [&]() { return loss_with(unclamped, 0); })));
  EXPECT_GT(dx.leftCols(4).norm(), 0.1);
  // The clamped column takes steps of its own size (1e-16): the others'
  // 1e-6 would leave the clamp. There the gradient is g / eps.
  Mat clamped = x.col(4);
  EXPECT_TRUE(gradients_match(dx.col(4), numeric_gradient(clamped, [&]() { return loss_with(clamped, 4); }, 1e-16)));
  EXPECT_TRUE(gradients_match(dx.col(4), Vec(g.col(4) / kAvgL1NormEpsilon), 1e-15, 0.0));

  // From blocks of larger matrices (the rows of a network's input and its
  // gradient), into a block.
  Mat big_y = Mat::Zero(9, 5), big_g = Mat::Zero(8, 5), big_dx = Mat::Constant(7, 5, 3.0);
  big_y.middleRows(1, 6) = y;
  big_g.bottomRows(6) = g;
  avg_l1_norm_backward<double>(big_y.middleRows(1, 6), mean_abs, big_g.bottomRows(6), big_dx.topRows(6));
  EXPECT_EQ(big_dx.topRows(6), dx);
  EXPECT_EQ(big_dx.row(6), Row::Constant(5, 3.0));
}

TEST(AvgL1Norm, RefusesShapesThatDoNotFit) {
  const Mat x = Mat::Ones(4, 3);
  Mat y(4, 2), y_ok(4, 3), dx_bad(3, 3);
  Row mean_abs;
  expect_throw_with<std::invalid_argument>([&] { avg_l1_norm_forward<double>(x, y, mean_abs); },
                                           {"avg_l1_norm_forward", "4 x 2", "4 x 3"});
  expect_throw_with<std::invalid_argument>(
      [&] {
        Mat empty(0, 3), empty_y(0, 3);
        avg_l1_norm_forward<double>(empty, empty_y, mean_abs);
      },
      {"no features"});
  avg_l1_norm_forward<double>(x, y_ok, mean_abs);
  expect_throw_with<std::invalid_argument>(
      [&] { avg_l1_norm_backward<double>(y_ok, mean_abs, Mat::Ones(4, 3), dx_bad); }, {"avg_l1_norm_backward"});
  expect_throw_with<std::invalid_argument>(
      [&] { avg_l1_norm_backward<double>(y_ok, Row::Ones(2), Mat::Ones(4, 3), y); }, {"2 means"});
}

// ---------------------------------------------------------------------------
// The sizes of TD7's networks (hdim = zs_dim = 256), as the PyTorch modules
// count their parameters, at Walker2d's 17 observations and 6 actions.
// ---------------------------------------------------------------------------

TEST(SaleSizes, Td7NetworksHaveThePapersLayers) {
  const SaleSizes td7{17, 6};
  EXPECT_EQ(td7.zs_dim, 256);
  EXPECT_EQ(td7.hidden, 256);
  const SaleEncoder<float> encoder(td7);
  const SaleCritic<float> critic(td7);
  const SaleActor<float> actor(td7);
  EXPECT_EQ(encoder.f().sizes(), (std::vector<int>{17, 256, 256, 256}));
  EXPECT_EQ(encoder.g().sizes(), (std::vector<int>{262, 256, 256, 256}));
  EXPECT_EQ(critic.head().sizes(), (std::vector<int>{23, 256}));
  EXPECT_EQ(critic.body().sizes(), (std::vector<int>{768, 256, 256, 1}));
  EXPECT_EQ(actor.head().sizes(), (std::vector<int>{17, 256}));
  EXPECT_EQ(actor.body().sizes(), (std::vector<int>{512, 256, 256, 6}));
  EXPECT_EQ(encoder.f().activation(), Activation::kElu);
  EXPECT_EQ(encoder.g().activation(), Activation::kElu);
  EXPECT_EQ(critic.body().activation(), Activation::kElu);
  EXPECT_EQ(actor.body().activation(), Activation::kRelu);
  // zs1..zs3: 17*256+256 + 2 (256*256+256); zsa1..zsa3: 262*256+256 + 2 (256*256+256).
  EXPECT_EQ(encoder.f().parameters().size(), 136192);
  EXPECT_EQ(encoder.g().parameters().size(), 198912);
  // q01: 23*256+256; q1: 768*256+256; q2: 256*256+256; q3: 256+1 (one of TD7's two Q heads).
  EXPECT_EQ(critic.head().parameters().size() + critic.body().parameters().size(), 269057);
  // l0: 17*256+256; l1: 512*256+256; l2: 256*256+256; l3: 256*6+6.
  EXPECT_EQ(actor.head().parameters().size() + actor.body().parameters().size(), 203270);
  EXPECT_EQ(encoder.num_parts(), 2);
  EXPECT_EQ(encoder.part_name(SaleEncoder<float>::kF), "f");
  EXPECT_EQ(encoder.part_name(SaleEncoder<float>::kG), "g");
  EXPECT_EQ(critic.part_name(SaleCritic<float>::kHead), "head");
  EXPECT_EQ(actor.part_name(SaleActor<float>::kBody), "body");
}

TEST(SaleSizes, BadSizesAreRefused) {
  const std::pair<const char*, int SaleSizes::*> fields[] = {{"obs_dim", &SaleSizes::obs_dim},
                                                             {"act_dim", &SaleSizes::act_dim},
                                                             {"zs_dim", &SaleSizes::zs_dim},
                                                             {"hidden", &SaleSizes::hidden}};
  for (const auto& [name, field] : fields) {
    for (int bad : {0, -3}) {
      SaleSizes s = small_sizes();
      s.*field = bad;
      const std::vector<std::string> parts = {name, std::to_string(bad), "must be positive"};
      expect_throw_with<std::invalid_argument>([&] { check_sale_sizes(s); }, parts);
      expect_throw_with<std::invalid_argument>([&] { SaleEncoder<double> e(s); }, parts);
      expect_throw_with<std::invalid_argument>([&] { SaleCritic<double> c(s); }, parts);
      expect_throw_with<std::invalid_argument>([&] { SaleActor<float> a(s); }, parts);
    }
  }
}

// ---------------------------------------------------------------------------
// Encoder
// ---------------------------------------------------------------------------

class Encoder : public ::testing::Test {
 protected:
  Encoder() : encoder(small_sizes()), rng(21) {
    encoder.initialize(rng);
    obs = random_normal(rng, kObs, kBatch);
    act = random_normal(rng, kAct, kBatch, 0.5);
    next_obs = random_normal(rng, kObs, kBatch);
  }

  SaleEncoder<double> encoder;
  Random rng;
  Mat obs, act, next_obs;
};

TEST_F(Encoder, ZsAndZsaMatchTheDefinitions) {
  SaleStatePass<double> s;
  SaleStateActionPass<double> sa;
  const Mat& zs = encoder.zs(obs, s);
  ASSERT_EQ(zs.rows(), kZs);
  ASSERT_EQ(zs.cols(), kBatch);
  EXPECT_NEAR((zs - naive_zs(encoder, obs)).norm(), 0.0, 1e-14);
  for (int b = 0; b < kBatch; ++b) EXPECT_NEAR(zs.col(b).cwiseAbs().mean(), 1.0, 1e-15);
  const Mat& zsa = encoder.zsa(zs, act, sa);
  EXPECT_NEAR((zsa - naive_zsa(encoder, zs, act)).norm(), 0.0, 1e-14);
  EXPECT_GT(zsa.cwiseAbs().maxCoeff(), 1e-2);
  // zsa is not normalised.
  EXPECT_GT(std::abs(zsa.col(0).cwiseAbs().mean() - 1.0), 1e-3);
}

// The encoder loss w.r.t. f's and g's parameters, by finite differences
// with next_zs computed once, before: the stop-gradient.
TEST_F(Encoder, LossAndGradientsMatchFiniteDifferencesWithTheNextEmbeddingFixed) {
  SaleStatePass<double> next;
  const Mat next_zs = encoder.zs(next_obs, next);
  SaleEncoderWorkspace<double> ws = encoder.make_workspace();
  for (Vec& g : ws.gradients) g.setConstant(7.0);  // stale values are written over
  const double loss = encoder.loss_and_gradients(ws, obs, act, next_zs, 1.0 / kBatch);
  EXPECT_NEAR(loss, naive_encoder_loss(encoder, obs, act, next_zs), 1e-13 * loss);
  EXPECT_GT(loss, 0.1);

  const SaleGradients<double> analytic = ws.gradients;
  const auto held = [&]() { return naive_encoder_loss(encoder, obs, act, next_zs); };
  const Vec numeric_f = numeric_gradient(encoder.f().edit_parameters().values(), held);
  const Vec numeric_g = numeric_gradient(encoder.g().edit_parameters().values(), held);
  EXPECT_TRUE(gradients_match(analytic[SaleEncoder<double>::kF], numeric_f)) << "f";
  EXPECT_TRUE(gradients_match(analytic[SaleEncoder<double>::kG], numeric_g)) << "g";
  EXPECT_GT(analytic[SaleEncoder<double>::kF].norm(), 1e-2);
  EXPECT_GT(analytic[SaleEncoder<double>::kG].norm(), 1e-2);

  // Without the stop-gradient (zs' recomputed from the perturbed f) f's
  // gradient is another one, so the check above does tell them apart; g's
  // is the same.
  const auto through = [&]() { return naive_encoder_loss(encoder, obs, act, naive_zs(encoder, next_obs)); };
  const Vec numeric_f_through = numeric_gradient(encoder.f().edit_parameters().values(), through);
  EXPECT_FALSE(gradients_match(analytic[SaleEncoder<double>::kF], numeric_f_through));
  EXPECT_GT((numeric_f_through - numeric_f).norm(), 1e-2 * numeric_f.norm());
  EXPECT_TRUE(gradients_match(analytic[SaleEncoder<double>::kG],
                              numeric_gradient(encoder.g().edit_parameters().values(), through)));

  // The networks' own gradients() are not used.
  EXPECT_EQ(encoder.f().gradients().squaredNorm(), 0.0);
  EXPECT_EQ(encoder.g().gradients().squaredNorm(), 0.0);
}

// Two slices with scale 1 / (whole batch) add up to the whole batch.
TEST_F(Encoder, SlicesWithScaleAddUpToTheWholeBatch) {
  SaleStatePass<double> next;
  const Mat next_zs = encoder.zs(next_obs, next);
  SaleEncoderWorkspace<double> whole = encoder.make_workspace(), a = encoder.make_workspace(),
                               b = encoder.make_workspace();
  const double scale = 1.0 / kBatch;
  const double loss = encoder.loss_and_gradients(whole, obs, act, next_zs, scale);
  const double loss_a = encoder.loss_and_gradients(a, obs.leftCols(2), act.leftCols(2), next_zs.leftCols(2), scale);
  const double loss_b =
      encoder.loss_and_gradients(b, obs.rightCols(3), act.rightCols(3), next_zs.rightCols(3), scale);
  EXPECT_NEAR(loss_a + loss_b, loss, 1e-13 * loss);
  for (int i = 0; i < encoder.num_parts(); ++i) {
    EXPECT_TRUE(gradients_match(Vec(a.gradients[i] + b.gradients[i]), whole.gradients[i], 1e-12, 1e-14)) << i;
  }
}

// dL/da through g, for an upstream dL/dzsa; no parameter gradients.
TEST_F(Encoder, ActionGradientThroughGMatchesFiniteDifferences) {
  SaleStatePass<double> s;
  SaleStateActionPass<double> sa;
  const Mat zs = encoder.zs(obs, s);
  encoder.zsa(zs, act, sa);
  const Mat d_zsa = random_normal(rng, kZs, kBatch);
  const Mat start = random_normal(rng, kAct, kBatch);
  Mat d_action = start;  // added to
  encoder.add_action_gradient(sa, d_zsa, d_action);
  const auto f = [&]() { return weighted_sum(d_zsa, naive_zsa(encoder, zs, act)); };
  EXPECT_TRUE(gradients_match(Mat(d_action - start), numeric_gradient(act, f)));
  EXPECT_GT((d_action - start).norm(), 1e-3);
  EXPECT_EQ(encoder.f().gradients().squaredNorm(), 0.0);
  EXPECT_EQ(encoder.g().gradients().squaredNorm(), 0.0);
}

TEST_F(Encoder, BadInputsAreRefused) {
  SaleStatePass<double> s;
  SaleStateActionPass<double> sa;
  expect_throw_with<std::invalid_argument>([&] { encoder.zs(Mat::Zero(kObs + 1, 2), s); },
                                           {"SaleEncoder::zs", "observations", "4 x 2", "3 x 2"});
  const Mat zs = encoder.zs(obs, s);
  expect_throw_with<std::invalid_argument>([&] { encoder.zsa(zs, Mat::Zero(kAct, kBatch - 1), sa); },
                                           {"SaleEncoder::zsa", "actions"});
  expect_throw_with<std::invalid_argument>([&] { encoder.zsa(Mat::Zero(kZs + 1, kBatch), act, sa); },
                                           {"SaleEncoder::zsa", "zs"});
  SaleEncoderWorkspace<double> ws = encoder.make_workspace();
  expect_throw_with<std::invalid_argument>(
      [&] { encoder.loss_and_gradients(ws, obs, act, Mat::Zero(kZs, kBatch + 1), 1.0); }, {"next_zs"});
  ws.gradients.pop_back();
  expect_throw_with<std::invalid_argument>([&] { encoder.loss_and_gradients(ws, obs, act, zs, 1.0); },
                                           {"1 gradient buffers for 2 parts"});
  ws = encoder.make_workspace();
  ws.gradients[1].resize(3);
  expect_throw_with<std::invalid_argument>([&] { encoder.loss_and_gradients(ws, obs, act, zs, 1.0); },
                                           {"gradient buffer of g", "3 values"});
  Mat d_action = Mat::Zero(kAct, kBatch);
  SaleStateActionPass<double> never_run;
  expect_throw_with<std::invalid_argument>(
      [&] { encoder.add_action_gradient(never_run, Mat::Zero(kZs, kBatch), d_action); }, {"not a zsa() pass"});
  encoder.zsa(zs, act, sa);
  Mat wrong_action = Mat::Zero(kAct + 1, kBatch);
  expect_throw_with<std::invalid_argument>(
      [&] { encoder.add_action_gradient(sa, Mat::Zero(kZs, kBatch), wrong_action); }, {"d_action"});
  expect_throw_with<std::invalid_argument>(
      [&] { encoder.add_action_gradient(sa, Mat::Zero(kZs, kBatch - 1), d_action); }, {"d_zsa"});
}

// ---------------------------------------------------------------------------
// Critic
// ---------------------------------------------------------------------------

class Critic : public ::testing::Test {
 protected:
  Critic() : critic(small_sizes()), encoder(small_sizes()), rng(31) {
    critic.initialize(rng);
    encoder.initialize(rng);
    obs = random_normal(rng, kObs, kBatch);
    act = random_normal(rng, kAct, kBatch, 0.5);
    SaleStatePass<double> s;
    zs = encoder.zs(obs, s);
    d_q = random_normal(rng, 1, kBatch);
  }

  // L = sum_b d_q(b) Q(s_b, a_b, g(zs_b, a_b), zs_b), naively.
  double naive_loss() const { return d_q.dot(naive_critic(critic, obs, act, naive_zsa(encoder, zs, act), zs).row(0)); }

  SaleCritic<double> critic;
  SaleEncoder<double> encoder;
  Random rng;
  Mat obs, act, zs;
  Row d_q;
};

TEST_F(Critic, ParameterGradientsMatchFiniteDifferences) {
  SaleStateActionPass<double> sa;
  const Mat zsa = encoder.zsa(zs, act, sa);
  SaleCriticPass<double> pass;
  const Mat& q = critic.forward(obs, act, zsa, zs, pass);
  ASSERT_EQ(q.rows(), 1);
  ASSERT_EQ(q.cols(), kBatch);
  EXPECT_NEAR((q - naive_critic(critic, obs, act, zsa, zs)).norm(), 0.0, 1e-14);

  SaleGradients<double> gradients = critic.make_gradients();
  for (Vec& g : gradients) g.setConstant(7.0);
  critic.backward(pass, d_q, gradients, /*accumulate=*/false);
  const auto f = [&]() { return naive_loss(); };
  EXPECT_TRUE(gradients_match(gradients[SaleCritic<double>::kHead],
                              numeric_gradient(critic.head().edit_parameters().values(), f)))
      << "head";
  EXPECT_TRUE(gradients_match(gradients[SaleCritic<double>::kBody],
                              numeric_gradient(critic.body().edit_parameters().values(), f)))
      << "body";
  EXPECT_GT(gradients[SaleCritic<double>::kHead].norm(), 1e-3);
  EXPECT_GT(gradients[SaleCritic<double>::kBody].norm(), 1e-3);

  // Accumulating adds: a second backward doubles them.
  const SaleGradients<double> once = gradients;
  critic.backward(pass, d_q, gradients);
  for (int i = 0; i < 2; ++i) EXPECT_TRUE(gradients_match(gradients[i], Vec(2.0 * once[i]), 1e-14, 1e-16)) << i;
  // Nothing flows into the encoder.
  EXPECT_EQ(encoder.f().gradients().squaredNorm(), 0.0);
  EXPECT_EQ(encoder.g().gradients().squaredNorm(), 0.0);
}

// dL/da along the head's path alone (zsa held), and dL/dzsa.
TEST_F(Critic, InputGradientsMatchFiniteDifferences) {
  SaleStateActionPass<double> sa;
  Mat zsa = encoder.zsa(zs, act, sa);
  SaleCriticPass<double> pass;
  critic.forward(obs, act, zsa, zs, pass);
  const Mat start = random_normal(rng, kAct, kBatch);
  Mat d_action = start, d_zsa = Mat::Constant(1, 1, 4.0);  // d_zsa is written over, whatever its shape
  critic.add_input_gradients(pass, d_q, d_action, d_zsa);
  const auto f = [&]() { return d_q.dot(naive_critic(critic, obs, act, zsa, zs).row(0)); };
  EXPECT_TRUE(gradients_match(Mat(d_action - start), numeric_gradient(act, f)));
  EXPECT_TRUE(gradients_match(d_zsa, numeric_gradient(zsa, f)));
  EXPECT_GT((d_action - start).norm(), 1e-3);
  EXPECT_GT(d_zsa.norm(), 1e-3);
}

// dQ/da through both paths: the head's [s; a] and zsa = g(zs, a), the
// encoder's g inside the finite differences.
TEST_F(Critic, ActionGradientThroughBothPathsMatchesFiniteDifferences) {
  SaleStateActionPass<double> sa;
  const Mat zsa = encoder.zsa(zs, act, sa);
  SaleCriticPass<double> pass;
  critic.forward(obs, act, zsa, zs, pass);
  const SaleGradients<double> none = critic.make_gradients();
  const Vec critic_params = critic.body().parameters(), encoder_params = encoder.g().parameters();

  const Mat start = random_normal(rng, kAct, kBatch);
  Mat d_action = start;
  add_sale_action_gradient(critic, pass, encoder, sa, d_q, d_action);
  const Mat analytic = d_action - start;
  const auto f = [&]() { return naive_loss(); };
  EXPECT_TRUE(gradients_match(analytic, numeric_gradient(act, f)));

  // Both paths carry weight: the head's alone is not the gradient.
  Mat head_only = Mat::Zero(kAct, kBatch), d_zsa;
  critic.add_input_gradients(pass, d_q, head_only, d_zsa);
  EXPECT_GT((analytic - head_only).norm(), 1e-2 * analytic.norm());
  EXPECT_GT(head_only.norm(), 1e-2 * analytic.norm());

  // No parameter gradients, and no parameter changed.
  EXPECT_EQ(critic.head().gradients().squaredNorm() + critic.body().gradients().squaredNorm(), 0.0);
  EXPECT_EQ(encoder.f().gradients().squaredNorm() + encoder.g().gradients().squaredNorm(), 0.0);
  EXPECT_EQ(critic.body().parameters(), critic_params);
  EXPECT_EQ(encoder.g().parameters(), encoder_params);
}

TEST_F(Critic, BadInputsAreRefused) {
  SaleStateActionPass<double> sa;
  const Mat zsa = encoder.zsa(zs, act, sa);
  SaleCriticPass<double> pass;
  expect_throw_with<std::invalid_argument>([&] { critic.forward(obs, act, zsa, Mat::Zero(kZs, kBatch - 1), pass); },
                                           {"SaleCritic::forward", "zs", "4 x 4", "4 x 5"});
  expect_throw_with<std::invalid_argument>([&] { critic.forward(obs, act, Mat::Zero(kZs + 1, kBatch), zs, pass); },
                                           {"SaleCritic::forward", "zsa"});
  expect_throw_with<std::invalid_argument>([&] { critic.forward(obs, Mat::Zero(kAct + 1, kBatch), zsa, zs, pass); },
                                           {"SaleCritic::forward", "actions"});
  expect_throw_with<std::invalid_argument>([&] { critic.forward(Mat::Zero(1, kBatch), act, zsa, zs, pass); },
                                           {"SaleCritic::forward", "observations"});
  SaleGradients<double> gradients = critic.make_gradients();
  SaleCriticPass<double> never_run;
  expect_throw_with<std::invalid_argument>([&] { critic.backward(never_run, d_q, gradients); },
                                           {"SaleCritic::backward", "not a forward pass"});
  critic.forward(obs, act, zsa, zs, pass);
  expect_throw_with<std::invalid_argument>([&] { critic.backward(pass, Row::Zero(kBatch + 1), gradients); },
                                           {"SaleCritic::backward", "6 samples"});
  SaleGradients<double> one = {gradients[0]};
  expect_throw_with<std::invalid_argument>([&] { critic.backward(pass, d_q, one); }, {"1 gradient buffers"});
  Mat d_action = Mat::Zero(kAct, kBatch - 1), d_zsa;
  expect_throw_with<std::invalid_argument>([&] { critic.add_input_gradients(pass, d_q, d_action, d_zsa); },
                                           {"d_action"});
  SaleEncoder<double> other(SaleSizes{kObs, kAct, kZs + 1, kHidden});
  Mat d_action_ok = Mat::Zero(kAct, kBatch);
  expect_throw_with<std::invalid_argument>([&] { add_sale_action_gradient(critic, pass, other, sa, d_q, d_action_ok); },
                                           {"differ in zs_dim"});
}

// ---------------------------------------------------------------------------
// Actor
// ---------------------------------------------------------------------------

class Actor : public ::testing::Test {
 protected:
  Actor() : actor(small_sizes()), encoder(small_sizes()), rng(41) {
    actor.initialize(rng);
    encoder.initialize(rng);
    obs = random_normal(rng, kObs, kBatch);
    SaleStatePass<double> s;
    zs = encoder.zs(obs, s);
    d_action = random_normal(rng, kAct, kBatch);
  }

  SaleActor<double> actor;
  SaleEncoder<double> encoder;
  Random rng;
  Mat obs, zs, d_action;
};

TEST_F(Actor, ParameterGradientsMatchFiniteDifferences) {
  SaleActorPass<double> pass;
  const Mat& a = actor.forward(obs, zs, pass);
  ASSERT_EQ(a.rows(), kAct);
  ASSERT_EQ(a.cols(), kBatch);
  EXPECT_NEAR((a - naive_actor(actor, obs, zs)).norm(), 0.0, 1e-14);
  EXPECT_LT(a.cwiseAbs().maxCoeff(), 1.0);

  SaleGradients<double> gradients = actor.make_gradients();
  for (Vec& g : gradients) g.setConstant(7.0);
  actor.backward(pass, d_action, gradients, /*accumulate=*/false);
  const auto f = [&]() { return weighted_sum(d_action, naive_actor(actor, obs, zs)); };
  EXPECT_TRUE(gradients_match(gradients[SaleActor<double>::kHead],
                              numeric_gradient(actor.head().edit_parameters().values(), f)))
      << "head";
  EXPECT_TRUE(gradients_match(gradients[SaleActor<double>::kBody],
                              numeric_gradient(actor.body().edit_parameters().values(), f)))
      << "body";
  EXPECT_GT(gradients[SaleActor<double>::kHead].norm(), 1e-3);
  EXPECT_GT(gradients[SaleActor<double>::kBody].norm(), 1e-3);

  const SaleGradients<double> once = gradients;
  actor.backward(pass, d_action, gradients);
  for (int i = 0; i < 2; ++i) EXPECT_TRUE(gradients_match(gradients[i], Vec(2.0 * once[i]), 1e-14, 1e-16)) << i;
  EXPECT_EQ(encoder.f().gradients().squaredNorm(), 0.0);
}

TEST_F(Actor, BadInputsAreRefused) {
  SaleActorPass<double> pass;
  expect_throw_with<std::invalid_argument>([&] { actor.forward(obs, Mat::Zero(kZs, kBatch + 1), pass); },
                                           {"SaleActor::forward", "zs"});
  expect_throw_with<std::invalid_argument>([&] { actor.forward(Mat::Zero(kObs - 1, kBatch), zs, pass); },
                                           {"SaleActor::forward", "observations"});
  SaleGradients<double> gradients = actor.make_gradients();
  expect_throw_with<std::invalid_argument>([&] { actor.backward(pass, d_action, gradients); },
                                           {"SaleActor::backward", "not a forward pass"});
  actor.forward(obs, zs, pass);
  expect_throw_with<std::invalid_argument>([&] { actor.backward(pass, Mat::Zero(kAct + 1, kBatch), gradients); },
                                           {"SaleActor::backward", "d_action"});
  gradients[0].resize(1);
  expect_throw_with<std::invalid_argument>([&] { actor.backward(pass, d_action, gradients); },
                                           {"gradient buffer of head"});
}

// ---------------------------------------------------------------------------
// Float, parts and Adam, save and load
// ---------------------------------------------------------------------------

// The float networks compute what the double ones do, to float's precision.
TEST(SaleFloat, AgreesWithDouble) {
  Random rd(51), rf(51);
  SaleEncoder<double> ed(small_sizes());
  SaleEncoder<float> ef(small_sizes());
  SaleCritic<double> cd(small_sizes());
  SaleCritic<float> cf(small_sizes());
  SaleActor<double> ad(small_sizes());
  SaleActor<float> af(small_sizes());
  ed.initialize(rd);
  cd.initialize(rd);
  ad.initialize(rd);
  ef.initialize(rf);
  cf.initialize(rf);
  af.initialize(rf);
  Random rng(52);
  const Mat obs = random_normal(rng, kObs, kBatch), act = random_normal(rng, kAct, kBatch, 0.5);
  const Matrix obs_f = obs.cast<float>(), act_f = act.cast<float>();
  SaleStatePass<double> sd;
  SaleStatePass<float> sf;
  SaleStateActionPass<double> sad;
  SaleStateActionPass<float> saf;
  const Mat zs = ed.zs(obs, sd);
  const Matrix& zs_f = ef.zs(obs_f, sf);
  const Mat zsa = ed.zsa(zs, act, sad);
  const Matrix& zsa_f = ef.zsa(zs_f, act_f, saf);
  EXPECT_LT((zs_f.cast<double>() - zs).norm(), 1e-5 * zs.norm());
  EXPECT_LT((zsa_f.cast<double>() - zsa).norm(), 1e-5 * zsa.norm());
  SaleCriticPass<double> pd;
  SaleCriticPass<float> pf;
  const Mat q = cd.forward(obs, act, zsa, zs, pd);
  EXPECT_LT((cf.forward(obs_f, act_f, zsa_f, zs_f, pf).cast<double>() - q).norm(), 1e-5 * q.norm());
  SaleActorPass<double> qd;
  SaleActorPass<float> qf;
  const Mat a = ad.forward(obs, zs, qd);
  EXPECT_LT((af.forward(obs_f, zs_f, qf).cast<double>() - a).norm(), 1e-5 * a.norm());

  Matrix d_action = Matrix::Zero(kAct, kBatch);
  Mat d_action_d = Mat::Zero(kAct, kBatch);
  const Row d_q = Row::Ones(kBatch);
  add_sale_action_gradient(cf, pf, ef, saf, RowVectorT<float>(d_q.cast<float>()), d_action);
  add_sale_action_gradient(cd, pd, ed, sad, d_q, d_action_d);
  EXPECT_LT((d_action.cast<double>() - d_action_d).norm(), 1e-5 * d_action_d.norm());
}

// An Adam per part steps exactly as one Adam over the concatenated
// parameters would: the parts can be stepped by the learner's per-network
// machinery.
TEST(SaleParts, AnAdamPerPartIsOneAdamOverTheConcatenation) {
  Random rng(61);
  SaleCritic<double> per_part(small_sizes());
  per_part.initialize(rng);
  const Eigen::Index nh = per_part.head().parameters().size(), nb = per_part.body().parameters().size();
  Vec whole(nh + nb);
  whole << per_part.head().parameters(), per_part.body().parameters();
  std::vector<Adam<double>> adams = {Adam<double>(nh, AdamConfig{}), Adam<double>(nb, AdamConfig{})};
  Adam<double> one(nh + nb, AdamConfig{});
  for (int step = 0; step < 3; ++step) {
    const SaleGradients<double> g = {random_normal(rng, nh, 1), random_normal(rng, nb, 1)};
    Vec g_whole(nh + nb);
    g_whole << g[0], g[1];
    for (int i = 0; i < 2; ++i) adams[i].step(per_part.part(i).edit_parameters().values(), g[i]);
    one.step(whole, g_whole);
  }
  EXPECT_EQ(whole.head(nh), per_part.head().parameters());
  EXPECT_EQ(whole.tail(nb), per_part.body().parameters());
}

TEST(SaleParts, InitializeIsPyTorchsDefaultPartByPartInOrder) {
  SaleEncoder<double> encoder(small_sizes());
  encoder.f().gradients().setConstant(1.0);
  Random rng(71), same(71);
  encoder.initialize(rng);
  EXPECT_EQ(encoder.f().gradients().squaredNorm(), 0.0);
  Mlp<double> f({kObs, kHidden, kHidden, kZs}), g({kZs + kAct, kHidden, kHidden, kZs});
  f.initialize(same);
  g.initialize(same);
  EXPECT_EQ(encoder.f().parameters(), f.parameters());
  EXPECT_EQ(encoder.g().parameters(), g.parameters());
  const SaleGradients<double> zero = encoder.make_gradients();
  ASSERT_EQ(zero.size(), 2u);
  EXPECT_EQ(zero[1].size(), g.parameters().size());
  EXPECT_EQ(zero[1].squaredNorm(), 0.0);
}

template <typename Net>
void check_round_trip(uint64_t seed) {
  Net a(small_sizes()), b(small_sizes());
  Random ra(seed), rb(seed + 1);
  a.initialize(ra);
  b.initialize(rb);
  ASSERT_NE(saved(a), saved(b));
  const std::vector<uint8_t> bytes = saved(a);
  // The parts' Mlp::save, one after another.
  ByteWriter expected;
  for (int i = 0; i < a.num_parts(); ++i) a.part(i).save(expected);
  EXPECT_EQ(bytes, expected.bytes());
  ByteReader in(bytes);
  b.load(in, "net");
  EXPECT_EQ(in.remaining(), 0u);
  for (int i = 0; i < a.num_parts(); ++i) EXPECT_EQ(b.part(i).parameters(), a.part(i).parameters()) << i;
  EXPECT_EQ(saved(b), bytes);
  // Truncated: refused, nothing changed.
  Net c(small_sizes());
  Random rc(seed + 2);
  c.initialize(rc);
  const std::vector<uint8_t> before = saved(c);
  const std::vector<uint8_t> cut(bytes.begin(), bytes.end() - 8);
  ByteReader short_in(cut);
  expect_throw_with<std::runtime_error>([&] { c.load(short_in, "net"); }, {"truncated"});
  EXPECT_EQ(saved(c), before);
}

TEST(SaleSaveLoad, RoundTrips) {
  check_round_trip<SaleEncoder<double>>(81);
  check_round_trip<SaleCritic<double>>(82);
  check_round_trip<SaleActor<double>>(83);
}

// Another act_dim gives the same f but another g: the load refuses g,
// naming it, and leaves f as it was too.
TEST(SaleSaveLoad, OtherSizesAreRefusedAndNothingChanges) {
  SaleSizes other = small_sizes();
  other.act_dim = kAct + 1;
  SaleEncoder<double> a(other), b(small_sizes());
  Random ra(91), rb(92);
  a.initialize(ra);
  b.initialize(rb);
  ASSERT_EQ(a.f().sizes(), b.f().sizes());
  const std::vector<uint8_t> before = saved(b);
  const std::vector<uint8_t> bytes = saved(a);
  ByteReader in(bytes);
  expect_throw_with<std::runtime_error>([&] { b.load(in, "encoder"); }, {"encoder g", "different layer sizes"});
  EXPECT_EQ(saved(b), before);

  // A non-finite parameter is refused too.
  SaleActor<double> actor(small_sizes()), target(small_sizes());
  actor.initialize(ra);
  target.initialize(rb);
  actor.body().edit_parameters().values()(3) = std::nan("");
  const std::vector<uint8_t> nan_bytes = saved(actor);
  ByteReader nan_in(nan_bytes);
  const std::vector<uint8_t> target_before = saved(target);
  expect_throw_with<std::runtime_error>([&] { target.load(nan_in, "actor"); }, {"actor body"});
  EXPECT_EQ(saved(target), target_before);
}

}  // namespace opac

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
