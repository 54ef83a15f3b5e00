#include "opac/io/random_bytes.hpp"
#include "opac/learner/replay_buffer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "opac/io/byte_stream.hpp"
#include "opac/util/finite.hpp"

namespace opac {
namespace {

void check_finite(const float* values, int n, const char* field) {
  const size_t i = first_non_finite(values, static_cast<size_t>(n));
  if (i < static_cast<size_t>(n)) {
    throw std::invalid_argument(std::string("ReplayBuffer::add: ") + field + "[" + std::to_string(i) + "] is " +
                                (std::isnan(values[i]) ? "NaN" : "infinite") + "; transition not stored");
  }
}

// Flags are stored as bytes 0 or 1.
void check_flags(const uint8_t* terminal, const uint8_t* truncated, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    if (terminal[i] > 1 || truncated[i] > 1) {
      throw std::runtime_error("serialised replay flags of transition " + std::to_string(i) + " are not 0 or 1");
    }
  }
}

}  // namespace

ReplayBuffer::ReplayBuffer(int obs_dim, int act_dim, size_t capacity, uint64_t seed)
    : obs_dim_(obs_dim), act_dim_(act_dim), capacity_(capacity), rng_(seed) {
  if (obs_dim <= 0) throw std::invalid_argument("ReplayBuffer: obs_dim must be positive, got " + std::to_string(obs_dim));
  if (act_dim <= 0) throw std::invalid_argument("ReplayBuffer: act_dim must be positive, got " + std::to_string(act_dim));
  if (capacity == 0) throw std::invalid_argument("ReplayBuffer: capacity must be positive");
  // new T[n] without () leaves the memory untouched until written.
  obs_.reset(new float[capacity * obs_dim]);
  action_.reset(new float[capacity * act_dim]);
  reward_.reset(new float[capacity]);
  next_obs_.reset(new float[capacity * obs_dim]);
  terminal_.reset(new uint8_t[capacity]);
  truncated_.reset(new uint8_t[capacity]);
}

void ReplayBuffer::add(const float* obs, const float* action, float reward, const float* next_obs, bool terminal,
                       bool truncated) {
  check_finite(obs, obs_dim_, "observation");
  check_finite(action, act_dim_, "action");
  check_finite(&reward, 1, "reward");
  check_finite(next_obs, obs_dim_, "next_observation");
  std::memcpy(obs_.get() + next_ * obs_dim_, obs, sizeof(float) * obs_dim_);
  std::memcpy(action_.get() + next_ * act_dim_, action, sizeof(float) * act_dim_);
  reward_[next_] = reward;
  std::memcpy(next_obs_.get() + next_ * obs_dim_, next_obs, sizeof(float) * obs_dim_);
  terminal_[next_] = terminal ? 1 : 0;
  truncated_[next_] = truncated ? 1 : 0;
  if (priorities_) priorities_->set(next_, max_priority_);
  next_ = (next_ + 1) % capacity_;
  if (size_ < capacity_) ++size_;
}

void ReplayBuffer::sample(int batch_size, Batch<float>& batch) {
  if (batch_size <= 0) throw std::invalid_argument("ReplayBuffer::sample: batch_size must be positive");
  if (static_cast<size_t>(batch_size) > size_) {
    throw std::invalid_argument("ReplayBuffer::sample: batch_size " + std::to_string(batch_size) +
                                " exceeds the " + std::to_string(size_) + " stored transitions");
  }
  ensure_shape(batch.obs, obs_dim_, batch_size);
  ensure_shape(batch.action, act_dim_, batch_size);
  ensure_shape(batch.reward, 1, batch_size);
  ensure_shape(batch.next_obs, obs_dim_, batch_size);
  ensure_shape(batch.done, 1, batch_size);
  batch.slots.resize(static_cast<size_t>(batch_size));
  for (int b = 0; b < batch_size; ++b) {
    const size_t i = priorities_ ? priorities_->find(rng_.uniform() * priorities_->total()) : rng_.uniform_index(size_);
    batch.slots[static_cast<size_t>(b)] = i;
    std::memcpy(batch.obs.col(b).data(), obs(i), sizeof(float) * obs_dim_);
    std::memcpy(batch.action.col(b).data(), action(i), sizeof(float) * act_dim_);
    batch.reward(b) = reward_[i];
    std::memcpy(batch.next_obs.col(b).data(), next_obs(i), sizeof(float) * obs_dim_);
    batch.done(b) = terminal_[i] ? 1.0f : 0.0f;
  }
}

void ReplayBuffer::use_priorities(double alpha, double min_priority) {
  if (size_ > 0) throw std::logic_error("ReplayBuffer::use_priorities: the buffer already holds transitions");
  if (!(alpha > 0 && alpha <= 1)) {
    throw std::invalid_argument("ReplayBuffer::use_priorities: alpha must be in (0, 1], got " + std::to_string(alpha));
  }
  if (!(min_priority > 0) || !std::isfinite(min_priority)) {
    throw std::invalid_argument("ReplayBuffer::use_priorities: min_priority must be a finite number > 0, got " +
                                std::to_string(min_priority));
  }
  priorities_ = std::make_unique<PriorityTree>(capacity_);
  alpha_ = alpha;
  min_priority_ = min_priority;
  max_priority_ = 1;
}

