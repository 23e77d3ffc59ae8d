// backend::Smoother with IMU factors: kMarginalize marginalises the velocity and bias of every
// keyframe that leaves the window into the prior, and the visual-inertial estimate follows the
// ground truth of a synthetic stereo stream with IMU at EuRoC noise (test::SynthesizeStreamImu).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "backend/synthetic_stream_map.h"
#include "cairn/backend/smoother.h"
#include "common/synthetic_stream_imu.h"

namespace cairn::backend {
namespace {

using factors::SE3d;

struct InertialRun {
  double position_rmse = 0.0;  // m, against the truth (the gauge is keyframe 0 at the truth)
  double velocity_rmse = 0.0;  // m/s
  double initial_gyro_bias_error = 0.0, final_gyro_bias_error = 0.0;    // rad/s
  double initial_accel_bias_error = 0.0, final_accel_bias_error = 0.0;  // m/s^2
  int marginalized = 0;
  int priors = 0;
};

// The stream through the smoother; initial velocities are truth + N(0, 0.05 m/s) per axis, the
// initial bias (and the preintegrations' linearisation point) the true one plus an error.
InertialRun RunInertial(const test::SyntheticStereoStream& stream, const SmootherOptions& options) {
  std::mt19937 rng(21);
  std::normal_distribution<double> n(0.0, 1.0);
  auto noise3 = [&](double sigma) {
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v(i) = sigma * n(rng);
    return v;
  };
  test::StreamImuOptions imu_options;
  imu_options.true_initial_bias.gyro = Eigen::Vector3d(2e-3, -1.5e-3, 1e-3);
  imu_options.true_initial_bias.accel = Eigen::Vector3d(0.05, -0.04, 0.03);
  imu_options.linearization_bias.gyro = Eigen::Vector3d::Zero();
  imu_options.linearization_bias.accel = Eigen::Vector3d::Zero();
  const test::StreamImu imu = test::SynthesizeStreamImu(stream, imu_options);

  Smoother smoother(options, stream.rig);
  InertialRun out;
  std::vector<SE3d> estimate;
  for (size_t k = 0; k < stream.keyframes.size(); ++k) {
    const test::StreamKeyframe& kf = stream.keyframes[k];
    SE3d init = kf.world_from_body_true;  // keyframe 0: the gauge
    if (k == 1) {
      init = estimate[0] *
             (stream.keyframes[0].world_from_body_true.Inverse() * kf.world_from_body_true);
    } else if (k >= 2) {
      init = test::PredictConstantVelocity(estimate[k - 2], estimate[k - 1]);
    }
    Keyframe keyframe =
        test::ToBackendKeyframe(kf, init, stream.options.pixel_sigma, &smoother.map());
    keyframe.preintegration = imu.preintegrations[k];
    keyframe.velocity = imu.true_velocities[k] + noise3(0.05);
    keyframe.bias = k == 0 ? imu_options.linearization_bias.ToVector()
                           : smoother.map().keyframe(static_cast<KeyframeId>(k - 1)).bias;
    const SmootherSummary s =
        smoother.InsertKeyframe(std::move(keyframe), test::ToBackendLandmarks(kf, init));
    out.marginalized += s.marginalized_keyframes;
    estimate.clear();
    for (size_t j = 0; j <= k; ++j) {
      estimate.push_back(smoother.map().keyframe(static_cast<KeyframeId>(j)).WorldFromBody());
    }
  }
  double sse_p = 0.0, sse_v = 0.0;
  for (size_t k = 0; k < estimate.size(); ++k) {
    sse_p += (estimate[k].translation() - stream.keyframes[k].world_from_body_true.translation())
                 .squaredNorm();
    sse_v += (smoother.map().keyframe(static_cast<KeyframeId>(k)).velocity - imu.true_velocities[k])
                 .squaredNorm();
  }
  const double count = static_cast<double>(estimate.size());
  out.position_rmse = std::sqrt(sse_p / count);
  out.velocity_rmse = std::sqrt(sse_v / count);
  const Eigen::Matrix<double, 6, 1> initial = imu_options.linearization_bias.ToVector();
  const Eigen::Matrix<double, 6, 1> final_bias =
      smoother.map().keyframe(static_cast<KeyframeId>(estimate.size() - 1)).bias;
  const Eigen::Matrix<double, 6, 1>& truth = imu.true_biases.back();
  out.initial_gyro_bias_error = (initial - truth).head<3>().norm();
  out.final_gyro_bias_error = (final_bias - truth).head<3>().norm();
  out.initial_accel_bias_error = (initial - truth).tail<3>().norm();
  out.final_accel_bias_error = (final_bias - truth).tail<3>().norm();
  out.priors = smoother.num_priors();
  smoother.map().Check();
  return out;
}

// 80 keyframes (8 s, 24 m), 60 observations each. Every keyframe that leaves the window is
// marginalised and one prior remains, over the window's IMU states: without IMU no prior would be
// left under kCondition (smoother_test). The velocities start 0.087 m/s off (RMS) and the biases
// at zero, 2.7e-3 rad/s and 0.07 m/s^2 off; measured (position RMSE unaligned over 24 m, velocity
// RMSE, final bias errors): kCondition 5.0 cm, 1.3 cm/s, 6e-4 rad/s, 0.012 m/s^2; kMarginalize
// 3.9 cm, 1.0 cm/s, 1.3e-4 rad/s, 0.018 m/s^2. The bounds leave ~50 % margin.
TEST(SmootherInertialTest, MarginalisedImuStatesFollowTheTruth) {
  test::StereoStreamOptions so;
  so.num_keyframes = 80;
  so.target_observations = 60;
  so.seed = 7;
  const test::SyntheticStereoStream stream = test::SyntheticStereoStream::Generate(so);
  for (TrackedLandmarkPolicy tracked :
       {TrackedLandmarkPolicy::kCondition, TrackedLandmarkPolicy::kMarginalize}) {
    SCOPED_TRACE(ToString(tracked));
    SmootherOptions options;
    options.leave_policy = LeavePolicy::kMarginalize;
    options.tracked_landmarks = tracked;
    const InertialRun r = RunInertial(stream, options);
    std::printf(
        "[ %s ] position RMSE %.4f m, velocity RMSE %.4f m/s, gyro bias error %.2e -> %.2e "
        "rad/s, accel bias error %.3f -> %.3f m/s^2\n",
        ToString(tracked), r.position_rmse, r.velocity_rmse, r.initial_gyro_bias_error,
        r.final_gyro_bias_error, r.initial_accel_bias_error, r.final_accel_bias_error);
    EXPECT_EQ(r.marginalized, so.num_keyframes - options.window_size + 1);
    EXPECT_EQ(r.priors, 1);
    EXPECT_LT(r.position_rmse, 0.075);
    EXPECT_LT(r.velocity_rmse, 0.02);
    EXPECT_LT(r.final_gyro_bias_error, 0.35 * r.initial_gyro_bias_error);
    EXPECT_LT(r.final_accel_bias_error, 0.4 * r.initial_accel_bias_error);
  }
}

}  // namespace
}  // namespace cairn::backend
