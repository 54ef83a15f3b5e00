// Finite-difference helpers shared by the gradient tests (double precision):
// central differences of a loss with respect to a matrix's elements, and a
// comparison of analytic and numeric gradients by element and norm.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <sstream>

#include "opac/nn/tensor.hpp"
#include "opac/util/random.hpp"

namespace opac {
namespace gradient_check {

using Mat = MatrixT<double>;
using Vec = VectorT<double>;

constexpr double kStep = 1e-6;     // central-difference step
constexpr double kRelTol = 1e-6;   // |a - n| / max(1e-8, |a| + |n|)
constexpr double kAbsTol = 1e-9;   // floor for elements that are round-off sized

inline Mat random_normal(Random& rng, Eigen::Index rows, Eigen::Index cols, double scale = 1.0) {
  Mat m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = scale * rng.normal();
  return m;
}

// Central differences of loss() with respect to every element of x (a
// matrix or vector, changed in place and restored).
template <typename Derived>
Vec numeric_gradient(Eigen::PlainObjectBase<Derived>& x, const std::function<double()>& loss, double h = kStep) {
  Vec g(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double old = x.data()[i];
    x.data()[i] = old + h;
    const double lp = loss();
    x.data()[i] = old - h;
    const double lm = loss();
    x.data()[i] = old;
    g(i) = (lp - lm) / (2 * h);
  }
  return g;
}

// Element by element, |a - n| / max(1e-8, |a| + |n|) <= rel_tol unless
// |a - n| <= abs_tol (round-off of the differences), and as a norm ratio.
template <typename A, typename N>
::testing::AssertionResult gradients_match(const Eigen::MatrixBase<A>& analytic_in, const Eigen::MatrixBase<N>& numeric_in,
                                           double rel_tol = kRelTol, double abs_tol = kAbsTol) {
  const Mat am = analytic_in;
  const Mat nm = numeric_in;
  const Eigen::Map<const Vec> a(am.data(), am.size());
  const Eigen::Map<const Vec> n(nm.data(), nm.size());
  if (a.size() != n.size()) return ::testing::AssertionFailure() << "size " << a.size() << " vs " << n.size();
  double worst = 0, worst_rel = 0, worst_abs = 0;
  Eigen::Index worst_i = -1;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    const double diff = std::abs(a(i) - n(i));
    const double rel = diff / std::max(1e-8, std::abs(a(i)) + std::abs(n(i)));
    worst_rel = std::max(worst_rel, rel);
    worst_abs = std::max(worst_abs, diff);
    if (diff > abs_tol && rel > worst) {
      worst = rel;
      worst_i = i;
    }
  }
  const double norm_ratio = (a - n).norm() / std::max(1e-8, a.norm() + n.norm());
  if (worst > rel_tol || norm_ratio > rel_tol) {
    std::ostringstream msg;
    msg << "worst element " << worst_i << ": rel err " << worst;
    if (worst_i >= 0) msg << " (analytic " << a(worst_i) << ", numeric " << n(worst_i) << ")";
    msg << "; norm ratio " << norm_ratio;
    return ::testing::AssertionFailure() << msg.str();
  }
  if (std::getenv("OPAC_GRADCHECK_VERBOSE") != nullptr) {
    std::printf(
        "  gradient check: %ld elements, worst rel err %.3g (%.3g among those above the abs floor), worst abs err "
        "%.3g, norm ratio %.3g\n",
        static_cast<long>(a.size()), worst_rel, worst, worst_abs, norm_ratio);
  }
  return ::testing::AssertionSuccess() << "worst rel err " << worst << ", norm ratio " << norm_ratio;
}

}  // namespace gradient_check
}  // namespace opac
