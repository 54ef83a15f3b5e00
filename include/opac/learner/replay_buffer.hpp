// Fixed-capacity ring buffer of transitions (s, a, r, s', terminal,
// truncated), sampled uniformly with its own seeded generator, or in
// proportion to priorities (LAP, use_priorities: Fujimoto et al. 2020, as
// TD7 runs it): a transition's priority is max(|TD error|, min_priority)^alpha
// of its last sampling, and a new one enters at the highest priority so far.
//
// `terminal` marks a true end of the task (the target does not bootstrap);
// `truncated` marks an episode cut by the time limit (the target bootstraps
// from s' as usual). Only `terminal` enters the learner's batch as done.
//
// Storage is float32, allocated once and touched only as it fills:
// 1e6 Walker2d transitions (17 + 6 + 1 + 17 floats + 2 bytes) take 166 MB.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "opac/learner/priority_tree.hpp"
#include "opac/nn/tensor.hpp"
#include "opac/util/random.hpp"

namespace opac {

class ByteWriter;
class ByteReader;

template <typename T>
struct Batch {
  MatrixT<T> obs;       // obs_dim x batch
  MatrixT<T> action;    // act_dim x batch
  RowVectorT<T> reward; // 1 x batch
  MatrixT<T> next_obs;  // obs_dim x batch
  RowVectorT<T> done;   // 1 x batch, 1 only for a true terminal state
  std::vector<size_t> slots;  // each transition's storage index (for update_priorities)
  Eigen::Index size() const { return obs.cols(); }
};

class ReplayBuffer {
 public:
  static constexpr size_t kDefaultCapacity = 1000000;

  ReplayBuffer(int obs_dim, int act_dim, size_t capacity = kDefaultCapacity, uint64_t seed = 0);

  // Copies one transition in, overwriting the oldest once full. Throws, and
  // stores nothing, if any value is NaN or infinite (naming the field).
  void add(const float* obs, const float* action, float reward, const float* next_obs, bool terminal,
           bool truncated);

  // Fills `batch` with `batch_size` transitions drawn with replacement,
  // uniformly or in proportion to their priorities. Throws if batch_size is
  // not positive or exceeds size().
  void sample(int batch_size, Batch<float>& batch);

  // Sampling by priority from now on (before the first add; throws
  // std::logic_error after, std::invalid_argument for alpha outside (0, 1]
  // or min_priority not > 0).
  void use_priorities(double alpha, double min_priority);
  bool prioritized() const { return priorities_ != nullptr; }
  // The sampled transitions' new priorities from their TD errors:
  // max(|td[b]|, min_priority)^alpha for slots[b]; the highest priority so
  // far rises with them. Throws std::invalid_argument, changing nothing, for
  // a slot not stored or a TD error that is not finite.
  void update_priorities(const std::vector<size_t>& slots, const std::vector<float>& td);
  // The highest priority so far, which new transitions enter at, back to the
  // highest one stored (TD7 does this at each target refresh).
  void reset_max_priority();
  double max_priority() const { return max_priority_; }
  double priority(size_t slot) const;

  size_t size() const { return size_; }
  size_t capacity() const { return capacity_; }
  int obs_dim() const { return obs_dim_; }
  int act_dim() const { return act_dim_; }
  bool terminal(size_t i) const { return terminal_[i] != 0; }
  bool truncated(size_t i) const { return truncated_[i] != 0; }
  const float* obs(size_t i) const { return obs_.get() + i * obs_dim_; }
  const float* action(size_t i) const { return action_.get() + i * act_dim_; }
  float reward(size_t i) const { return reward_[i]; }
  const float* next_obs(size_t i) const { return next_obs_.get() + i * obs_dim_; }
  // Index in storage of the oldest-but-i-th transition (0 = oldest).
  size_t storage_index(size_t age_rank) const;

  // Contents (in storage order), write position and generator state; a
  // prioritized buffer then its priorities and the highest so far (so that
  // a uniform buffer's bytes are as they always were).
  void save(ByteWriter& out) const;
  // Replaces the contents; throws, changing nothing, on a size mismatch or
  // truncated data.
  void load(ByteReader& in);

 private:
  int obs_dim_;
  int act_dim_;
  size_t capacity_;
  size_t size_ = 0;
  size_t next_ = 0;
  Random rng_;
  std::unique_ptr<float[]> obs_;
  std::unique_ptr<float[]> action_;
  std::unique_ptr<float[]> reward_;
  std::unique_ptr<float[]> next_obs_;
  std::unique_ptr<uint8_t[]> terminal_;
  std::unique_ptr<uint8_t[]> truncated_;
  std::unique_ptr<PriorityTree> priorities_;  // null: uniform sampling
  double alpha_ = 0, min_priority_ = 0, max_priority_ = 1;
};

}  // namespace opac
