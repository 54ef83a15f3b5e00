// ReplayBuffer: ring storage, terminal vs truncated, uniform seeded sampling,
// input checks, (de)serialisation and its real memory footprint.
#include <gtest/gtest.h>

#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "opac/io/byte_stream.hpp"
#include "opac/learner/replay_buffer.hpp"

namespace opac {
namespace {

constexpr int kObs = 3;
constexpr int kAct = 2;

// A transition whose every value is derived from `id`, so that its origin can
// be read back from any field.
struct Transition {
  std::vector<float> obs, action, next_obs;
  float reward;
};

Transition make_transition(int id, int obs_dim = kObs, int act_dim = kAct) {
  Transition t;
  for (int j = 0; j < obs_dim; ++j) t.obs.push_back(static_cast<float>(id) + 0.125f * j);
  for (int j = 0; j < act_dim; ++j) t.action.push_back(-static_cast<float>(id) - 0.25f * j);
  for (int j = 0; j < obs_dim; ++j) t.next_obs.push_back(static_cast<float>(id) + 0.5f + 0.125f * j);
  t.reward = static_cast<float>(id);
  return t;
}

void add_id(ReplayBuffer& buf, int id, bool terminal = false, bool truncated = false) {
  const Transition t = make_transition(id, buf.obs_dim(), buf.act_dim());
  buf.add(t.obs.data(), t.action.data(), t.reward, t.next_obs.data(), terminal, truncated);
}

// Checks that storage slot i holds transition `id` in every field.
void expect_slot_holds(const ReplayBuffer& buf, size_t i, int id) {
  const Transition t = make_transition(id, buf.obs_dim(), buf.act_dim());
  for (int j = 0; j < buf.obs_dim(); ++j) {
    EXPECT_EQ(buf.obs(i)[j], t.obs[j]) << "slot " << i << " obs " << j;
    EXPECT_EQ(buf.next_obs(i)[j], t.next_obs[j]) << "slot " << i << " next_obs " << j;
  }
  for (int j = 0; j < buf.act_dim(); ++j) EXPECT_EQ(buf.action(i)[j], t.action[j]) << "slot " << i << " act " << j;
  EXPECT_EQ(buf.reward(i), t.reward) << "slot " << i;
}

// Checks that column b of the batch is a whole transition (not a mix).
int expect_consistent_column(const Batch<float>& batch, Eigen::Index b) {
  const int id = static_cast<int>(batch.reward(b));
  const Transition t = make_transition(id, static_cast<int>(batch.obs.rows()), static_cast<int>(batch.action.rows()));
  for (Eigen::Index j = 0; j < batch.obs.rows(); ++j) {
    EXPECT_EQ(batch.obs(j, b), t.obs[j]);
    EXPECT_EQ(batch.next_obs(j, b), t.next_obs[j]);
  }
  for (Eigen::Index j = 0; j < batch.action.rows(); ++j) EXPECT_EQ(batch.action(j, b), t.action[j]);
  return id;
}

std::vector<uint8_t> saved(const ReplayBuffer& buf) {
  ByteWriter w;
  buf.save(w);
  return w.take();
}

bool same_batch(const Batch<float>& a, const Batch<float>& b) {
  return a.obs == b.obs && a.action == b.action && a.reward == b.reward && a.next_obs == b.next_obs &&
         a.done == b.done;
}

// ---------------------------------------------------------------------------

TEST(ReplayBuffer, ConstructorRefusesZeroOrNegativeSizes) {
  EXPECT_THROW(ReplayBuffer(0, kAct, 10), std::invalid_argument);
  EXPECT_THROW(ReplayBuffer(kObs, 0, 10), std::invalid_argument);
  EXPECT_THROW(ReplayBuffer(kObs, kAct, 0), std::invalid_argument);
  EXPECT_THROW(ReplayBuffer(-1, kAct, 10), std::invalid_argument);
  EXPECT_THROW(ReplayBuffer(kObs, -2, 10), std::invalid_argument);
  EXPECT_NO_THROW(ReplayBuffer(1, 1, 1));
}

TEST(ReplayBuffer, StartsEmptyWithItsShape) {
  ReplayBuffer buf(kObs, kAct, 7, 3);
  EXPECT_EQ(buf.size(), 0u);
  EXPECT_EQ(buf.capacity(), 7u);
  EXPECT_EQ(buf.obs_dim(), kObs);
  EXPECT_EQ(buf.act_dim(), kAct);
  EXPECT_THROW(buf.storage_index(0), std::out_of_range);
  ReplayBuffer def(kObs, kAct);
  EXPECT_EQ(def.capacity(), ReplayBuffer::kDefaultCapacity);
  EXPECT_EQ(ReplayBuffer::kDefaultCapacity, 1000000u);
}

TEST(ReplayBuffer, AddStoresEveryFieldAndGrowsUntilFull) {
  ReplayBuffer buf(kObs, kAct, 5);
  for (int id = 0; id < 5; ++id) {
    add_id(buf, id);
    EXPECT_EQ(buf.size(), static_cast<size_t>(id + 1));
    EXPECT_EQ(buf.storage_index(static_cast<size_t>(id)), static_cast<size_t>(id));
  }
  for (int id = 0; id < 5; ++id) expect_slot_holds(buf, static_cast<size_t>(id), id);
}

TEST(ReplayBuffer, WrapsAroundOverwritingTheOldest) {
  ReplayBuffer buf(kObs, kAct, 5);
  for (int id = 0; id < 7; ++id) add_id(buf, id);
  EXPECT_EQ(buf.size(), 5u);
  EXPECT_EQ(buf.capacity(), 5u);
  // Ids 0 and 1 were overwritten by 5 and 6 in slots 0 and 1.
  expect_slot_holds(buf, 0, 5);
  expect_slot_holds(buf, 1, 6);
  expect_slot_holds(buf, 2, 2);
  expect_slot_holds(buf, 3, 3);
  expect_slot_holds(buf, 4, 4);
  // Oldest first: 2, 3, 4, 5, 6.
  const size_t expected_index[5] = {2, 3, 4, 0, 1};
  for (size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(buf.storage_index(k), expected_index[k]) << k;
    EXPECT_EQ(buf.reward(buf.storage_index(k)), static_cast<float>(2 + k)) << k;
  }
  EXPECT_THROW(buf.storage_index(5), std::out_of_range);
  // Sampling only ever returns the five survivors.
  Batch<float> batch;
  std::set<int> seen;
  for (int k = 0; k < 40; ++k) {
    buf.sample(5, batch);
    for (Eigen::Index b = 0; b < batch.size(); ++b) {
      const int id = expect_consistent_column(batch, b);
      EXPECT_GE(id, 2);
      EXPECT_LE(id, 6);
      seen.insert(id);
    }
  }
  EXPECT_EQ(seen.size(), 5u);
  // Many more wraps keep the last five.
  for (int id = 7; id < 103; ++id) add_id(buf, id);
  EXPECT_EQ(buf.size(), 5u);
  for (size_t k = 0; k < 5; ++k) EXPECT_EQ(buf.reward(buf.storage_index(k)), static_cast<float>(98 + k));
}

TEST(ReplayBuffer, TerminalAndTruncatedAreKeptApart) {
  ReplayBuffer buf(kObs, kAct, 8);
  add_id(buf, 0, /*terminal=*/false, /*truncated=*/false);
  add_id(buf, 1, /*terminal=*/true, /*truncated=*/false);
  add_id(buf, 2, /*terminal=*/false, /*truncated=*/true);
  add_id(buf, 3, /*terminal=*/true, /*truncated=*/true);
  EXPECT_FALSE(buf.terminal(0));
  EXPECT_FALSE(buf.truncated(0));
  EXPECT_TRUE(buf.terminal(1));
  EXPECT_FALSE(buf.truncated(1));
  EXPECT_FALSE(buf.terminal(2));
  EXPECT_TRUE(buf.truncated(2));
  EXPECT_TRUE(buf.terminal(3));
  EXPECT_TRUE(buf.truncated(3));

  Batch<float> batch;
  std::set<int> seen;
  for (int k = 0; k < 100; ++k) {
    buf.sample(4, batch);
    for (Eigen::Index b = 0; b < batch.size(); ++b) {
      const int id = expect_consistent_column(batch, b);
      seen.insert(id);
      const float expected_done = (id == 1 || id == 3) ? 1.0f : 0.0f;
      EXPECT_EQ(batch.done(b), expected_done) << "transition " << id;
    }
  }
  EXPECT_EQ(seen.size(), 4u);
}

TEST(ReplayBuffer, TruncatedOnlyTransitionIsNotDone) {
  ReplayBuffer buf(kObs, kAct, 4);
  add_id(buf, 5, /*terminal=*/false, /*truncated=*/true);
  EXPECT_TRUE(buf.truncated(0));
  EXPECT_FALSE(buf.terminal(0));
  Batch<float> batch;
  buf.sample(1, batch);
  ASSERT_EQ(batch.done.cols(), 1);
  EXPECT_EQ(batch.reward(0), 5.0f);
  EXPECT_EQ(batch.done(0), 0.0f);
}

TEST(ReplayBuffer, TerminalTransitionIsDone) {
  ReplayBuffer buf(kObs, kAct, 4);
  add_id(buf, 5, /*terminal=*/true, /*truncated=*/false);
  EXPECT_TRUE(buf.terminal(0));
  EXPECT_FALSE(buf.truncated(0));
  Batch<float> batch;
  buf.sample(1, batch);
  ASSERT_EQ(batch.done.cols(), 1);
  EXPECT_EQ(batch.reward(0), 5.0f);
  EXPECT_EQ(batch.done(0), 1.0f);
}

TEST(ReplayBuffer, BatchShapes) {
  ReplayBuffer buf(kObs, kAct, 10);
  for (int id = 0; id < 10; ++id) add_id(buf, id);
  Batch<float> batch;
  buf.sample(6, batch);
  EXPECT_EQ(batch.size(), 6);
  EXPECT_EQ(batch.obs.rows(), kObs);
  EXPECT_EQ(batch.obs.cols(), 6);
  EXPECT_EQ(batch.action.rows(), kAct);
  EXPECT_EQ(batch.action.cols(), 6);
  EXPECT_EQ(batch.reward.cols(), 6);
  EXPECT_EQ(batch.next_obs.rows(), kObs);
  EXPECT_EQ(batch.next_obs.cols(), 6);
  EXPECT_EQ(batch.done.cols(), 6);
  // A batch of another size is reshaped.
  buf.sample(10, batch);
  EXPECT_EQ(batch.size(), 10);
  EXPECT_EQ(batch.reward.cols(), 10);
  buf.sample(1, batch);
  EXPECT_EQ(batch.size(), 1);
  EXPECT_EQ(batch.next_obs.cols(), 1);
}

TEST(ReplayBuffer, SamplingIsUniform) {
  constexpr int kSlots = 10;
  ReplayBuffer buf(kObs, kAct, 16, 12345);
  for (int id = 0; id < kSlots; ++id) add_id(buf, id);
  std::vector<int> counts(kSlots, 0);
  Batch<float> batch;
  constexpr int kBatches = 200000, kBatchSize = kSlots;
  for (int k = 0; k < kBatches; ++k) {
    buf.sample(kBatchSize, batch);
    for (Eigen::Index b = 0; b < batch.size(); ++b) {
      const int id = static_cast<int>(batch.reward(b));
      ASSERT_GE(id, 0);
      ASSERT_LT(id, kSlots);
      ++counts[id];
    }
  }
  const double n = double(kBatches) * kBatchSize;
  const double expected = n / kSlots;
  double chi2 = 0;
  for (int c : counts) chi2 += (c - expected) * (c - expected) / expected;
  // 2e6 draws, 9 degrees of freedom: P(chi2 > 33.7) = 1e-4 for a uniform
  // sampler. One slot short by 2% of its share (4,000 of 200,000 draws)
  // scores about 4000^2 / 2e5 * 10/9 = 89.
  EXPECT_LT(chi2, 33.7) << "counts: " << ::testing::PrintToString(counts);
  for (int c : counts) EXPECT_NEAR(c, expected, 0.01 * expected);
}

TEST(ReplayBuffer, SamplingIsUniformAfterWraparound) {
  constexpr int kCap = 6;
  ReplayBuffer buf(kObs, kAct, kCap, 777);
  for (int id = 0; id < 20; ++id) add_id(buf, id);  // survivors: 14..19
  std::vector<int> counts(kCap, 0);
  Batch<float> batch;
  for (int k = 0; k < 100000; ++k) {
    buf.sample(kCap, batch);
    for (Eigen::Index b = 0; b < batch.size(); ++b) {
      const int id = static_cast<int>(batch.reward(b));
      ASSERT_GE(id, 14);
      ASSERT_LE(id, 19);
      ++counts[id - 14];
    }
  }
  const double expected = 100000.0;
  double chi2 = 0;
  for (int c : counts) chi2 += (c - expected) * (c - expected) / expected;
  EXPECT_LT(chi2, 25.7) << ::testing::PrintToString(counts);  // 5 dof, p = 1e-4
}

TEST(ReplayBuffer, SameSeedSameBatchesOtherSeedOther) {
  ReplayBuffer a(kObs, kAct, 100, 42), b(kObs, kAct, 100, 42), c(kObs, kAct, 100, 43);
  for (int id = 0; id < 100; ++id) {
    add_id(a, id, id % 7 == 0);
    add_id(b, id, id % 7 == 0);
    add_id(c, id, id % 7 == 0);
  }
  Batch<float> ba, bb, bc;
  int differing = 0;
  for (int k = 0; k < 20; ++k) {
    a.sample(32, ba);
    b.sample(32, bb);
    c.sample(32, bc);
    EXPECT_TRUE(same_batch(ba, bb)) << "batch " << k;
    differing += !same_batch(ba, bc);
  }
  EXPECT_EQ(differing, 20);
}

TEST(ReplayBuffer, SampleRefusesBadBatchSizes) {
  ReplayBuffer buf(kObs, kAct, 10);
  Batch<float> batch;
  EXPECT_THROW(buf.sample(1, batch), std::invalid_argument);  // empty
  for (int id = 0; id < 4; ++id) add_id(buf, id);
  try {
    buf.sample(5, batch);
    FAIL() << "batch of 5 from 4 transitions was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("exceeds"), std::string::npos) << e.what();
  }
  EXPECT_THROW(buf.sample(0, batch), std::invalid_argument);
  EXPECT_THROW(buf.sample(-1, batch), std::invalid_argument);
  EXPECT_THROW(buf.sample(std::numeric_limits<int>::min(), batch), std::invalid_argument);
  EXPECT_NO_THROW(buf.sample(4, batch));
  EXPECT_EQ(batch.size(), 4);
}

// For each field, NaN and +-Inf in any element are refused with a message
// naming the field, and the buffer (contents, write position, size) is left
// exactly as it was, also when full (the oldest must not be overwritten).
TEST(ReplayBuffer, NonFiniteValuesAreRefusedNamingTheFieldAndStoreNothing) {
  const float bad_values[] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                              -std::numeric_limits<float>::infinity()};
  for (int fill : {2, 4}) {  // partly filled and full (capacity 4)
    ReplayBuffer buf(kObs, kAct, 4, 9);
    for (int id = 0; id < fill; ++id) add_id(buf, id);
    const std::vector<uint8_t> before = saved(buf);
    const size_t size_before = buf.size();
    for (const std::string field : {"observation", "action", "reward", "next_observation"}) {
      const int n = field == "action" ? kAct : field == "reward" ? 1 : kObs;
      for (int j = 0; j < n; ++j) {
        for (float bad : bad_values) {
          Transition t = make_transition(50);
          if (field == "observation") t.obs[j] = bad;
          if (field == "action") t.action[j] = bad;
          if (field == "reward") t.reward = bad;
          if (field == "next_observation") t.next_obs[j] = bad;
          SCOPED_TRACE(field + "[" + std::to_string(j) + "] = " + std::to_string(bad) + ", fill " +
                       std::to_string(fill));
          try {
            buf.add(t.obs.data(), t.action.data(), t.reward, t.next_obs.data(), false, false);
            ADD_FAILURE() << "non-finite value accepted";
          } catch (const std::invalid_argument& e) {
            const std::string what = e.what();
            EXPECT_NE(what.find(field), std::string::npos) << what;
            if (field == "observation") {
              EXPECT_EQ(what.find("next_observation"), std::string::npos) << what;
            }
          }
          EXPECT_EQ(buf.size(), size_before);
          EXPECT_EQ(saved(buf), before) << "buffer changed";
        }
      }
    }
    // A good transition still goes in afterwards, at the expected place.
    add_id(buf, 99);
    EXPECT_EQ(buf.size(), std::min<size_t>(size_before + 1, 4));
    expect_slot_holds(buf, fill % 4, 99);
  }
}

TEST(ReplayBuffer, SaveLoadRoundTripRestoresContentsAndGenerator) {
  for (int count : {0, 5, 13}) {  // empty, partly filled, wrapped (capacity 9)
    SCOPED_TRACE("count " + std::to_string(count));
    ReplayBuffer a(kObs, kAct, 9, 2024);
    for (int id = 0; id < count; ++id) add_id(a, id, id % 3 == 0, id % 4 == 0);
    Batch<float> ba, bb;
    if (count > 0) {
      for (int k = 0; k < 3; ++k) a.sample(4, ba);  // move the generator on
    }
    const std::vector<uint8_t> bytes = saved(a);

    ReplayBuffer b(kObs, kAct, 9, 1);  // another seed, other contents
    add_id(b, 1000);
    add_id(b, 1001, true);
    ByteReader in(bytes);
    b.load(in);
    EXPECT_EQ(in.remaining(), 0u);
    ASSERT_EQ(b.size(), a.size());
    EXPECT_EQ(b.capacity(), a.capacity());
    for (size_t k = 0; k < a.size(); ++k) {
      ASSERT_EQ(b.storage_index(k), a.storage_index(k));
      const size_t i = a.storage_index(k);
      expect_slot_holds(b, i, static_cast<int>(a.reward(i)));
      EXPECT_EQ(b.terminal(i), a.terminal(i));
      EXPECT_EQ(b.truncated(i), a.truncated(i));
    }
    EXPECT_EQ(saved(b), bytes);
    if (count > 0) {
      for (int k = 0; k < 10; ++k) {
        a.sample(4, ba);
        b.sample(4, bb);
        EXPECT_TRUE(same_batch(ba, bb)) << "batch " << k;
      }
    }
    // The write position came along too: the next add lands in the same slot.
    add_id(a, 500);
    add_id(b, 500);
    EXPECT_EQ(saved(a), saved(b));
  }
}

TEST(ReplayBuffer, LoadRefusesAnotherShapeAndChangesNothing) {
  ReplayBuffer other_obs(kObs + 1, kAct, 9, 5);
  ReplayBuffer other_act(kObs, kAct + 1, 9, 5);
  ReplayBuffer other_cap(kObs, kAct, 10, 5);
  for (int id = 0; id < 6; ++id) {
    add_id(other_obs, id);
    add_id(other_act, id);
    add_id(other_cap, id);
  }
  ReplayBuffer b(kObs, kAct, 9, 7);
  for (int id = 0; id < 4; ++id) add_id(b, 100 + id);
  const std::vector<uint8_t> before = saved(b);
  for (ReplayBuffer* src : {&other_obs, &other_act, &other_cap}) {
    const std::vector<uint8_t> bytes = saved(*src);
    ByteReader in(bytes);
    EXPECT_ANY_THROW(b.load(in));
    EXPECT_EQ(b.size(), 4u);
    EXPECT_EQ(saved(b), before);
  }
  // The buffer still samples as before the failed loads would have it.
  ReplayBuffer twin(kObs, kAct, 9, 7);
  for (int id = 0; id < 4; ++id) add_id(twin, 100 + id);
  Batch<float> x, y;
  b.sample(4, x);
  twin.sample(4, y);
  EXPECT_TRUE(same_batch(x, y));
}

TEST(ReplayBuffer, LoadRefusesTruncatedDataAndChangesNothing) {
  ReplayBuffer a(kObs, kAct, 9, 3);
  for (int id = 0; id < 12; ++id) add_id(a, id, id % 2 == 0);
  const std::vector<uint8_t> bytes = saved(a);
  ReplayBuffer b(kObs, kAct, 9, 8);
  for (int id = 0; id < 3; ++id) add_id(b, 200 + id);
  const std::vector<uint8_t> before = saved(b);
  for (size_t keep : {size_t(0), size_t(3), size_t(20), size_t(40), bytes.size() / 2, bytes.size() - 1}) {
    SCOPED_TRACE("keep " + std::to_string(keep) + " of " + std::to_string(bytes.size()));
    const std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(keep));
    ByteReader in(cut);
    EXPECT_ANY_THROW(b.load(in));
    EXPECT_EQ(b.size(), 3u);
    EXPECT_EQ(saved(b), before);
  }
}

