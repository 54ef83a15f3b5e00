#include <gtest/gtest.h>

#include <cmath>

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
  r.save(w);
  Random restored(0);
  ByteReader in(w.bytes());
  restored.load(in);
  EXPECT_TRUE(restored == r);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(restored.normal(), r.normal());
}

}  // namespace opac
