#include "cairn/sim/se3_spline.h"

#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/io/trajectory_io.h"
#include "common/jacobian_check.h"
#include "common/test_data.h"

namespace cairn::sim {
namespace {

using factors::SE3d;
using factors::SO3d;

// A random spline: control rotations and positions as random walks (steps of ~0.3 rad, ~0.2 m).
SE3Spline RandomSpline(std::mt19937& rng, int num_control_points, double start_time,
                       double knot_spacing) {
  std::vector<SO3d> rotations{test::RandomRotation(rng)};
  std::vector<Eigen::Vector3d> positions{test::RandomVector3(rng, 1.0)};
  for (int k = 1; k < num_control_points; ++k) {
    rotations.push_back(rotations.back() * SO3d::Exp(test::RandomVector3(rng, 0.3)));
    positions.emplace_back(positions.back() + test::RandomVector3(rng, 0.2));
  }
  return SE3Spline(start_time, knot_spacing, rotations, positions);
}

double RotationDistance(const SO3d& a, const SO3d& b) { return (a.Inverse() * b).Log().norm(); }

TEST(SE3Spline, HandComputedValues) {
  // Positions on a line p_k = (k, 2k, 0) and rotations about z by 0.1 k: a B-spline reproduces
  // linear functions, so p(t) = p at "control index" 1 + s, velocity = (1, 2, 0) / dt, no
  // acceleration; the rotation angle is 0.1 (1 + s), the rate 0.1 / dt about z.
  const double dt = 0.5;
  std::vector<SO3d> rotations;
  std::vector<Eigen::Vector3d> positions;
  for (int k = 0; k < 6; ++k) {
    rotations.push_back(SO3d::Exp(Eigen::Vector3d(0, 0, 0.1 * k)));
    positions.emplace_back(k, 2.0 * k, 0.0);
  }
  const SE3Spline spline(10.0, dt, rotations, positions);
  EXPECT_EQ(spline.num_segments(), 3);
  EXPECT_DOUBLE_EQ(spline.start_time(), 10.0);
  EXPECT_DOUBLE_EQ(spline.end_time(), 11.5);
  EXPECT_DOUBLE_EQ(spline.ControlPointTime(1), 10.0);
  for (const double s : {0.0, 0.3, 1.0, 1.7, 3.0}) {
    SCOPED_TRACE("s = " + std::to_string(s));
    const SplineState state = spline.Evaluate(10.0 + s * dt);
    EXPECT_NEAR(
        (state.world_from_body.translation() - Eigen::Vector3d(1 + s, 2 * (1 + s), 0)).norm(), 0.0,
        1e-12);
    EXPECT_NEAR((state.velocity - Eigen::Vector3d(2.0, 4.0, 0.0)).norm(), 0.0, 1e-12);
    EXPECT_NEAR(state.acceleration.norm(), 0.0, 1e-12);
    EXPECT_NEAR(RotationDistance(state.world_from_body.rotation(),
                                 SO3d::Exp(Eigen::Vector3d(0, 0, 0.1 * (1 + s)))),
                0.0, 1e-12);
    EXPECT_NEAR((state.angular_velocity - Eigen::Vector3d(0, 0, 0.2)).norm(), 0.0, 1e-12);
    EXPECT_NEAR(state.angular_acceleration.norm(), 0.0, 1e-12);
  }
  // At a knot the curve is (p_{i} + 4 p_{i+1} + p_{i+2}) / 6 of arbitrary control points.
  positions[2] = Eigen::Vector3d(3.0, -1.0, 5.0);
  const SE3Spline bent(0.0, dt, rotations, positions);
  const Eigen::Vector3d expected = (positions[1] + 4.0 * positions[2] + positions[3]) / 6.0;
  EXPECT_NEAR((bent.Pose(dt).translation() - expected).norm(), 0.0, 1e-12);
  // ... and its second derivative (p_i - 2 p_{i+1} + p_{i+2}) / dt^2.
  const Eigen::Vector3d expected_acc =
      (positions[1] - 2.0 * positions[2] + positions[3]) / (dt * dt);
  EXPECT_NEAR((bent.Evaluate(dt).acceleration - expected_acc).norm(), 0.0, 1e-12);
}

TEST(SE3Spline, DerivativesMatchFiniteDifferences) {
  std::mt19937 rng(42);
  for (int trial = 0; trial < 20; ++trial) {
    SCOPED_TRACE("seed 42, trial " + std::to_string(trial));
    const SE3Spline spline = RandomSpline(rng, 8, 0.0, 0.2);
    // Times away from the knots (u in [0.1, 0.9]): the third derivative jumps at knots, which
    // would spoil the second-order finite differences below that straddle one.
    std::uniform_int_distribution<int> segment(0, spline.num_segments() - 1);
    std::uniform_real_distribution<double> fraction(0.1, 0.9);
    for (int k = 0; k < 10; ++k) {
      const double t = spline.start_time() + (segment(rng) + fraction(rng)) * spline.knot_spacing();
      const double h = 1e-5;
      const SplineState s = spline.Evaluate(t);
      const SplineState sm = spline.Evaluate(t - h);
      const SplineState sp = spline.Evaluate(t + h);
      // Body angular velocity: Log(R(t-h)^-1 R(t+h)) / 2h.
      const Eigen::Vector3d w_fd =
          (sm.world_from_body.rotation().Inverse() * sp.world_from_body.rotation()).Log() / (2 * h);
      EXPECT_NEAR((s.angular_velocity - w_fd).norm(), 0.0, 1e-6 * (1 + w_fd.norm()));
      // Angular acceleration: central difference of the analytic angular velocity, and of the
      // pose-only finite difference (second order in the pose).
      const Eigen::Vector3d dw_fd = (sp.angular_velocity - sm.angular_velocity) / (2 * h);
      EXPECT_NEAR((s.angular_acceleration - dw_fd).norm(), 0.0, 1e-4 * (1 + dw_fd.norm()));
      const double H = 1e-3;
      auto w_pose = [&](double tc) -> Eigen::Vector3d {
        return (spline.Pose(tc - H).rotation().Inverse() * spline.Pose(tc + H).rotation()).Log() /
               (2 * H);
      };
      const Eigen::Vector3d dw_pose = (w_pose(t + H) - w_pose(t - H)) / (2 * H);
      EXPECT_NEAR((s.angular_acceleration - dw_pose).norm(), 0.0, 1e-3 * (1 + dw_pose.norm()));
      // Linear velocity and acceleration (world frame).
      const Eigen::Vector3d v_fd =
          (sp.world_from_body.translation() - sm.world_from_body.translation()) / (2 * h);
      EXPECT_NEAR((s.velocity - v_fd).norm(), 0.0, 1e-6 * (1 + v_fd.norm()));
      const Eigen::Vector3d a_fd =
          (spline.Pose(t + H).translation() - 2.0 * s.world_from_body.translation() +
           spline.Pose(t - H).translation()) /
          (H * H);
      EXPECT_NEAR((s.acceleration - a_fd).norm(), 0.0, 1e-4 * (1 + a_fd.norm()));
      // Pose() and Evaluate() agree.
      EXPECT_NEAR(RotationDistance(spline.Pose(t).rotation(), s.world_from_body.rotation()), 0.0,
                  1e-14);
    }
  }
}

TEST(SE3Spline, IsC2AcrossKnots) {
  std::mt19937 rng(7);
  const SE3Spline spline = RandomSpline(rng, 10, 5.0, 0.25);
  const double eps = 1e-9;
  double largest_jerk_jump = 0.0;
  for (int k = 1; k < spline.num_segments(); ++k) {
    SCOPED_TRACE("seed 7, knot " + std::to_string(k));
    const double t = spline.start_time() + k * spline.knot_spacing();
    const SplineState a = spline.Evaluate(t - eps);
    const SplineState b = spline.Evaluate(t + eps);
    // Values and first and second derivatives are continuous: the jumps are O(eps).
    EXPECT_NEAR((a.world_from_body.translation() - b.world_from_body.translation()).norm(), 0.0,
                1e-7);
    EXPECT_NEAR(RotationDistance(a.world_from_body.rotation(), b.world_from_body.rotation()), 0.0,
                1e-7);
    EXPECT_NEAR((a.velocity - b.velocity).norm(), 0.0, 1e-6);
    EXPECT_NEAR((a.angular_velocity - b.angular_velocity).norm(), 0.0, 1e-6);
    EXPECT_NEAR((a.acceleration - b.acceleration).norm(), 0.0, 1e-5);
    EXPECT_NEAR((a.angular_acceleration - b.angular_acceleration).norm(), 0.0, 1e-5);
    // The third derivative does jump (a cubic spline is C2, not C3): the check above would see a
    // discontinuity of this size.
    const double h = 1e-4;
    const Eigen::Vector3d jerk_before =
        (spline.Evaluate(t - eps).acceleration - spline.Evaluate(t - h).acceleration) / h;
    const Eigen::Vector3d jerk_after =
        (spline.Evaluate(t + h).acceleration - spline.Evaluate(t + eps).acceleration) / h;
    largest_jerk_jump = std::max(largest_jerk_jump, (jerk_after - jerk_before).norm());
  }
  EXPECT_GT(largest_jerk_jump, 1.0);
}

TEST(SE3Spline, FitReproducesASplineFromItsSamples) {
  std::mt19937 rng(3);
  const SE3Spline truth = RandomSpline(rng, 14, 1403715273.2, 0.1);
  std::vector<TimedPose> poses;
  std::bernoulli_distribution flip(0.5);
  const int n = 400;
  for (int m = 0; m <= n; ++m) {
    const double t = truth.start_time() + truth.duration() * m / n;
    SE3d pose = truth.Pose(std::min(t, truth.end_time()));
    // Random quaternion signs, as TUM files may have them.
    if (flip(rng)) {
      pose = SE3d(SO3d(Eigen::Quaterniond(-pose.rotation().quaternion().coeffs())),
                  pose.translation());
    }
    poses.push_back({t, pose});
  }
  SplineFitOptions options;
  options.knot_spacing = 0.1;
  options.smoothing_weight = 0.0;
  SplineFitSummary summary;
  const SE3Spline fitted = SE3Spline::Fit(poses, options, &summary);
  SCOPED_TRACE(summary.ToString());
  EXPECT_EQ(fitted.num_control_points(), truth.num_control_points());
  EXPECT_NEAR(fitted.knot_spacing(), 0.1, 1e-6);
  // Exact up to the ~0.24 us resolution of epoch-sized double times (~1e-7 m here).
  EXPECT_LT(summary.position_max, 1e-6);
  EXPECT_LT(summary.rotation_max, 1e-6);
  for (int k = 0; k < truth.num_control_points(); ++k) {
    EXPECT_NEAR((fitted.position_control_points()[k] - truth.position_control_points()[k]).norm(),
                0.0, 1e-5);
    EXPECT_NEAR(
        RotationDistance(fitted.rotation_control_points()[k], truth.rotation_control_points()[k]),
        0.0, 1e-5);
    // Stored quaternions are sign-continuous.
    if (k > 0) {
      EXPECT_GE(fitted.rotation_control_points()[k].quaternion().coeffs().dot(
                    fitted.rotation_control_points()[k - 1].quaternion().coeffs()),
                0.0);
    }
  }
  // Between the samples, too.
  for (double t = truth.start_time(); t < truth.end_time(); t += 0.0123) {
    const SplineState a = truth.Evaluate(t), b = fitted.Evaluate(t);
    EXPECT_NEAR((a.world_from_body.translation() - b.world_from_body.translation()).norm(), 0.0,
                1e-7);
    EXPECT_NEAR((a.angular_velocity - b.angular_velocity).norm(), 0.0, 1e-5);
  }
}

TEST(SE3Spline, FitsRealEurocGroundTruth) {
  CAIRN_REQUIRE_DATA(path, "euroc_tumvi_groundtruth_openvins/euroc_mav/V1_02_medium.txt");
  const io::Trajectory trajectory = io::ReadTumTrajectory(path);
  std::vector<TimedPose> poses;
  for (const io::StampedPose& p : trajectory) {
    if (p.timestamp > trajectory.front().timestamp + 20.0) break;
    poses.push_back({p.timestamp, p.world_from_body});
  }
  ASSERT_GT(poses.size(), 1000u);
  SplineFitSummary summary;
  const SE3Spline spline = SE3Spline::Fit(poses, SplineFitOptions(), &summary);
  SCOPED_TRACE(summary.ToString());
  std::cout << summary.ToString() << "\n";
  EXPECT_TRUE(summary.rotation_converged);
  // Motion-capture ground truth at 200 Hz: millimetre-level fit with 0.05 s knots.
  EXPECT_LT(summary.position_rmse, 3e-3);
  EXPECT_LT(summary.rotation_rmse, 5e-3);
  EXPECT_NEAR(spline.start_time(), poses.front().time, 1e-6);
  EXPECT_NEAR(spline.end_time(), poses.back().time, 1e-6);
  // V1_02 is "medium": rates up to ~1-2 rad/s, speeds up to ~1.5 m/s; the fitted spline's
  // derivatives are in that range (no spikes from sign flips or noise).
  double max_rate = 0.0, max_speed = 0.0;
  for (double t = spline.start_time(); t <= spline.end_time(); t += 0.01) {
    const SplineState s = spline.Evaluate(t);
    max_rate = std::max(max_rate, s.angular_velocity.norm());
    max_speed = std::max(max_speed, s.velocity.norm());
  }
  EXPECT_GT(max_rate, 0.3);
  EXPECT_LT(max_rate, 4.0);
  EXPECT_GT(max_speed, 0.3);
  EXPECT_LT(max_speed, 3.0);
}

TEST(SE3Spline, RejectsBadInput) {
  std::vector<TimedPose> poses(3);
  poses[0].time = 0.0;
  poses[1].time = 1.0;
  poses[2].time = 1.0;
  try {
    SE3Spline::Fit(poses);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("pose 2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SE3Spline::Fit(std::vector<TimedPose>(1)), std::invalid_argument);
  SplineFitOptions bad;
  bad.knot_spacing = 0.0;
  try {
    bad.Check();
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("knot_spacing"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SE3Spline(0.0, 0.1, std::vector<SO3d>(3), std::vector<Eigen::Vector3d>(3)),
               std::invalid_argument);
  EXPECT_THROW(SE3Spline(0.0, 0.1, std::vector<SO3d>(4), std::vector<Eigen::Vector3d>(5)),
               std::invalid_argument);
  const SE3Spline spline(0.0, 0.1, std::vector<SO3d>(4),
                         std::vector<Eigen::Vector3d>(4, {0, 0, 0}));
  EXPECT_NO_THROW(spline.Evaluate(0.1));
  EXPECT_THROW(spline.Evaluate(0.1 + 1e-6), std::out_of_range);
  EXPECT_THROW(spline.Evaluate(-1e-6), std::out_of_range);
  // The nanosecond clock's end is inside, also at epoch-sized times.
  const SE3Spline epoch(1403715273.26214, 0.05, std::vector<SO3d>(203),
                        std::vector<Eigen::Vector3d>(203, {0, 0, 0}));
  for (std::int64_t ns = epoch.end_ns() - 5; ns <= epoch.end_ns(); ++ns) {
    EXPECT_NO_THROW(epoch.Evaluate(epoch.TimeFromNs(ns)));
  }
  EXPECT_NO_THROW(epoch.Evaluate(epoch.TimeFromNs(epoch.start_ns())));
  EXPECT_THROW(epoch.Evaluate(epoch.end_time() + 1e-5), std::out_of_range);
}

TEST(ProceduralTrajectory, IsEurocLikeAndStaysInTheFlightVolume) {
  ProceduralTrajectoryOptions options;
  options.duration = 60.0;
  const SE3Spline spline = MakeProceduralTrajectory(options);
  EXPECT_NEAR(spline.duration(), 60.0, 1e-9);
  double max_speed = 0.0, sum_speed = 0.0, max_rate = 0.0, sum_rate = 0.0;
  double min_yaw_cos = 1.0;
  int n = 0;
  Eigen::Vector3d first_forward = Eigen::Vector3d::Zero();
  double heading_turned = 0.0;
  Eigen::Vector3d last_forward = Eigen::Vector3d::Zero();
  for (double t = 0.0; t <= 60.0; t += 0.02, ++n) {
    const SplineState s = spline.Evaluate(t);
    const Eigen::Vector3d p = s.world_from_body.translation();
    // Within 1.5 m of the room's centre (-0.5, 0.5), inside DefaultWorld's flight volume
    // (x in [-3.8, 2.3], y in [-2.5, 3.5], z in [0.6, 2.9]), at 0.8 - 2.2 m.
    EXPECT_LT(std::abs(p.x() + 0.5), 1.5) << "t = " << t;
    EXPECT_LT(std::abs(p.y() - 0.5), 1.5) << "t = " << t;
    EXPECT_GT(p.z(), 0.8) << "t = " << t;
    EXPECT_LT(p.z(), 2.2) << "t = " << t;
    const Eigen::Matrix3d R = s.world_from_body.rotation().Matrix();
    // Body +x up, body +z (the cameras' optical axes) roughly horizontal.
    EXPECT_GT(R.col(0).z(), 0.9) << "t = " << t;
    EXPECT_LT(std::abs(R.col(2).z()), 0.35) << "t = " << t;
    const Eigen::Vector3d forward = R.col(2);
    if (n == 0) first_forward = forward;
    if (n > 0) heading_turned += std::acos(std::min(1.0, forward.dot(last_forward)));
    last_forward = forward;
    min_yaw_cos = std::min(min_yaw_cos, forward.dot(first_forward));
    max_speed = std::max(max_speed, s.velocity.norm());
    sum_speed += s.velocity.norm();
    max_rate = std::max(max_rate, s.angular_velocity.norm());
    sum_rate += s.angular_velocity.norm();
  }
  std::cout << "procedural: mean speed " << sum_speed / n << " m/s (max " << max_speed
            << "), mean rate " << sum_rate / n << " rad/s (max " << max_rate << ")\n";
  EXPECT_GT(sum_speed / n, 0.3);
  EXPECT_LT(sum_speed / n, 1.0);
  EXPECT_LT(max_speed, 1.5);
  EXPECT_GT(sum_rate / n, 0.1);
  EXPECT_LT(max_rate, 1.5);
  // The view sweeps round the room (looks at every wall).
  EXPECT_LT(min_yaw_cos, -0.9);
  EXPECT_GT(heading_turned, 6.0);
  // Different phases give different paths; bad options are rejected.
  options.phase = 1.0;
  EXPECT_GT(
      (MakeProceduralTrajectory(options).Pose(10.0).translation() - spline.Pose(10.0).translation())
          .norm(),
      0.1);
  options.duration = -1.0;
  EXPECT_THROW(MakeProceduralTrajectory(options), std::invalid_argument);
}

}  // namespace
}  // namespace cairn::sim
