#include "cairn/eval/revisits.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace cairn::eval {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A camera walking a circle of `radius` metres counter-clockwise at `speed` m/s from (radius, 0),
// looking along the walk, sampled at `rate` Hz for `duration` seconds; `reverse_after` > 0 turns
// the camera round (yaw + pi) from that time on.
factors::Trajectory CircleWalk(double radius, double speed, double rate, double duration,
                               double reverse_after = -1.0) {
  factors::Trajectory poses;
  for (int k = 0; k <= static_cast<int>(std::round(duration * rate)); ++k) {
    const double t = k / rate;
    const double angle = speed * t / radius;
    double yaw = angle + 0.5 * kPi;
    if (reverse_after > 0.0 && t >= reverse_after) yaw += kPi;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    poses.push_back({t, factors::SE3d(q, Eigen::Vector3d(radius * std::cos(angle),
                                                         radius * std::sin(angle), 1.5))});
  }
  return poses;
}

TEST(FindRevisits, FindsTheSecondLapOfACircle) {
  // Period T = 2 pi 5 / 1 = 31.416 s; 1.5 laps. The camera is within 1 m of its start pose from
  // the arc 2 r asin(0.5 / r) = 1.0017 m before the end of the first lap (heading off by 11.5 deg).
  const double period = 2.0 * kPi * 5.0;
  const factors::Trajectory poses = CircleWalk(5.0, 1.0, 20.0, 1.5 * period);
  const std::vector<Revisit> revisits = FindRevisits(poses);
  ASSERT_EQ(revisits.size(), 1u) << RevisitsToCsv(revisits);
  const Revisit& r = revisits[0];
  const double first = period - 2.0 * 5.0 * std::asin(0.1);
  EXPECT_NEAR(r.start, first, 0.05 + 1e-9);  // One frame.
  EXPECT_GE(r.start, first - 1e-9);
  EXPECT_DOUBLE_EQ(r.end, poses.back().timestamp);
  EXPECT_DOUBLE_EQ(r.earlier_start, 0.0);
  EXPECT_NEAR(r.earlier_end, 0.5 * period, 0.05);
  EXPECT_NEAR(r.min_distance, 0.0, 0.03);  // Within half a frame's step (0.05 m) of the lap.
  EXPECT_NEAR(r.max_angle_deg, 2.0 * std::asin(0.1) * 180.0 / kPi, 0.6);
  EXPECT_EQ(r.num_poses, static_cast<int>(std::round((r.end - r.start) * 20.0)) + 1);
  EXPECT_THAT(RevisitsToCsv(revisits),
              ::testing::StartsWith("#start [s],end [s],earlier start [s],earlier end [s],min "
                                    "distance [m],max angle [deg],poses\n30.450000000,"));
}

TEST(FindRevisits, NeedsTheSameHeading) {
  // Walking the second lap facing backwards: the same places, 180 degrees off.
  const double period = 2.0 * kPi * 5.0;
  EXPECT_TRUE(FindRevisits(CircleWalk(5.0, 1.0, 20.0, 1.5 * period, period - 2.0)).empty());
  RevisitOptions any_heading;
  any_heading.max_angle_deg = 180.0;
  EXPECT_EQ(
      FindRevisits(CircleWalk(5.0, 1.0, 20.0, 1.5 * period, period - 2.0), any_heading).size(), 1u);
}

TEST(FindRevisits, DropsShortRevisitsAndTheRecentPast) {
  const double period = 2.0 * kPi * 5.0;
  // The revisit starts at T - 1.0017 s: stopping at T - 0.2 s leaves a 0.8 s run.
  const factors::Trajectory short_revisit = CircleWalk(5.0, 1.0, 20.0, period - 0.2);
  EXPECT_TRUE(FindRevisits(short_revisit).empty());
  RevisitOptions short_runs;
  short_runs.min_duration = 0.5;
  EXPECT_EQ(FindRevisits(short_revisit, short_runs).size(), 1u);
  // Standing still for 30 s: every pose is at the same place, but never after 5 m of walking.
  const factors::Trajectory still = CircleWalk(5.0, 0.0, 20.0, 30.0);
  EXPECT_TRUE(FindRevisits(still).empty());
  RevisitOptions no_path_gap;
  no_path_gap.min_path_gap = 0.0;
  const std::vector<Revisit> r = FindRevisits(still, no_path_gap);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_DOUBLE_EQ(r[0].start, 10.0);  // min_time_gap
}

TEST(FindRevisits, RejectsBadInput) {
  factors::Trajectory poses = CircleWalk(5.0, 1.0, 20.0, 1.0);
  poses[7].timestamp = poses[6].timestamp;
  EXPECT_THAT([&] { FindRevisits(poses); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  ::testing::HasSubstr("pose 7 (t = 0.3 s) is not later")));
  RevisitOptions bad;
  bad.max_angle_deg = 0.0;
  EXPECT_THAT([&] { bad.Check(); }, ::testing::ThrowsMessage<std::invalid_argument>(
                                        ::testing::HasSubstr("RevisitOptions.max_angle_deg")));
  bad = RevisitOptions();
  bad.max_distance = -1.0;
  EXPECT_THROW(bad.Check(), std::invalid_argument);
  EXPECT_TRUE(FindRevisits({}).empty());
}

}  // namespace
}  // namespace cairn::eval
