#include "common/random.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "common/checksum.h"

namespace cimarl {
namespace {

TEST(Rng, SameSeedSameStreamDifferentSeedDifferent) {
  Rng a = Rng::derive(7, 3), b = Rng::derive(7, 3), c = Rng::derive(7, 4), d = Rng::derive(8, 3);
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    EXPECT_NE(x, c.next_u64());
    EXPECT_NE(x, d.next_u64());
  }
}

TEST(Rng, UniformAndNormalMoments) {
  Rng r(1);
  double s = 0, s2 = 0, n = 0, n2 = 0;
  const int kN = 200000;
  for (int i = 0; i < kN; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    s += u;
    s2 += u * u;
    const double z = r.normal();
    n += z;
    n2 += z * z;
  }
  EXPECT_NEAR(s / kN, 0.5, 0.005);
  EXPECT_NEAR(s2 / kN - 0.25, 1.0 / 12.0, 0.003);
  EXPECT_NEAR(n / kN, 0.0, 0.01);
  EXPECT_NEAR(n2 / kN, 1.0, 0.02);
}

TEST(Rng, BelowStaysInRangeAndCoversIt) {
  Rng r(2);
  int counts[7] = {0};
  for (int i = 0; i < 70000; ++i) {
    const uint64_t k = r.below(7);
    ASSERT_LT(k, 7u);
    ++counts[k];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);
}

TEST(Rng, StateRoundTrip) {
  Rng r(5);
  r.next_u64();
  uint64_t st[4];
  r.get_state(st);
  Rng q(0);
  q.set_state(st);
  EXPECT_EQ(r.next_u64(), q.next_u64());
}

TEST(Checksum, Crc32cKnownValue) {
  // The standard check value of CRC-32C.
  EXPECT_EQ(crc32c("123456789", 9), 0xE3069283u);
  // Incremental equals one-shot.
  EXPECT_EQ(crc32c("6789", 4, crc32c("12345", 5)), 0xE3069283u);
  // Long inputs (the word-at-a-time path where the CPU has one) agree with the bytewise
  // definition, whatever the split and alignment.
  std::vector<unsigned char> bytes(1000);
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<unsigned char>(i * 131 + 7);
  uint32_t bytewise = 0;
  for (unsigned char b : bytes) bytewise = crc32c(&b, 1, bytewise);
  EXPECT_EQ(crc32c(bytes.data(), bytes.size()), bytewise);
  EXPECT_EQ(crc32c(bytes.data() + 3, 997, crc32c(bytes.data(), 3)), bytewise);
}

}  // namespace
}  // namespace cimarl
