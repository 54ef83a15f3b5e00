// Seeded pseudo-random generator (xoshiro256++ with SplitMix64 seeding) whose
// whole state, including the cached second Box-Muller normal, can be saved and
// restored exactly. All randomness of the learner and the replay buffer goes
// through this class so that runs are bit-reproducible per seed.
#pragma once

#include <array>
#include <cstdint>

namespace opac {

class ByteWriter;
class ByteReader;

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

  void save(ByteWriter& out) const;
  void load(ByteReader& in);

  bool operator==(const Random& other) const;

 private:
  std::array<uint64_t, 4> s_{};
  bool has_cached_normal_ = false;
  double cached_normal_ = 0.0;
};

}  // namespace opac
