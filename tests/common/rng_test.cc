// Seeded random numbers: stream derivation, reproducibility, distribution sanity.
#include "uavpursuit/common/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <set>

#include "uavpursuit/common/hash.h"

namespace uavpursuit {
namespace {

TEST(RngTest, DeriveSeedDistinctPerStreamAndRoot) {
  std::set<uint64_t> seen;
  for (uint64_t root : {0ULL, 1ULL, 42ULL})
    for (uint64_t stream = 0; stream < 1000; ++stream) seen.insert(DeriveSeed(root, stream));
  EXPECT_EQ(seen.size(), 3000u);
  EXPECT_EQ(DeriveSeed(7, 3), DeriveSeed(7, 3));
  EXPECT_NE(DeriveSeed(7, 3), DeriveSeed(3, 7)) << "root and stream must not be interchangeable";
  EXPECT_NE(DeriveSeed(0, 0), 0u);
}

TEST(RngTest, SameSeedSameSequenceOtherSeedDifferent) {
  Rng a(123), b(123), c(124);
  int differ = 0;
  for (int k = 0; k < 1000; ++k) {
    const uint64_t x = a.NextU64();
    ASSERT_EQ(x, b.NextU64());
    differ += x != c.NextU64();
  }
  EXPECT_EQ(differ, 1000);
  // Reseeding restarts the sequence; the raw state round-trips.
  a.Seed(123);
  Rng d(123);
  EXPECT_EQ(a.NextU64(), d.NextU64());
  Rng e(0);
  e.set_state(a.state());
  for (int k = 0; k < 10; ++k) EXPECT_EQ(e.NextU64(), a.NextU64());
}

TEST(RngTest, GoldenValues) {
  // Bit-for-bit portable engine (xoshiro256** seeded by SplitMix64): these values never change; every
  // scenario draw and golden trajectory hash depends on them.
  EXPECT_EQ(Mix64(0), 0xE220A8397B1DCDAFULL);  // SplitMix64's first output for state 0
  Rng r(42);
  Fnv1a64 h;
  for (int k = 0; k < 100; ++k) h.AddValue(r.NextU64());
  char buf[32];
  std::snprintf(buf, sizeof(buf), "0x%016llX", static_cast<unsigned long long>(h.digest()));
  EXPECT_EQ(h.digest(), 0x82D65D7F65849865ULL) << "hash of the first 100 outputs for seed 42 is now " << buf;
}

TEST(RngTest, UniformInUnitIntervalWithMeanHalf) {
  Rng r(2024);
  const int n = 100000;
  double sum = 0, sum2 = 0;
  double lo = 1, hi = 0;
  int buckets[10] = {0};
  for (int k = 0; k < n; ++k) {
    const double u = r.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
    ++buckets[static_cast<int>(u * 10)];
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.5, 0.005);        // sd of the mean: 0.289 / sqrt(1e5) = 0.0009
  EXPECT_NEAR(var, 1.0 / 12, 0.002);
  EXPECT_LT(lo, 1e-3);
  EXPECT_GT(hi, 1 - 1e-3);
  for (int b : buckets) EXPECT_NEAR(b, n / 10, 600);  // sd ~95
}

TEST(RngTest, UniformRangeBelowAndNormal) {
  Rng r(9);
  for (int k = 0; k < 10000; ++k) {
    const double u = r.Uniform(-3, 5);
    ASSERT_GE(u, -3);
    ASSERT_LT(u, 5);
    ASSERT_LT(r.Below(7), 7u);
  }
  EXPECT_EQ(r.Below(0), 0u);
  double sum = 0, sum2 = 0;
  const int n = 100000;
  for (int k = 0; k < n; ++k) {
    const double z = r.Normal();
    ASSERT_TRUE(std::isfinite(z));
    sum += z;
    sum2 += z * z;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.02);
  EXPECT_NEAR(sum2 / n, 1.0, 0.03);
}

TEST(HashTest, Fnv1aKnownValuesAndSensitivity) {
  Fnv1a64 empty;
  EXPECT_EQ(empty.digest(), 0xCBF29CE484222325ULL);  // FNV-1a offset basis
  Fnv1a64 a;
  a.Add("a", 1);
  EXPECT_EQ(a.digest(), 0xAF63DC4C8601EC8CULL);  // published FNV-1a 64 of "a"
  Fnv1a64 x, y;
  x.AddValue(1.0);
  y.AddValue(std::nextafter(1.0, 2.0));
  EXPECT_NE(x.digest(), y.digest());
}

}  // namespace
}  // namespace uavpursuit
