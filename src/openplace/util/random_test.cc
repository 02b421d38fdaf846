#include "openplace/util/random.h"

#include <gtest/gtest.h>

#include <cmath>

namespace openplace {
namespace {

TEST(Rng, SameSeedSameStreamDifferentSeedDifferentStream) {
  Rng a(42), b(42), c(43);
  bool any_diff = false;
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = a.Next();
    EXPECT_EQ(x, b.Next());
    any_diff |= x != c.Next();
  }
  EXPECT_TRUE(any_diff);
}

TEST(Rng, MomentsOfUniformAndNormalMatchTheirDistributions) {
  Rng rng(7);
  const int n = 200000;
  double su = 0, su2 = 0, sn = 0, sn2 = 0;
  int hist[10] = {};
  for (int i = 0; i < n; ++i) {
    const double u = rng.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    su2 += u * u;
    const double z = rng.Normal();
    sn += z;
    sn2 += z * z;
    ++hist[rng.Index(10)];
  }
  EXPECT_NEAR(su / n, 0.5, 0.005);
  EXPECT_NEAR(su2 / n - 0.25, 1.0 / 12.0, 0.002);
  EXPECT_NEAR(sn / n, 0.0, 0.01);
  EXPECT_NEAR(sn2 / n, 1.0, 0.01);
  for (int h : hist) EXPECT_NEAR(h, n / 10, n / 100);
}

TEST(Rng, DerivedSeedsDiffer) {
  EXPECT_NE(DeriveSeed(1, 0), DeriveSeed(1, 1));
  EXPECT_NE(DeriveSeed(1, 0), DeriveSeed(2, 0));
  EXPECT_EQ(DeriveSeed(5, 3), DeriveSeed(5, 3));
}

TEST(StableHash, IsFnv1aWithItsPublishedTestVectors) {
  EXPECT_EQ(StableHash(""), 0xCBF29CE484222325ull);
  EXPECT_EQ(StableHash("a"), 0xAF63DC4C8601EC8Cull);
  EXPECT_EQ(StableHash("foobar"), 0x85944171F73967E8ull);
}

}  // namespace
}  // namespace openplace
