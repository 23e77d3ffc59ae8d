#include "cairn/eval/drift.h"

#include <cmath>
#include <functional>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace cairn::eval {
namespace {

// A camera at 1 m/s along a gentle S-curve (not a straight line, so that Umeyama's rotation is
// determined), 10 Hz for 40 s; `warp` maps each true position (and time) to the estimate's.
struct Walk {
  factors::Trajectory ref, est;
  explicit Walk(const std::function<Eigen::Vector3d(double, const Eigen::Vector3d&)>& warp) {
    for (int k = 0; k <= 400; ++k) {
      const double t = 0.1 * k;
      const Eigen::Vector3d p(t, 2.0 * std::sin(0.15 * t), 1.0 + 0.2 * std::sin(0.3 * t));
      const Eigen::Quaterniond q(
          Eigen::AngleAxisd(0.3 * std::cos(0.15 * t), Eigen::Vector3d::UnitZ()));
      ref.push_back({t, factors::SE3d(q, p)});
      est.push_back({t, factors::SE3d(q, warp(t, p))});
    }
  }
};

TEST(ComputeDrift, IsZeroForTheTruth) {
  const Walk walk([](double, const Eigen::Vector3d& p) { return p; });
  const DriftReport r = ComputeDrift(walk.ref, walk.est);
  EXPECT_EQ(r.matched_poses, 401u);
  EXPECT_GT(r.path_length, 40.0);
  EXPECT_NEAR(r.final_error, 0.0, 1e-9);
  EXPECT_NEAR(r.end_point_error, 0.0, 1e-9);
  EXPECT_NEAR(r.scale_start, 1.0, 1e-9);
  EXPECT_NEAR(r.scale_drift_percent, 0.0, 1e-7);
}

TEST(ComputeDrift, MeasuresAnOffsetGrowingFromTheStart) {
  // 1 cm/s sideways: 0.4 m at the end, nothing at the start.
  const Walk walk([](double t, const Eigen::Vector3d& p) {
    return Eigen::Vector3d(p + Eigen::Vector3d(0.0, 0.01 * t, 0.0));
  });
  const DriftReport r = ComputeDrift(walk.ref, walk.est);
  EXPECT_NEAR(r.end_point_error, 0.4, 1e-9);
  EXPECT_NEAR(r.end_point_error_percent, 100.0 * 0.4 / r.path_length, 1e-9);
  EXPECT_GT(r.final_error, 0.0);  // The whole-run alignment spreads the offset.
  EXPECT_LT(r.final_error, r.end_point_error);
  EXPECT_THAT(r.ToString(), ::testing::HasSubstr("end point 0.400 m"));
}

TEST(ComputeDrift, MeasuresScaleAndScaleDrift) {
  // Monocular-like: half size for 20 s, then 1 / 1.2 of the truth's motion.
  const Walk walk([](double t, const Eigen::Vector3d& p) {
    static const Eigen::Vector3d p20(20.0, 2.0 * std::sin(3.0), 1.0 + 0.2 * std::sin(6.0));
    return Eigen::Vector3d(t <= 20.0 ? 0.5 * p : Eigen::Vector3d(0.5 * p20 + (p - p20) / 2.4));
  });
  DriftOptions sim3;
  sim3.alignment = AlignmentType::kSim3;
  const DriftReport r = ComputeDrift(walk.ref, walk.est, sim3);
  EXPECT_NEAR(r.scale_start, 2.0, 1e-9);
  EXPECT_NEAR(r.scale_end, 2.4, 1e-9);
  EXPECT_NEAR(r.scale_drift_percent, 20.0, 1e-7);
  // With the start's scale (2) the last 20 s come out at 2 / 2.4 of their length.
  const Eigen::Vector3d p20 = walk.ref[200].world_from_body.translation();
  const Eigen::Vector3d p40 = walk.ref[400].world_from_body.translation();
  EXPECT_NEAR(r.end_point_error, (p40 - p20).norm() * (1.0 - 2.0 / 2.4), 1e-9);
}

TEST(ComputeDrift, RejectsBadInput) {
  const Walk walk([](double, const Eigen::Vector3d& p) { return p; });
  DriftOptions options;
  options.alignment = AlignmentType::kPosYaw;
  EXPECT_THAT([&] { ComputeDrift(walk.ref, walk.est, options); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  ::testing::HasSubstr("DriftOptions.alignment must be se3 or sim3")));
  options = DriftOptions();
  options.window = 0.1;  // One pose per window.
  EXPECT_THAT([&] { ComputeDrift(walk.ref, walk.est, options); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  ::testing::HasSubstr("the start window holds 2 matched poses")));
  factors::Trajectory shifted = walk.est;
  for (factors::StampedPose& p : shifted) p.timestamp += 0.05;  // Nothing within 0.01 s.
  EXPECT_THAT([&] { ComputeDrift(walk.ref, shifted); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  ::testing::HasSubstr("0 poses match by timestamp")));
}

}  // namespace
}  // namespace cairn::eval
