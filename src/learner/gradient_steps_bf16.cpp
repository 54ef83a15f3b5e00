// The bf16 gradient steps (gradient_steps.hpp): the team shares every
// network's sum, check and Adam step, each member a contiguous part of the
// parameters, with fused AVX-512 passes (update_kernels.hpp).
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "opac/nn/update_kernels.hpp"
#include "opac/learner/gradient_steps.hpp"
#include "opac/learner/learner.hpp"

namespace opac {
namespace {

class Bf16GradientSteps final : public GradientSteps<float> {
 public:
  Bf16GradientSteps(ForkJoin& team, int slices) : team_(team), slices_(slices) {}

  void step(const SteppedNetworks<float>& networks) override {
    const int count = networks.count();
    const int members = team_.size();
    const int parts = slices_;
    partial_norms_.resize(static_cast<size_t>(members) * count);
    gradient_parts_.resize(static_cast<size_t>(members) * parts);
    step_params_.resize(count);
    step_grads_.resize(count);
    for (int i = 0; i < count; ++i) step_grads_[i] = networks.network(i).gradients().data();
    // Member `member`'s part of n parameters, in whole blocks of one
    // AVX-512 register's floats.
    constexpr Eigen::Index kBlock = 16;
    auto part_of = [members](Eigen::Index n, int member) {
      const Eigen::Index blocks = (n + kBlock - 1) / kBlock;
      const Eigen::Index begin = std::min<Eigen::Index>(n, blocks * member / members * kBlock);
      const Eigen::Index end = std::min<Eigen::Index>(n, blocks * (member + 1) / members * kBlock);
      return std::make_pair(begin, end);
    };
    // 1. The sum of the slices' gradients, with each member's part of its
    // squared norm.
    auto sum = [&](int member) {
      const float** p = gradient_parts_.data() + static_cast<size_t>(member) * parts;
      for (int i = 0; i < count; ++i) {
        const auto [begin, end] = part_of(networks.network(i).gradients().size(), member);
        for (int k = 0; k < parts; ++k) p[k] = networks.slice_gradient(k, i).data() + begin;
        partial_norms_[static_cast<size_t>(member) * count + i] =
            avx512::sum_and_square_norm(step_grads_[i] + begin, p, parts, end - begin);
      }
    };
    team_.run(sum);
    // 2. Every network's check before any step.
    for (int i = 0; i < count; ++i) {
      float norm = 0;
      for (int member = 0; member < members; ++member) norm += partial_norms_[static_cast<size_t>(member) * count + i];
      if (!std::isfinite(norm)) throw DivergenceError(networks.name(i), "its gradient is not finite");
    }
    // 3. Adam, each member its part, in place in an edit of every network.
    edits_.clear();
    for (int i = 0; i < count; ++i) {
      networks.optimizer(i).begin_step();
      edits_.push_back(networks.network(i).edit_parameters());
      step_params_[i] = edits_[i].values().data();
    }
    auto adam = [&](int member) {
      for (int i = 0; i < count; ++i) {
        const auto [begin, end] = part_of(networks.network(i).gradients().size(), member);
        networks.optimizer(i).step_range(begin, end, step_params_[i], step_grads_[i]);
      }
    };
    team_.run(adam);
    // 4. The bf16 weight copies: the edits' ends, one network per member at a time.
    auto finish = [this](int i) { edits_[i].finish(); };
    for_each_network(count, finish);
    edits_.clear();
  }

 protected:
  void run_per_network(int count, Task task, void* context) override {
    if (team_.size() > 1) {
      const int members = team_.size();
      auto share = [task, context, count, members](int member) {
        for (int i = member; i < count; i += members) task(context, i);
      };
      team_.run(share);
    } else {
      for (int i = 0; i < count; ++i) task(context, i);
    }
  }

 private:
  ForkJoin& team_;
  int slices_;
  // Work space, sized on the first steps, then reused.
  std::vector<float> partial_norms_;            // [member][network]
  std::vector<const float*> gradient_parts_;    // [member][slice]
  std::vector<float*> step_params_, step_grads_;  // [network]
  std::vector<Mlp<float>::ParameterEdit> edits_;  // [network], during 3. and 4.
};

}  // namespace

std::unique_ptr<GradientSteps<float>> make_bf16_gradient_steps(ForkJoin& team, int slices) {
  return std::make_unique<Bf16GradientSteps>(team, slices);
}

}  // namespace opac
