// The learner's gradient steps, one interface with an implementation per
// precision. A step of a group of networks (the critics, or the actor) does,
// for every network i of the group:
//   1. its gradient: the sum of the slices' gradients of i (one per thread),
//   2. the divergence check: DivergenceError naming i, before its step, when
//      that gradient is not finite,
//   3. one Adam step of its parameters, in an edit of them (Mlp::edit_parameters),
//   4. the edit's end, which refreshes its bf16 weight copies (nothing to do
//      in fp32).
// for_each_network runs the other per-network serial work of an update (the
// Polyak averaging) the same way.
//
// fp32 (gradient_steps_fp32.cpp): Eigen sums and Adam::step, network after
// network, checking and stepping each in turn.
// bf16 (gradient_steps_bf16.cpp, float learner only): the products are fast
// enough there that these serial steps weigh, so the team shares them: each
// member a contiguous part (whole 16-float blocks) of every network's
// parameters, the sum with its squared norm one fused AVX-512 pass, every
// network checked before any is stepped, Adam one fused pass; the same
// numbers for any team size.
#pragma once

#include <memory>
#include <string>

#include "opac/nn/adam.hpp"
#include "opac/nn/mlp.hpp"
#include "opac/nn/precision.hpp"
#include "opac/util/fork_join.hpp"

namespace opac {

// The networks one step works on, as the learner holds them.
template <typename T>
class SteppedNetworks {
 public:
  virtual int count() const = 0;
  virtual Mlp<T>& network(int i) const = 0;
  // Slice k's gradient of network i's parameters.
  virtual const VectorT<T>& slice_gradient(int k, int i) const = 0;
  virtual Adam<T>& optimizer(int i) const = 0;
  // Network i's name in messages ("critic 2", "actor").
  virtual std::string name(int i) const = 0;

 protected:
  ~SteppedNetworks() = default;
};

template <typename T>
class GradientSteps {
 public:
  virtual ~GradientSteps() = default;

  // Steps 1-4 above for every network of `networks`. Throws DivergenceError
  // (learner.hpp) for a non-finite gradient. Does not allocate once warm.
  virtual void step(const SteppedNetworks<T>& networks) = 0;

  // f(i) for every i in [0, count); f must be callable as f(int), and the
  // calls must be independent of each other (in order in fp32, on the team
  // in bf16).
  template <typename F>
  void for_each_network(int count, F& f) {
    run_per_network(count, &invoke<F>, &f);
  }

 protected:
  using Task = void (*)(void*, int);
  virtual void run_per_network(int count, Task task, void* context) = 0;

 private:
  template <typename F>
  static void invoke(void* context, int i) {
    (*static_cast<F*>(context))(i);
  }
};

// The fp32 steps (any scalar), for `slices` slices of a batch.
template <typename T>
std::unique_ptr<GradientSteps<T>> make_fp32_gradient_steps(int slices);
// The bf16 steps of a float learner, shared by `team` (which must outlive
// them), for `slices` slices of a batch.
std::unique_ptr<GradientSteps<float>> make_bf16_gradient_steps(ForkJoin& team, int slices);

}  // namespace opac
