// Finite-difference checks (double precision) of TD7's SALE building blocks:
// the ELU Mlp, its forward pass against a naive one, and what tells it from
// a ReLU network.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "opac/io/byte_stream.hpp"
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

}  // namespace opac

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
