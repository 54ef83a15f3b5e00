#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "opac/io/random_bytes.hpp"
#include "opac/io/byte_stream.hpp"
#include "opac/util/random.hpp"

namespace opac {

TEST(Random, SameSeedSameSequenceOtherSeedOther) {
  Random a(42), b(42), c(43);
  int differ = 0;
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    differ += x != c.next_u64();
  }
  EXPECT_GT(differ, 95);
}

TEST(Random, UniformAndNormalMoments) {
  Random r(1);
  const int n = 200000;
  double su = 0, sn = 0, sn2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    const double z = r.normal();
    sn += z;
    sn2 += z * z;
  }
  EXPECT_NEAR(su / n, 0.5, 0.005);
  EXPECT_NEAR(sn / n, 0.0, 0.01);
  EXPECT_NEAR(sn2 / n, 1.0, 0.01);
}

TEST(Random, UniformIndexCoversRangeEvenly) {
  Random r(3);
  int counts[7] = {0};
  for (int i = 0; i < 70000; ++i) {
    const uint64_t k = r.uniform_index(7);
    ASSERT_LT(k, 7u);
    ++counts[k];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 400);
}

TEST(Random, SaveLoadContinuesTheSequenceIncludingCachedNormal) {
  Random r(9);
  r.normal();  // leaves the second Box-Muller value cached
  ByteWriter w;
  write_random(w, r);
  Random restored(0);
  ByteReader in(w.bytes());
  read_random(in, restored);
  EXPECT_TRUE(restored == r);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(restored.normal(), r.normal());
}

// A generator state that write_random() cannot produce is refused, changing nothing:
// the all-zero xoshiro state (it yields only zeros), a cached-normal flag
// other than 0 or 1, a non-finite cached normal.
TEST(Random, LoadRefusesImpossibleStatesAndChangesNothing) {
  struct Case {
    uint64_t word;
    uint8_t flag;
    double cached;
    const char* expected;
  };
  const Case cases[] = {
      {0, 0, 0.0, "all zero"},
      {5, 2, 0.0, "flag"},
      {5, 1, std::nan(""), "non-finite"},
      {5, 0, -INFINITY, "non-finite"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.expected);
    ByteWriter w;
    const uint64_t words[4] = {0, 0, 0, c.word};
    w.put_bytes(words, sizeof(words));
    w.put<uint8_t>(c.flag);
    w.put<double>(c.cached);
    Random r(3);
    const Random before = r;
    ByteReader in(w.bytes());
    try {
      read_random(in, r);
      ADD_FAILURE() << "accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos) << e.what();
    }
    EXPECT_TRUE(r == before);
  }
}

}  // namespace opac
