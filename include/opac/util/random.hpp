// Seeded pseudo-random generator (xoshiro256++ with SplitMix64 seeding) whose
// whole state, including the cached second Box-Muller normal, can be saved and
// restored exactly. All randomness of the learner and the replay buffer goes
// through this class so that runs are bit-reproducible per seed.
#pragma once

#include <array>
#include <cstdint>

namespace opac {

class Random {
 public:
  explicit Random(uint64_t seed = 0);

  void seed(uint64_t seed);
  uint64_t next_u64();
  // Uniform integer in [0, n), n > 0, without modulo bias.
  uint64_t uniform_index(uint64_t n);
  // Uniform double in [0, 1) with 53 random bits.
  double uniform();
  // Uniform double in [lo, hi).
  double uniform(double lo, double hi);
  // Standard normal by the Box-Muller transform (second value cached).
  double normal();

  // Its whole state: the xoshiro words and the cached second normal
  // (io/random_bytes.hpp writes and reads it).
  struct State {
    std::array<uint64_t, 4> words{};
    bool has_cached_normal = false;
    double cached_normal = 0.0;
  };
  State state() const { return {s_, has_cached_normal_, cached_normal_}; }
  // Throws std::runtime_error, changing nothing, for a state no generator
  // has: all-zero words (xoshiro then yields only zeros), a non-finite
  // cached normal.
  void set_state(const State& state);

  bool operator==(const Random& other) const;

 private:
  std::array<uint64_t, 4> s_{};
  bool has_cached_normal_ = false;
  double cached_normal_ = 0.0;
};

}  // namespace opac