// The bytes of `bytes` with the one occurrence of float `from` replaced by
// `to` (the test fails if `from` does not occur exactly once).
std::vector<uint8_t> with_float_replaced(std::vector<uint8_t> bytes, float from, float to) {
  uint8_t pattern[sizeof(float)], replacement[sizeof(float)];
  std::memcpy(pattern, &from, sizeof(float));
  std::memcpy(replacement, &to, sizeof(float));
  std::vector<size_t> found;
  for (size_t i = 0; i + sizeof(float) <= bytes.size(); ++i) {
    if (std::memcmp(bytes.data() + i, pattern, sizeof(float)) == 0) found.push_back(i);
  }
  EXPECT_EQ(found.size(), 1u) << "float " << from << " occurs " << found.size() << " times";
  if (!found.empty()) std::memcpy(bytes.data() + found[0], replacement, sizeof(float));
  return bytes;
}

// Contents that add() would have refused (NaN, infinities) or could not
// have written (flags other than 0 and 1) are refused on
// load, naming the field, and nothing changes.
TEST(ReplayBuffer, LoadRefusesNonFiniteValuesAndBadFlagsAndChangesNothing) {
  ReplayBuffer a(kObs, kAct, 9, 3);
  for (int id = 0; id < 6; ++id) add_id(a, id);
  const std::vector<uint8_t> good = saved(a);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  // The values of transition 3 (make_transition) that occur once in the bytes.
  std::vector<std::pair<std::vector<uint8_t>, std::string>> cases = {
      {with_float_replaced(good, 3.25f, nan), "replay observations holds NaN"},
      {with_float_replaced(good, -3.25f, inf), "replay actions holds +inf"},
      {with_float_replaced(good, 3.75f, -inf), "replay next observations holds -inf"},
  };
  // The flags are the last two arrays: size terminal bytes, a count, size truncated bytes.
  const size_t last_truncated = good.size() - 1, last_terminal = good.size() - 1 - 6 - 8;
  for (const size_t at : {last_truncated, last_terminal}) {
    std::vector<uint8_t> flag = good;
    flag.at(at) = 2;
    cases.emplace_back(flag, "not 0 or 1");
  }

  ReplayBuffer b(kObs, kAct, 9, 8);
  for (int id = 0; id < 3; ++id) add_id(b, 200 + id);
  const std::vector<uint8_t> before = saved(b);
  for (const auto& [bytes, expected] : cases) {
    SCOPED_TRACE(expected);
    ByteReader in(bytes);
    try {
      b.load(in);
      ADD_FAILURE() << "accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
    EXPECT_EQ(saved(b), before);
  }
  // A reward: the rewards above (the ids) also begin observations, so one
  // transition with a reward of its own.
  ReplayBuffer one(kObs, kAct, 9, 3);
  const Transition t = make_transition(1);
  one.add(t.obs.data(), t.action.data(), 77.5f, t.next_obs.data(), false, false);
  const std::vector<uint8_t> bad_reward = with_float_replaced(saved(one), 77.5f, nan);
  ByteReader in(bad_reward);
  EXPECT_THROW(b.load(in), std::runtime_error);
  EXPECT_EQ(saved(b), before);
}

// Real memory, not sizeof arithmetic: a full Walker2d-sized buffer must take
// about 41 floats + 2 bytes per transition (166 MB), measured as resident set
// growth. Run in a child process so that memory freed by other tests (and
// kept by the allocator) cannot mask or inflate the growth.
long resident_bytes() {
  FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return -1;
  long size_pages = 0, resident_pages = 0;
  const int got = std::fscanf(f, "%ld %ld", &size_pages, &resident_pages);
  std::fclose(f);
  if (got != 2) return -1;
  return resident_pages * sysconf(_SC_PAGESIZE);
}

// ---------------------------------------------------------------------------
// LAP: sampling in proportion to priorities

TEST(ReplayBuffer, PrioritizedSamplingFollowsThePrioritiesTheTdErrorsSet) {
  ReplayBuffer buf(kObs, kAct, 16, 9);
  buf.use_priorities(0.4, 1.0);
  for (int id = 0; id < 10; ++id) add_id(buf, id);
  // Every new transition enters at the highest priority so far: 1.
  for (size_t i = 0; i < 10; ++i) EXPECT_EQ(buf.priority(i), 1.0);
  // TD errors of 0.5 (below min_priority: 1), 2, 10 and 32 for slots 0..3.
  buf.update_priorities({0, 1, 2, 3}, {0.5f, -2.0f, 10.0f, 32.0f});
  EXPECT_EQ(buf.priority(0), 1.0);
  EXPECT_DOUBLE_EQ(buf.priority(1), std::pow(2.0, 0.4));
  EXPECT_DOUBLE_EQ(buf.priority(3), std::pow(32.0, 0.4));
  EXPECT_DOUBLE_EQ(buf.max_priority(), std::pow(32.0, 0.4));
  add_id(buf, 10);
  EXPECT_DOUBLE_EQ(buf.priority(10), std::pow(32.0, 0.4));  // at the highest so far
  // Frequencies over 200,000 draws against priority / total: chi-square over
  // 11 slots (10 degrees of freedom; 29.6 is its 0.999 quantile).
  std::vector<double> p;
  double total = 0;
  for (size_t i = 0; i < 11; ++i) total += p.emplace_back(buf.priority(i));
  std::vector<int> counts(11, 0);
  Batch<float> batch;
  const int rounds = 20000, per = 10;
  for (int r = 0; r < rounds; ++r) {
    buf.sample(per, batch);
    for (Eigen::Index b = 0; b < batch.size(); ++b) {
      const size_t slot = batch.slots[static_cast<size_t>(b)];
      ASSERT_LT(slot, 11u);
      EXPECT_EQ(expect_consistent_column(batch, b), static_cast<int>(buf.reward(slot)));
      ++counts[slot];
    }
  }
  double chi2 = 0;
  for (size_t i = 0; i < 11; ++i) {
    const double expected = rounds * per * p[i] / total;
    chi2 += (counts[i] - expected) * (counts[i] - expected) / expected;
  }
  EXPECT_LT(chi2, 29.6);
  // Back to the highest priority stored.
  buf.update_priorities({3, 10}, {0.0f, 0.0f});
  EXPECT_DOUBLE_EQ(buf.max_priority(), std::pow(32.0, 0.4));
  buf.reset_max_priority();
  EXPECT_DOUBLE_EQ(buf.max_priority(), std::pow(10.0, 0.4));
}

TEST(ReplayBuffer, PrioritiesAreRefusedWhenTheyCannotApply) {
  ReplayBuffer buf(kObs, kAct, 8, 1);
  EXPECT_THROW(buf.use_priorities(0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(buf.use_priorities(1.5, 1.0), std::invalid_argument);
  EXPECT_THROW(buf.use_priorities(0.4, 0.0), std::invalid_argument);
  EXPECT_FALSE(buf.prioritized());
  add_id(buf, 0);
  EXPECT_THROW(buf.update_priorities({0}, {1.0f}), std::logic_error);  // a uniform buffer
  EXPECT_THROW(buf.use_priorities(0.4, 1.0), std::logic_error);       // after an add
  ReplayBuffer lap(kObs, kAct, 8, 1);
  lap.use_priorities(0.4, 1.0);
  add_id(lap, 0);
  add_id(lap, 1);
  const std::vector<uint8_t> before = saved(lap);
  EXPECT_THROW(lap.update_priorities({0, 5}, {1.0f, 1.0f}), std::invalid_argument);  // slot 5 not stored
  EXPECT_THROW(lap.update_priorities({0, 1}, {1.0f, std::nanf("")}), std::invalid_argument);
  EXPECT_THROW(lap.update_priorities({0}, {1.0f, 2.0f}), std::invalid_argument);
  EXPECT_EQ(saved(lap), before);
}

TEST(ReplayBuffer, APrioritizedBufferSavesAndLoadsItsPriorities) {
  for (int count : {0, 6, 13}) {  // empty, partly filled, wrapped (capacity 9)
    SCOPED_TRACE("count " + std::to_string(count));
    ReplayBuffer a(kObs, kAct, 9, 77);
    a.use_priorities(0.4, 1.0);
    Batch<float> ba, bb;
    for (int id = 0; id < count; ++id) {
      add_id(a, id);
      if (a.size() >= 3) {
        a.sample(3, ba);
        a.update_priorities(ba.slots, {1.5f * id, 4.0f, 0.25f});
      }
    }
    const std::vector<uint8_t> bytes = saved(a);
    ReplayBuffer b(kObs, kAct, 9, 5);
    b.use_priorities(0.4, 1.0);
    ByteReader in(bytes);
    b.load(in);
    EXPECT_EQ(in.remaining(), 0u);
    EXPECT_EQ(saved(b), bytes);
    EXPECT_EQ(b.max_priority(), a.max_priority());
    for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(b.priority(i), a.priority(i));
    if (count > 0) {
      for (int k = 0; k < 10; ++k) {
        a.sample(4, ba);
        b.sample(4, bb);
        EXPECT_TRUE(same_batch(ba, bb)) << "batch " << k;
        EXPECT_EQ(ba.slots, bb.slots);
      }
    }
    // A uniform buffer reads no priorities: the bytes are another buffer's.
    if (count > 0) {
      ReplayBuffer uniform(kObs, kAct, 9, 5);
      ByteReader again(bytes);
      uniform.load(again);
      EXPECT_GT(again.remaining(), 0u);
    }
  }
}

TEST(ReplayBuffer, FullMillionTransitionBufferResidentMemory) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    close(fds[0]);
    double result[3] = {-1, -1, 0};  // growth MB, reward check, size
    const long before = resident_bytes();
    {
      constexpr int kO = 17, kA = 6;
      constexpr size_t kN = 1000000;
      ReplayBuffer buf(kO, kA, kN, 1);
      float obs[kO], act[kA], next[kO];
      for (size_t i = 0; i < kN; ++i) {
        for (int j = 0; j < kO; ++j) {
          obs[j] = static_cast<float>(i % 1000) * 0.001f + j;
          next[j] = obs[j] + 0.5f;
        }
        for (int j = 0; j < kA; ++j) act[j] = static_cast<float>(j) * 0.1f - 0.3f;
        buf.add(obs, act, static_cast<float>(i), next, i % 1000 == 999, false);
      }
      const long after = resident_bytes();
      result[0] = (before < 0 || after < 0) ? -1e9 : double(after - before) / (1024.0 * 1024.0);
      // The last transition (index kN-1) is where it should be.
      result[1] = buf.reward(buf.storage_index(kN - 1));
      result[2] = static_cast<double>(buf.size());
    }
    const ssize_t w = write(fds[1], result, sizeof(result));
    close(fds[1]);
    _exit(w == static_cast<ssize_t>(sizeof(result)) ? 0 : 1);
  }
  close(fds[1]);
  double result[3] = {0, 0, 0};
  size_t got = 0;
  while (got < sizeof(result)) {
    const ssize_t r = read(fds[0], reinterpret_cast<char*>(result) + got, sizeof(result) - got);
    if (r <= 0) break;
    got += static_cast<size_t>(r);
  }
  close(fds[0]);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child failed, status " << status;
  ASSERT_EQ(got, sizeof(result));
  EXPECT_EQ(result[2], 1e6);
  EXPECT_EQ(result[1], 999999.0);
  std::printf("resident set growth of a full 1e6 x (17, 6) buffer: %.1f MB\n", result[0]);
  EXPECT_LT(result[0], 200.0);
  EXPECT_GT(result[0], 100.0);
}

}  // namespace
}  // namespace opac

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
