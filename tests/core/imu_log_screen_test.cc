// core::ImuLogScreen: the verdicts on IMU log rows, the warnings and counts, gap reports.
#include "cairn/core/imu_log_screen.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace cairn::core {
namespace {

using ::testing::ElementsAre;
using Verdict = ImuLogScreen::Verdict;

constexpr std::array<double, 6> kRow = {0.01, -0.02, 0.03, 9.7, 0.1, -0.2};
constexpr std::int64_t kPeriod = 5'000'000;  // 200 Hz

TEST(ImuLogScreen, KeepsACleanLogWithoutWarnings) {
  ImuLogScreen screen("imu.csv");
  for (int i = 0; i < 20; ++i) EXPECT_EQ(screen.Screen(i + 2, i * kPeriod, kRow), Verdict::kKeep);
  screen.Finish();
  EXPECT_TRUE(screen.warnings().empty());
  EXPECT_EQ(screen.counts().kept, 20u);
  EXPECT_EQ(screen.counts().dropped(), 0u);
  EXPECT_EQ(screen.counts().gaps, 0u);
}

TEST(ImuLogScreen, DropsNonFiniteDuplicateAndBackwardRows) {
  ImuLogScreen screen("imu.csv");
  std::array<double, 6> nan_row = kRow;
  nan_row[3] = std::numeric_limits<double>::quiet_NaN();
  std::array<double, 6> inf_row = kRow;
  inf_row[0] = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(screen.Screen(2, 0, kRow), Verdict::kKeep);
  EXPECT_EQ(screen.Screen(3, kPeriod, nan_row), Verdict::kNonFinite);
  EXPECT_EQ(screen.Screen(4, kPeriod, kRow), Verdict::kKeep);  // The NaN row is not "last kept".
  EXPECT_EQ(screen.Screen(5, kPeriod, kRow), Verdict::kDuplicate);
  EXPECT_EQ(screen.Screen(6, 2 * kPeriod, inf_row), Verdict::kNonFinite);
  EXPECT_EQ(screen.Screen(7, 3 * kPeriod, kRow), Verdict::kKeep);
  EXPECT_EQ(screen.Screen(8, kPeriod / 2, kRow), Verdict::kOutOfOrder);
  // After going back, rows are dropped until the log passes the last kept time again.
  EXPECT_EQ(screen.Screen(9, 2 * kPeriod, kRow), Verdict::kOutOfOrder);
  EXPECT_EQ(screen.Screen(10, 4 * kPeriod, kRow), Verdict::kKeep);
  screen.Finish();
  EXPECT_THAT(screen.warnings(),
              ElementsAre("imu.csv:3: non-finite value nan in column 5 (a_x): sample dropped",
                          "imu.csv:5: duplicate timestamp 5000000 ns (same as line 4): sample "
                          "dropped",
                          "imu.csv:6: non-finite value -inf in column 2 (w_x): sample dropped",
                          "imu.csv:8: timestamp 2500000 ns goes back (after 15000000 ns at line "
                          "7): sample dropped",
                          "imu.csv:9: timestamp 10000000 ns goes back (after 15000000 ns at line "
                          "7): sample dropped"));
  const ImuLogCounts& c = screen.counts();
  EXPECT_EQ(c.kept, 4u);
  EXPECT_EQ(c.non_finite, 2u);
  EXPECT_EQ(c.duplicate, 1u);
  EXPECT_EQ(c.out_of_order, 2u);
  EXPECT_EQ(c.dropped(), 5u);
  EXPECT_EQ(c.gaps, 0u);
}

TEST(ImuLogScreen, ReportsGapsLongerThanTenPeriodsAndKeepsTheSamples) {
  ImuLogScreen screen("imu.csv");
  std::int64_t t = 0;
  std::size_t line = 1;
  for (int i = 0; i < 30; ++i, t += kPeriod) screen.Screen(++line, t, kRow);
  t += 10 * kPeriod;  // 11 periods after the last sample: a gap.
  for (int i = 0; i < 30; ++i, t += kPeriod) screen.Screen(++line, t, kRow);
  t += 9 * kPeriod;  // 10 periods: not longer than 10, no gap.
  for (int i = 0; i < 30; ++i, t += kPeriod) screen.Screen(++line, t, kRow);
  screen.Finish();
  EXPECT_EQ(screen.counts().kept, 90u);
  EXPECT_EQ(screen.counts().gaps, 1u);
  EXPECT_THAT(screen.warnings(),
              ElementsAre("imu.csv:32: gap of 0.055 s before this sample (11 sample periods of "
                          "0.005 s; line 31 is the sample before)"));
}

TEST(ImuLogScreen, NoGapsWithTooFewSamples) {
  ImuLogScreen screen("imu.csv");
  screen.Screen(1, 0, kRow);
  screen.Screen(2, 1'000'000'000, kRow);
  screen.Finish();
  EXPECT_TRUE(screen.warnings().empty());
  EXPECT_EQ(screen.counts().gaps, 0u);
}

TEST(ImuLogScreen, ListsTheFirstRowsOfAKindAndSumsUpTheRest) {
  ImuLogScreen screen("imu.csv");
  screen.Screen(1, 0, kRow);
  std::array<double, 6> nan_row = kRow;
  nan_row[5] = std::nan("");
  const std::size_t bad = ImuLogScreen::kMaxListedPerKind + 25;
  for (std::size_t i = 0; i < bad; ++i) screen.Screen(2 + i, kPeriod, nan_row);
  screen.Finish();
  EXPECT_EQ(screen.counts().non_finite, bad);
  ASSERT_EQ(screen.warnings().size(), ImuLogScreen::kMaxListedPerKind + 1);
  EXPECT_EQ(screen.warnings().front(),
            "imu.csv:2: non-finite value nan in column 7 (a_z): sample dropped");
  EXPECT_EQ(screen.warnings().back(), "imu.csv: 25 more rows with non-finite values dropped");
}

}  // namespace
}  // namespace cairn::core