void ReplayBuffer::update_priorities(const std::vector<size_t>& slots, const std::vector<float>& td) {
  if (!priorities_) throw std::logic_error("ReplayBuffer::update_priorities: the buffer samples uniformly");
  if (slots.size() != td.size()) throw std::invalid_argument("ReplayBuffer::update_priorities: slots and td differ");
  for (size_t b = 0; b < slots.size(); ++b) {
    if (slots[b] >= size_) {
      throw std::invalid_argument("ReplayBuffer::update_priorities: slot " + std::to_string(slots[b]) +
                                  " is not stored");
    }
    if (!std::isfinite(td[b])) throw std::invalid_argument("ReplayBuffer::update_priorities: a TD error is not finite");
  }
  for (size_t b = 0; b < slots.size(); ++b) {
    const double p = std::pow(std::max(static_cast<double>(std::fabs(td[b])), min_priority_), alpha_);
    priorities_->set(slots[b], p);
    max_priority_ = std::max(max_priority_, p);
  }
}

void ReplayBuffer::reset_max_priority() {
  if (priorities_ && size_ > 0) max_priority_ = priorities_->max();
}

double ReplayBuffer::priority(size_t slot) const {
  if (!priorities_ || slot >= size_) throw std::out_of_range("ReplayBuffer::priority: no such prioritized slot");
  return priorities_->priority(slot);
}

size_t ReplayBuffer::storage_index(size_t age_rank) const {
  if (age_rank >= size_) throw std::out_of_range("ReplayBuffer: transition index out of range");
  const size_t oldest = size_ < capacity_ ? 0 : next_;
  return (oldest + age_rank) % capacity_;
}

void ReplayBuffer::save(ByteWriter& out) const {
  out.put<int32_t>(obs_dim_);
  out.put<int32_t>(act_dim_);
  out.put<uint64_t>(capacity_);
  out.put<uint64_t>(size_);
  out.put<uint64_t>(next_);
  write_random(out, rng_);
  out.put_array(obs_.get(), size_ * obs_dim_);
  out.put_array(action_.get(), size_ * act_dim_);
  out.put_array(reward_.get(), size_);
  out.put_array(next_obs_.get(), size_ * obs_dim_);
  out.put_array(terminal_.get(), size_);
  out.put_array(truncated_.get(), size_);
  if (priorities_) {
    const std::vector<double> p = priorities_->all();
    out.put_array(p.data(), size_);
    out.put<double>(max_priority_);
  }
}

void ReplayBuffer::load(ByteReader& in) {
  const auto obs_dim = in.get<int32_t>();
  const auto act_dim = in.get<int32_t>();
  const auto capacity = in.get<uint64_t>();
  const auto size = in.get<uint64_t>();
  const auto next = in.get<uint64_t>();
  if (obs_dim != obs_dim_ || act_dim != act_dim_) {
    throw std::runtime_error("replay buffer holds obs_dim " + std::to_string(obs_dim) + ", act_dim " +
                             std::to_string(act_dim) + "; this one takes " + std::to_string(obs_dim_) + ", " +
                             std::to_string(act_dim_));
  }
  if (capacity != capacity_) {
    throw std::runtime_error("replay buffer capacity " + std::to_string(capacity) + " differs from " +
                             std::to_string(capacity_));
  }
  if (size > capacity || next >= capacity || (size < capacity && next != size)) {
    throw std::runtime_error("replay buffer header is inconsistent");
  }
  ReplayBuffer staged(obs_dim_, act_dim_, capacity_);
  read_random(in, staged.rng_);
  in.get_array(staged.obs_.get(), size * obs_dim_, "replay observations");
  in.get_array(staged.action_.get(), size * act_dim_, "replay actions");
  in.get_array(staged.reward_.get(), size, "replay rewards");
  in.get_array(staged.next_obs_.get(), size * obs_dim_, "replay next observations");
  in.get_array(staged.terminal_.get(), size, "replay terminal flags");
  in.get_array(staged.truncated_.get(), size, "replay truncation flags");
  require_finite(staged.obs_.get(), size * obs_dim_, "serialised replay observations");
  require_finite(staged.action_.get(), size * act_dim_, "serialised replay actions");
  require_finite(staged.reward_.get(), size, "serialised replay rewards");
  require_finite(staged.next_obs_.get(), size * obs_dim_, "serialised replay next observations");
  check_flags(staged.terminal_.get(), staged.truncated_.get(), size);
  if (priorities_) {
    std::vector<double> p(capacity_, 0.0);
    in.get_array(p.data(), size, "replay priorities");
    const double max_priority = in.get<double>();
    staged.use_priorities(alpha_, min_priority_);
    try {
      staged.priorities_->set_all(p);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("serialised replay priorities: ") + e.what());
    }
    if (!(max_priority > 0) || !std::isfinite(max_priority)) {
      throw std::runtime_error("serialised replay buffer's highest priority is not a finite number > 0");
    }
    for (size_t i = 0; i < size; ++i) {
      if (!(p[i] > 0)) throw std::runtime_error("serialised replay priority " + std::to_string(i) + " is not > 0");
    }
    staged.max_priority_ = max_priority;
  }
  staged.size_ = size;
  staged.next_ = next;
  *this = std::move(staged);
}

}  // namespace opac
