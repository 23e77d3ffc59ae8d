// core/descriptor_distance.h: Hamming distances (dispatched and portable agree with a bit-by-bit
// count for every length) and the L2 distance.
#include "cairn/core/descriptor_distance.h"

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace cairn::core {
namespace {

// Differing bits counted one at a time.
int BitByBit(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  int d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) d += ((a[i] >> bit) & 1) != ((b[i] >> bit) & 1);
  }
  return d;
}

TEST(HammingDistanceTest, MatchesABitByBitCountForEveryLength) {
  std::mt19937 rng(3);
  for (int n : {0, 1, 7, 8, 9, 16, 31, 32, 33, 61, 64}) {
    std::vector<std::uint8_t> a(n), b(n);
    for (int i = 0; i < n; ++i) {
      a[i] = static_cast<std::uint8_t>(rng());
      b[i] = static_cast<std::uint8_t>(rng());
    }
    const int expected = BitByBit(a, b);
    EXPECT_EQ(HammingDistance(a.data(), b.data(), n), expected) << "seed 3, n = " << n;
    EXPECT_EQ(HammingDistancePortable(a.data(), b.data(), n), expected) << "n = " << n;
  }
}

TEST(HammingDistanceTest, KnownValues) {
  const std::vector<std::uint8_t> zeros(32, 0), ones(32, 0xFF);
  EXPECT_EQ(HammingDistance(zeros.data(), ones.data(), 32), 256);
  EXPECT_EQ(HammingDistance(ones.data(), ones.data(), 32), 0);
  const std::uint8_t a[3] = {0x0F, 0x00, 0x80}, b[3] = {0x00, 0x01, 0x80};
  EXPECT_EQ(HammingDistance(a, b, 3), 5);
}

TEST(HammingDistanceTest, RowsMatchSingleDistances) {
  std::mt19937 rng(11);
  for (int bytes : {32, 61}) {
    const int rows = 9;
    const std::size_t step = bytes + 3;  // padded rows
    std::vector<std::uint8_t> a(bytes), b(rows * step);
    for (auto& x : a) x = static_cast<std::uint8_t>(rng());
    for (auto& x : b) x = static_cast<std::uint8_t>(rng());
    std::vector<int> out(rows, -1);
    HammingDistances(a.data(), b.data(), step, rows, bytes, out.data());
    for (int j = 0; j < rows; ++j) {
      EXPECT_EQ(out[j], HammingDistancePortable(a.data(), b.data() + j * step, bytes))
          << "seed 11, bytes " << bytes << ", row " << j;
    }
  }
}

TEST(L2DistanceTest, EuclideanNorm) {
  const float a[3] = {1.0f, 2.0f, 3.0f}, b[3] = {4.0f, 6.0f, 3.0f};
  EXPECT_FLOAT_EQ(L2Distance(a, b, 3), 5.0f);
  EXPECT_FLOAT_EQ(L2Distance(a, a, 3), 0.0f);
  EXPECT_FLOAT_EQ(L2Distance(a, b, 0), 0.0f);
}

}  // namespace
}  // namespace cairn::core
