// A fuzz test of the checkpoint parser behind the checksum: payloads of a
// real run (networks, optimiser moments, log-alpha, counters, evaluations,
// a replay buffer) are mutated, sealed again with the right size and CRC (so
// the container accepts them), written and loaded into a trainer. Every one
// must be refused cleanly (std::runtime_error, a message of printable text,
// the trainer's state unchanged) or loaded whole (the trainer's state is
// what the payload says). Mutations: bit flips, byte overwrites, NaN and
// infinity patterns, truncations, insertions, deletions, edits of length
// fields, splices from another checkpoint, copies within one.
//
// OPAC_FUZZ_MUTATIONS sets the count (1000 by default; ./opac test
// --sanitize runs 10000 under AddressSanitizer and UBSan).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <typeinfo>
#include <vector>

#include "opac/io/byte_stream.hpp"
#include "opac/io/checkpoint_file.hpp"
#include "opac/training/run_state.hpp"
#include "opac/training/trainer.hpp"
#include "opac/util/random.hpp"
#include "core_test_support.hpp"
#include "trainer_rig.hpp"

namespace opac {
namespace {

using opac_test::TempDir;

int mutation_count() {
  const char* text = std::getenv("OPAC_FUZZ_MUTATIONS");
  if (text == nullptr || *text == '\0') return 1000;
  const long n = std::strtol(text, nullptr, 10);
  return n > 0 ? static_cast<int>(n) : 1000;
}

TrainerConfig fuzz_config(uint64_t seed) {
  TrainerConfig c = opac_test::small_config(seed);
  c.total_steps = 10000;
  c.random_steps = 60;
  c.eval_interval = 50;
  c.eval_episodes = 2;
  c.value_episodes = 0;
  c.replay_capacity = 120;
  return c;
}

std::vector<uint8_t> replay_bytes(const RunState& s) {
  ByteWriter out;
  if (s.replay_buffer) s.replay_buffer->save(out);
  return out.take();
}

// The state fields that load_checkpoint takes over (not the learner YAML,
// which is for people; the wall time within a minute).
void expect_same_state(const RunState& a, const RunState& b, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(a.task, b.task);
  EXPECT_EQ(a.preset, b.preset);
  EXPECT_TRUE(a.learner == b.learner) << "learner state differs";
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.episodes, b.episodes);
  EXPECT_EQ(a.updates, b.updates);
  EXPECT_EQ(a.last_episode_return, b.last_episode_return);
  EXPECT_EQ(a.last_episode_length, b.last_episode_length);
  EXPECT_NEAR(a.wall_s, b.wall_s, 60.0);
  EXPECT_TRUE(a.rng == b.rng);
  ASSERT_EQ(a.evaluations.size(), b.evaluations.size());
  for (size_t i = 0; i < a.evaluations.size(); ++i) {
    const EvaluationResult &x = a.evaluations[i], &y = b.evaluations[i];
    EXPECT_TRUE(x.step == y.step && x.returns == y.returns && x.lengths == y.lengths && x.mean == y.mean &&
                x.std == y.std && x.min == y.min && x.max == y.max && x.wall_s == y.wall_s)
        << "evaluation " << i << " differs";
  }
  EXPECT_EQ(a.replay_buffer != nullptr, b.replay_buffer != nullptr);
  EXPECT_TRUE(replay_bytes(a) == replay_bytes(b)) << "replay buffer differs";
}

bool printable_text(const std::string& s) {
  for (const char c : s) {
    if (c != '\n' && (c < 0x20 || c > 0x7e)) return false;
  }
  return true;
}

// Offsets of 8-byte values that may be counts or lengths (1 .. size).
std::vector<size_t> length_fields(const std::vector<uint8_t>& p) {
  std::vector<size_t> found;
  for (size_t i = 0; i + 8 <= p.size(); ++i) {
    uint64_t v;
    std::memcpy(&v, p.data() + i, 8);
    if (v >= 1 && v <= p.size()) found.push_back(i);
  }
  return found;
}

struct Mutator {
  Random rng;
  const std::vector<uint8_t>& good;
  const std::vector<uint8_t>& other;  // another checkpoint, for splices
  std::vector<size_t> lengths;

  size_t pick(size_t n) { return static_cast<size_t>(rng.uniform_index(n)); }

