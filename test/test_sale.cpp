// Finite-difference checks (double precision) of TD7's SALE building blocks:
// the ELU Mlp and AvgL1Norm, their forward passes against naive ones, what
// tells the ELU Mlp from a ReLU network, and bad shapes refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "opac/io/byte_stream.hpp"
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

}  // namespace opac

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
