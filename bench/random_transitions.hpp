// For the benchmarks: a replay buffer full of random transitions (normal
// observations and rewards, uniform actions, 1% terminal), the same for
// every benchmark that times updates.
#pragma once

#include <vector>

#include "opac/learner/replay_buffer.hpp"
#include "opac/util/random.hpp"

namespace opac_bench {

inline void fill_with_random_transitions(opac::ReplayBuffer& buffer, int obs, int act, int n, uint64_t seed = 7) {
  opac::Random rng(seed);
  std::vector<float> s(static_cast<size_t>(obs)), a(static_cast<size_t>(act)), s2(static_cast<size_t>(obs));
  for (int i = 0; i < n; ++i) {
    for (auto& x : s) x = static_cast<float>(rng.normal());
    for (auto& x : a) x = static_cast<float>(rng.uniform(-1, 1));
    for (auto& x : s2) x = static_cast<float>(rng.normal());
    buffer.add(s.data(), a.data(), static_cast<float>(rng.normal()), s2.data(), rng.uniform() < 0.01, false);
  }
}

}  // namespace opac_bench
