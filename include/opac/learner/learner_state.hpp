// The learner's state: its byte form (BasicLearner::save_state and
// load_state, in src/learner/learner_state.cpp) and LearnerState, the state as it
// stands read and checked but not yet applied (BasicLearner::read_state,
// adopt_state).
//
// Format 3, little-endian; strings and arrays are a uint64 count and the
// elements; "scalar" is the learner's float or double:
//   "OPACLRN3", uint32 sizeof(scalar), uint8 the precision it was trained in
//   (0 fp32, 1 bf16), string preset, int32 obs_dim, int32 act_dim, int32
//   array hidden, int32 num_critics, uint8 actor kind, uint8 actor target
//   (0 or 1), uint8 representation (0 none, 1 sale) and under sale int32
//   sale_zs_dim and int32 sale_hidden, every network (Mlp::save) in
//   networks()' order (critics, target critics, actor, actor target; under
//   SALE their parts and the three encoders'), the Adam (Adam::save) of every
//   network that has one in the same order (the critics', the actor's),
//   scalar log_alpha, log_alpha's Adam, int64 updates,
//   scalar last actor loss, scalar last mean log-probability, the generator
//   (io/random_bytes.hpp); under target_clip (TD7) then four doubles: the
//   clip's lo and hi and the lowest and highest target seen (+inf and -inf
//   before the first).
// Format 2 ("OPACLRN2") is format 3 without the representation (none), and
// format 1 ("OPACLRN1") is format 2 without the precision byte. The builds
// before commit 0b159ef wrote it, those of 30 of the 58 runs under
// results/runs, whose checkpoints scripts/run_experiments.py resumes; it
// loads as fp32 (test_learner: LearnerStateFormat1, on a state the format-1
// writer wrote).
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "opac/nn/adam.hpp"
#include "opac/nn/precision.hpp"
#include "opac/nn/tensor.hpp"
#include "opac/util/random.hpp"

namespace opac {

// TD7's clip of the target (LearnerConfig::target_clip): the bootstrapped
// value in [lo, hi], the range of every target y seen until the last
// refresh; [0, 0] before the first, as TD7 starts.
struct TargetClipRange {
  double lo = 0, hi = 0;
  double seen_lo = std::numeric_limits<double>::infinity();  // every y so far
  double seen_hi = -std::numeric_limits<double>::infinity();
};

template <typename T>
struct LearnerState {
  // One network's part.
  struct Network {
    VectorT<T> parameters;
    std::optional<Adam<T>> optimizer;  // a trained network's (a critic's, the actor's); none for a target network
  };
  Precision precision = Precision::kFp32;  // the precision it was trained in
  std::vector<Network> networks;           // every network's, in networks()' order
  std::optional<Adam<T>> alpha_optimizer;  // log_alpha's (read_state sets it)
  T log_alpha = 0;
  int64_t updates = 0;
  T last_actor_loss = 0;
  T last_mean_log_prob = 0;
  Random rng;
  TargetClipRange clip;  // under target_clip
};

}  // namespace opac