  // A mutated copy of `good` and the name of the mutation.
  std::vector<uint8_t> mutate(std::string& kind) {
    std::vector<uint8_t> p = good;
    switch (pick(9)) {
      case 0:
        kind = "bit flip";
        p[pick(p.size())] ^= static_cast<uint8_t>(1u << pick(8));
        break;
      case 1: {
        kind = "byte overwrite";
        const uint8_t values[] = {0x00, 0xff, 0x7f, 0x80, 0x01, static_cast<uint8_t>(rng.next_u64())};
        const size_t n = 1 + pick(8), at = pick(p.size());
        for (size_t i = at; i < std::min(p.size(), at + n); ++i) p[i] = values[pick(6)];
        break;
      }
      case 2: {
        kind = "NaN or infinity";
        const float f[] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                           -std::numeric_limits<float>::infinity()};
        const double d[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()};
        if (rng.uniform() < 0.5) {
          std::memcpy(p.data() + pick(p.size() - 4), &f[pick(3)], 4);
        } else {
          std::memcpy(p.data() + pick(p.size() - 8), &d[pick(2)], 8);
        }
        break;
      }
      case 3:
        kind = "truncation";
        p.resize(pick(p.size()));
        break;
      case 4: {
        kind = "insertion";
        std::vector<uint8_t> bytes(1 + pick(16));
        for (auto& b : bytes) b = static_cast<uint8_t>(rng.next_u64());
        p.insert(p.begin() + static_cast<std::ptrdiff_t>(pick(p.size() + 1)), bytes.begin(), bytes.end());
        break;
      }
      case 5: {
        kind = "deletion";
        const size_t at = pick(p.size()), n = std::min(p.size() - at, 1 + pick(16));
        p.erase(p.begin() + static_cast<std::ptrdiff_t>(at), p.begin() + static_cast<std::ptrdiff_t>(at + n));
        break;
      }
      case 6: {
        kind = "length field edit";
        const size_t at = lengths[pick(lengths.size())];
        uint64_t v;
        std::memcpy(&v, p.data() + at, 8);
        const uint64_t edits[] = {v + 1, v - 1, 2 * v, 0, v + (1ull << 32), 1ull << 63, ~0ull, p.size(), v / 2};
        v = edits[pick(9)];
        std::memcpy(p.data() + at, &v, 8);
        break;
      }
      case 7: {
        kind = "splice from another checkpoint";
        const size_t from = pick(other.size()), n = 1 + pick(std::min<size_t>(256, other.size() - from));
        const size_t at = pick(p.size()), replaced = std::min(p.size() - at, 1 + pick(256));
        p.erase(p.begin() + static_cast<std::ptrdiff_t>(at), p.begin() + static_cast<std::ptrdiff_t>(at + replaced));
        p.insert(p.begin() + static_cast<std::ptrdiff_t>(at), other.begin() + static_cast<std::ptrdiff_t>(from),
                 other.begin() + static_cast<std::ptrdiff_t>(from + n));
        break;
      }
      default: {
        kind = "copy within";
        const size_t from = pick(p.size()), n = 1 + pick(std::min<size_t>(64, p.size() - from));
        const size_t at = pick(p.size() - n + 1);
        std::vector<uint8_t> piece(p.begin() + static_cast<std::ptrdiff_t>(from),
                                   p.begin() + static_cast<std::ptrdiff_t>(from + n));
        std::copy(piece.begin(), piece.end(), p.begin() + static_cast<std::ptrdiff_t>(at));
        break;
      }
    }
    return p;
  }
};

TEST(CheckpointFuzz, MutatedPayloadsAreRefusedCleanlyOrLoadedWhole) {
  TempDir dir;
  const LearnerConfig learner = opac_test::small_learner();
  // The payload to mutate: 150 steps, three evaluations, a full buffer.
  opac_test::Rig source(fuzz_config(41), learner);
  ASSERT_EQ(source->train(150), 150);
  const std::vector<uint8_t> good = encode_run_state(source->run_state(true));
  // Another, for splices: other seed and step, no buffer.
  opac_test::Rig other_source(fuzz_config(42), learner);
  ASSERT_EQ(other_source->train(70), 70);
  const std::vector<uint8_t> other = encode_run_state(other_source->run_state(false));

  // The trainer that loads them, in a state of its own.
  opac_test::Rig target(fuzz_config(43), learner);
  ASSERT_EQ(target->train(90), 90);
  const std::string own = dir.file("own.bin");
  target->save_checkpoint(own, true);
  RunState before = target->run_state(true);
  const std::vector<uint8_t> before_replay = replay_bytes(before);

  Mutator mutator{Random(2024), good, other, length_fields(good)};
  ASSERT_GT(mutator.lengths.size(), 10u);
  const std::string path = dir.file("mutated.bin");
  const int mutations = mutation_count();
  int accepted = 0, refused = 0;
  for (int k = 0; k < mutations; ++k) {
    std::string kind;
    const std::vector<uint8_t> payload = mutator.mutate(kind);
    opac_test::write_bytes(path, seal_checkpoint(payload));
    const std::string what = "mutation " + std::to_string(k) + " (" + kind + ")";
    try {
      target->load_checkpoint(path);
    } catch (const std::exception& e) {
      ++refused;
      ASSERT_NE(dynamic_cast<const std::runtime_error*>(&e), nullptr) << what << ": " << typeid(e).name();
      ASSERT_GT(std::strlen(e.what()), std::string("cannot load checkpoint '" + path + "': ").size()) << what;
      ASSERT_TRUE(printable_text(e.what())) << what << ": raw bytes in the message";
      const RunState now = target->run_state(true);
      ASSERT_TRUE(replay_bytes(now) == before_replay) << what;
      expect_same_state(now, before, what);
      if (HasFatalFailure() || HasNonfatalFailure()) return;
      continue;
    }
    // Accepted: the state is what the payload says; then back to our own.
    ++accepted;
    const RunState said = decode_run_state(payload, learner.obs_dim, learner.act_dim, fuzz_config(43).replay_capacity);
    expect_same_state(target->run_state(said.replay_buffer != nullptr), said, what);
    if (HasNonfatalFailure()) return;
    target->load_checkpoint(own);
    before = target->run_state(true);
  }
  EXPECT_EQ(accepted + refused, mutations);
  EXPECT_GT(refused, mutations / 4);
  RecordProperty("mutations", mutations);
  RecordProperty("refused", refused);
  RecordProperty("accepted", accepted);
  std::printf("checkpoint fuzz: %d mutations, %d refused cleanly, %d loaded whole\n", mutations, refused, accepted);
}

}  // namespace
}  // namespace opac
