#include "cairn/sim/imu_synthesis.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/factors/imu_preintegration.h"
#include "cairn/io/trajectory_io.h"
#include "cairn/sim/se3_spline.h"
#include "common/test_data.h"

namespace cairn::sim {
namespace {

using factors::SE3d;
using factors::SO3d;

// EuRoC body orientation at rest: body +x up, +z along world +x.
SO3d UprightRotation() {
  Eigen::Matrix3d R;
  R << 0, 0, 1, 0, -1, 0, 1, 0, 0;
  return SO3d::FromMatrix(R);
}

SE3Spline StaticSpline(double duration) {
  const int n = static_cast<int>(std::round(duration / 0.1)) + 3;
  return SE3Spline(0.0, 0.1, std::vector<SO3d>(n, UprightRotation()),
                   std::vector<Eigen::Vector3d>(n, Eigen::Vector3d(1, 2, 1.5)));
}

ImuSynthesisOptions NoiseFree() {
  ImuSynthesisOptions options;
  options.add_noise = false;
  return options;
}

TEST(ImuSynthesis, AtRestMeasuresGravityOnly) {
  const SE3Spline spline = StaticSpline(2.0);
  const std::vector<ImuSample> samples = SynthesizeImu(spline, NoiseFree());
  // 2 s at 200 Hz, both ends included.
  ASSERT_EQ(samples.size(), 401u);
  EXPECT_EQ(samples.front().timestamp_ns, 0);
  EXPECT_EQ(samples[1].timestamp_ns, 5000000);
  EXPECT_EQ(samples.back().timestamp_ns, 2000000000);
  for (const ImuSample& s : samples) {
    EXPECT_NEAR((s.gyro - Eigen::Vector3d::Zero()).norm(), 0.0, 1e-12);
    // Specific force R^T (a - g) = R^T (0, 0, 9.81): +9.81 on the (upward) body x axis.
    EXPECT_NEAR((s.accel - Eigen::Vector3d(9.81, 0, 0)).norm(), 0.0, 1e-12);
  }
  // A constant bias is added as it is.
  ImuSynthesisOptions biased = NoiseFree();
  biased.initial_bias.gyro = Eigen::Vector3d(0.01, -0.02, 0.03);
  biased.initial_bias.accel = Eigen::Vector3d(0.1, 0.2, -0.3);
  const std::vector<ImuSample> b = SynthesizeImu(spline, biased);
  EXPECT_NEAR((b[7].gyro - biased.initial_bias.gyro).norm(), 0.0, 1e-12);
  EXPECT_NEAR((b[7].accel - Eigen::Vector3d(9.91, 0.2, -0.3)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((b[7].bias.accel - biased.initial_bias.accel).norm(), 0.0, 0.0);
}

TEST(ImuSynthesis, ConstantRotationAndCentripetalAcceleration) {
  // Yaw about world z at 0.5 rad/s, on a circle of radius 2 m (the body x axis stays up): gyro =
  // (0.5, 0, 0) in the body (x up), world acceleration -omega^2 r towards the centre.
  const double dt = 0.05, omega = 0.5, r = 2.0;
  std::vector<SO3d> rotations;
  std::vector<Eigen::Vector3d> positions;
  for (int k = 0; k < 200; ++k) {
    const double a = omega * (k - 1) * dt;
    rotations.push_back(SO3d::Exp(Eigen::Vector3d(0, 0, a)) * UprightRotation());
    positions.emplace_back(r * std::cos(a), r * std::sin(a), 1.0);
  }
  const SE3Spline spline(0.0, dt, rotations, positions);
  const std::vector<ImuSample> samples = SynthesizeImu(spline, NoiseFree());
  for (std::size_t k = 100; k < 1000; k += 97) {
    const ImuSample& s = samples[k];
    SCOPED_TRACE("sample " + std::to_string(k));
    EXPECT_NEAR((s.gyro - Eigen::Vector3d(omega, 0, 0)).norm(), 0.0, 1e-9);
    const double t = spline.TimeFromNs(s.timestamp_ns);
    const SE3d pose = spline.Pose(t);
    // The B-spline through points on a circle is a circle of slightly smaller radius
    // r (1 - (omega dt)^2 / 6 + ...): compare with the spline's own centripetal acceleration.
    const Eigen::Vector3d& p = pose.translation();
    const double radius = Eigen::Vector2d(p.x(), p.y()).norm();
    const Eigen::Vector3d a_world(-omega * omega * p.x(), -omega * omega * p.y(), 0.0);
    EXPECT_NEAR(radius, r, r * (omega * dt) * (omega * dt) / 5.0);
    const Eigen::Vector3d expected =
        pose.rotation().Inverse() * (a_world + Eigen::Vector3d(0, 0, 9.81));
    // (The polynomial curve is not exactly a circle: its acceleration differs by ~1e-5 m/s^2.)
    EXPECT_NEAR((s.accel - expected).norm(), 0.0, 1e-4);
  }
}

TEST(ImuSynthesis, GyroMatchesFiniteDifferencesOfThePose) {
  const SE3Spline spline = MakeProceduralTrajectory();
  const std::vector<ImuSample> samples = SynthesizeImu(spline, NoiseFree());
  const Eigen::Vector3d g = factors::DefaultGravity();
  for (std::size_t k = 10; k + 10 < samples.size(); k += 131) {
    SCOPED_TRACE("sample " + std::to_string(k));
    const double t = spline.TimeFromNs(samples[k].timestamp_ns);
    const double h = 1e-4;
    const SE3d a = spline.Pose(t - h), b = spline.Pose(t), c = spline.Pose(t + h);
    const Eigen::Vector3d w = (a.rotation().Inverse() * c.rotation()).Log() / (2 * h);
    EXPECT_NEAR((samples[k].gyro - w).norm(), 0.0, 1e-6);
    const Eigen::Vector3d acc =
        (a.translation() - 2.0 * b.translation() + c.translation()) / (h * h);
    EXPECT_NEAR((samples[k].accel - b.rotation().Inverse() * (acc - g)).norm(), 0.0, 1e-4);
  }
}

// Noise-free IMU from `spline`, integrated back with factors::ImuPreintegration from the true
// state at t0_ns over 10 s; the largest position, rotation and velocity errors against the spline
// at every 0.5 s. `accel_error` is added to every accelerometer sample; `rate_hz` is the IMU rate.
struct RoundTrip {
  double position = 0.0, rotation = 0.0, velocity = 0.0, final_position = 0.0;
  int checks = 0;
};
RoundTrip IntegrateBack(const SE3Spline& spline, std::int64_t t0_ns,
                        const Eigen::Vector3d& accel_error = Eigen::Vector3d::Zero(),
                        double rate_hz = 200.0) {
  ImuSynthesisOptions options;
  options.add_noise = false;
  options.rate_hz = rate_hz;
  const std::vector<ImuSample> samples = SynthesizeImu(spline, options);
  const Eigen::Vector3d g = factors::DefaultGravity();
  const SplineState start = spline.Evaluate(spline.TimeFromNs(t0_ns));
  factors::NavState state_i;
  state_i.world_from_body = start.world_from_body;
  state_i.velocity = start.velocity;
  factors::ImuPreintegration preintegration;
  RoundTrip r;
  for (const ImuSample& s : samples) {
    if (s.timestamp_ns < t0_ns) continue;
    if (s.timestamp_ns > t0_ns + 10000000000) break;
    preintegration.AddMeasurement(spline.TimeFromNs(s.timestamp_ns), s.gyro, s.accel + accel_error);
    if (preintegration.num_samples() == 0 || (s.timestamp_ns - t0_ns) % 500000000 != 0) continue;
    const factors::NavState predicted = preintegration.Predict(state_i, g);
    const SplineState truth = spline.Evaluate(spline.TimeFromNs(s.timestamp_ns));
    const double dp =
        (predicted.world_from_body.translation() - truth.world_from_body.translation()).norm();
    r.position = std::max(r.position, dp);
    r.rotation = std::max(r.rotation, (predicted.world_from_body.rotation().Inverse() *
                                       truth.world_from_body.rotation())
                                          .Log()
                                          .norm());
    r.velocity = std::max(r.velocity, (predicted.velocity - truth.velocity).norm());
    r.final_position = dp;
    ++r.checks;
  }
  EXPECT_NEAR(preintegration.delta_t(), 10.0, 1e-6);
  return r;
}

// The acceptance figure: <= 1 mm position drift over 10 s at 200 Hz.
TEST(ImuSynthesis, PreintegrationRoundTripDriftsLessThanAMillimetreIn10Seconds) {
  ProceduralTrajectoryOptions trajectory;
  trajectory.duration = 12.0;
  const SE3Spline spline = MakeProceduralTrajectory(trajectory);
  const RoundTrip r = IntegrateBack(spline, 1000000000);  // From t = 1 s, in motion.
  EXPECT_EQ(r.checks, 20);
  std::cout << "IMU round trip (procedural) over 10 s at 200 Hz: position drift "
            << r.final_position * 1e3 << " mm at 10 s (max " << r.position * 1e3
            << " mm), rotation " << r.rotation * 1e6 << " urad, velocity " << r.velocity * 1e3
            << " mm/s\n";
  EXPECT_LE(r.position, 1e-3);
  EXPECT_LE(r.rotation, 1e-4);
  EXPECT_LE(r.velocity, 2e-4);
  // The test can fail: a 1e-4 m/s^2 accelerometer error is 0.5 a t^2 = 5 mm after 10 s.
  EXPECT_GT(IntegrateBack(spline, 1000000000, Eigen::Vector3d(1e-4, 0, 0)).final_position, 3e-3);
}

// The same on real EuRoC motion (V1_02_medium, a spline fitted to its ground truth, rates up to
// ~2 rad/s). Here the round trip is limited by the O(dt^2) discretisation of
// factors::ImuPreintegration (midpoint on samples: a coning error in DeltaR that tilts gravity),
// not by the synthesis: the drift falls by 4x per halving of dt (measured 2.36 mm at 200 Hz,
// 0.59 mm at 400 Hz, 0.094 mm at 1000 Hz), which exact measurements of a C2 curve give.
TEST(ImuSynthesis, PreintegrationRoundTripOnRealEurocMotion) {
  CAIRN_REQUIRE_DATA(path, "euroc_tumvi_groundtruth_openvins/euroc_mav/V1_02_medium.txt");
  const io::Trajectory trajectory = io::ReadTumTrajectory(path);
  std::vector<TimedPose> poses;
  for (const io::StampedPose& p : trajectory) {
    if (p.timestamp > trajectory.front().timestamp + 25.0) break;
    poses.push_back({p.timestamp, p.world_from_body});
  }
  const SE3Spline spline = SE3Spline::Fit(poses);
  const std::int64_t t0_ns = spline.start_ns() + 10000000000;
  const RoundTrip r200 = IntegrateBack(spline, t0_ns);
  const RoundTrip r400 = IntegrateBack(spline, t0_ns, Eigen::Vector3d::Zero(), 400.0);
  const RoundTrip r1000 = IntegrateBack(spline, t0_ns, Eigen::Vector3d::Zero(), 1000.0);
  EXPECT_EQ(r200.checks, 20);
  std::cout << "IMU round trip (V1_02_medium fit) over 10 s: position drift at 200 Hz "
            << r200.final_position * 1e3 << " mm (rotation " << r200.rotation * 1e6
            << " urad), 400 Hz " << r400.final_position * 1e3 << " mm, 1000 Hz "
            << r1000.final_position * 1e3 << " mm\n";
  EXPECT_LE(r200.position, 4e-3);
  EXPECT_LE(r1000.position, 2e-4);
  // Second-order convergence: halving dt divides the drift by about 4.
  EXPECT_NEAR(r200.position / r400.position, 4.0, 0.6);
}

TEST(ImuSynthesis, NoiseHasTheDiscreteSigmasOfTheDensities) {
  const SE3Spline spline = StaticSpline(100.0);
  ImuSynthesisOptions options;
  options.seed = 11;
  const std::vector<ImuSample> samples = SynthesizeImu(spline, options);
  ASSERT_EQ(samples.size(), 20001u);
  const double dt = 1.0 / 200.0;
  // White noise: measurement minus true bias minus the ideal value, per axis.
  double gyro_sq = 0.0, accel_sq = 0.0, gyro_walk_sq = 0.0, accel_walk_sq = 0.0;
  int n = 0, m = 0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const ImuSample& s = samples[k];
    gyro_sq += (s.gyro - s.bias.gyro).squaredNorm();
    accel_sq += (s.accel - s.bias.accel - Eigen::Vector3d(9.81, 0, 0)).squaredNorm();
    n += 3;
    if (k > 0) {
      gyro_walk_sq += (s.bias.gyro - samples[k - 1].bias.gyro).squaredNorm();
      accel_walk_sq += (s.bias.accel - samples[k - 1].bias.accel).squaredNorm();
      m += 3;
    }
  }
  const factors::ImuNoise& noise = options.noise;
  // 60000 samples: the sample standard deviation is within ~1% (3 sigma) of the truth.
  EXPECT_NEAR(std::sqrt(gyro_sq / n), noise.gyro_noise_density / std::sqrt(dt),
              0.015 * noise.gyro_noise_density / std::sqrt(dt));
  EXPECT_NEAR(std::sqrt(accel_sq / n), noise.accel_noise_density / std::sqrt(dt),
              0.015 * noise.accel_noise_density / std::sqrt(dt));
  EXPECT_NEAR(std::sqrt(gyro_walk_sq / m), noise.gyro_random_walk * std::sqrt(dt),
              0.015 * noise.gyro_random_walk * std::sqrt(dt));
  EXPECT_NEAR(std::sqrt(accel_walk_sq / m), noise.accel_random_walk * std::sqrt(dt),
              0.015 * noise.accel_random_walk * std::sqrt(dt));
  EXPECT_EQ(samples.front().bias.gyro, Eigen::Vector3d::Zero());
}

TEST(ImuSynthesis, SameSeedSameSamples) {
  const SE3Spline spline = MakeProceduralTrajectory();
  ImuSynthesisOptions options;
  options.seed = 5;
  const std::vector<ImuSample> a = SynthesizeImu(spline, options);
  const std::vector<ImuSample> b = SynthesizeImu(spline, options);
  options.seed = 6;
  const std::vector<ImuSample> c = SynthesizeImu(spline, options);
  ASSERT_EQ(a.size(), b.size());
  bool all_equal = true, any_different = false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    all_equal = all_equal && a[k].timestamp_ns == b[k].timestamp_ns && a[k].gyro == b[k].gyro &&
                a[k].accel == b[k].accel;
    any_different = any_different || a[k].gyro != c[k].gyro;
  }
  EXPECT_TRUE(all_equal);
  EXPECT_TRUE(any_different);
  // The generator itself: reproducible, roughly standard normal.
  GaussianGenerator g1(123), g2(123);
  double sum = 0.0, sum_sq = 0.0;
  for (int k = 0; k < 100000; ++k) {
    const double x = g1.Normal();
    EXPECT_EQ(x, g2.Normal());
    sum += x;
    sum_sq += x * x;
  }
  EXPECT_NEAR(sum / 100000, 0.0, 0.015);
  EXPECT_NEAR(sum_sq / 100000, 1.0, 0.02);
}

TEST(ImuSynthesis, AlignsARealLogToTheTrajectory) {
  const SE3Spline spline = StaticSpline(2.0);  // [0, 2] s
  std::vector<ImuSample> log;
  for (int k = 0; k < 1000; ++k) {
    ImuSample s;
    s.timestamp_ns = 1403715523912140000 + k * 5000000LL;
    s.gyro.x() = k;
    log.push_back(s);
  }
  // Different clocks: the log is shifted to start at the trajectory's start.
  ImuLogAlignmentResult r = AlignImuLog(log, spline);
  EXPECT_TRUE(r.start_aligned);
  EXPECT_EQ(r.offset_ns, -1403715523912140000);
  ASSERT_EQ(r.samples.size(), 401u);
  EXPECT_EQ(r.samples.front().timestamp_ns, 0);
  EXPECT_EQ(r.samples.back().timestamp_ns, 2000000000);
  // Same clock: kept as it is (and cropped).
  for (ImuSample& s : log) s.timestamp_ns -= 1403715523912140000 + 1000000000;  // -1 s .. 4 s
  r = AlignImuLog(log, spline);
  EXPECT_FALSE(r.start_aligned);
  EXPECT_EQ(r.offset_ns, 0);
  ASSERT_EQ(r.samples.size(), 401u);
  EXPECT_EQ(r.samples.front().gyro.x(), 200.0);
  // Forced start alignment; errors.
  r = AlignImuLog(log, spline, ImuLogAlignment::kStartAligned);
  EXPECT_EQ(r.samples.front().gyro.x(), 0.0);
  EXPECT_THROW(AlignImuLog({}, spline), std::invalid_argument);
  for (ImuSample& s : log) s.timestamp_ns += 100000000000;
  EXPECT_THROW(AlignImuLog(log, spline, ImuLogAlignment::kAbsolute), std::invalid_argument);
  log[5].timestamp_ns = log[4].timestamp_ns;
  try {
    AlignImuLog(log, spline);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sample 5"), std::string::npos) << e.what();
  }
  ImuSynthesisOptions bad;
  bad.rate_hz = 0.0;
  EXPECT_THROW(SynthesizeImu(spline, bad), std::invalid_argument);
}

}  // namespace
}  // namespace cairn::sim
