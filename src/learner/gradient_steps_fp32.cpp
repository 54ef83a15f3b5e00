// The fp32 gradient steps (gradient_steps.hpp): Eigen sums and Adam::step,
// network after network.
#include <cmath>

#include "opac/learner/gradient_steps.hpp"
#include "opac/learner/learner.hpp"

namespace opac {
namespace {

template <typename T>
class Fp32GradientSteps final : public GradientSteps<T> {
 public:
  explicit Fp32GradientSteps(int slices) : slices_(slices) {}

  void step(const SteppedNetworks<T>& networks) override {
    for (int i = 0; i < networks.count(); ++i) {
      Mlp<T>& net = networks.network(i);
      VectorT<T>& g = net.gradients();
      g = networks.slice_gradient(0, i);
      for (int k = 1; k < slices_; ++k) g += networks.slice_gradient(k, i);
      // A finite squared norm: every gradient is finite and so is Adam's
      // second moment of it.
      if (!std::isfinite(g.squaredNorm())) throw DivergenceError(networks.name(i), "its gradient is not finite");
      // The edit's end refreshes the bf16 copies (nothing to do in fp32).
      networks.optimizer(i).step(net.edit_parameters().values(), g);
    }
  }

 protected:
  using typename GradientSteps<T>::Task;
  void run_per_network(int count, Task task, void* context) override {
    for (int i = 0; i < count; ++i) task(context, i);
  }

 private:
  int slices_;
};

}  // namespace

template <typename T>
std::unique_ptr<GradientSteps<T>> make_fp32_gradient_steps(int slices) {
  return std::make_unique<Fp32GradientSteps<T>>(slices);
}

template std::unique_ptr<GradientSteps<float>> make_fp32_gradient_steps<float>(int);
template std::unique_ptr<GradientSteps<double>> make_fp32_gradient_steps<double>(int);

}  // namespace opac
