// IMU along a test::SyntheticStereoStream (tests and benchmarks; no GoogleTest dependency).
//
// The stream's true path (SyntheticStereoStream::TruePose) is sampled every 10 ms and fitted with
// a sim::SE3Spline (knots every 20 ms; the fit is exact to ~1e-5 m, reported in `fit`), along
// which sim::SynthesizeImu draws samples at rate_hz with the given noise densities, random walks
// and true initial bias (body frame = the stream's body frame, the left camera; world gravity
// (0, 0, -9.81)). Keyframe k (k >= 1) gets the preintegration of the samples between keyframe
// k - 1 and k (the keyframe times are sample times), linearised at `linearization_bias`.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/imu_preintegration.h"
#include "cairn/sim/se3_spline.h"
#include "common/synthetic_stereo_stream.h"

namespace cairn::test {

struct StreamImuOptions {
  double rate_hz = 200.0;   // a multiple of 1 / SyntheticStereoStream::kKeyframePeriod
  factors::ImuNoise noise;  // EuRoC ADIS16448 densities by default
  factors::ImuBias true_initial_bias;
  factors::ImuBias linearization_bias;  // of the preintegrations (the initial estimate)
  std::uint64_t seed = 1;
};

struct StreamImu {
  // [k]: keyframe k - 1 -> k; [0] is null.
  std::vector<std::shared_ptr<const factors::ImuPreintegration>> preintegrations;
  std::vector<Eigen::Vector3d> true_velocities;          // world frame, per keyframe
  std::vector<Eigen::Matrix<double, 6, 1>> true_biases;  // [b_g; b_a] per keyframe
  sim::SplineFitSummary fit;
};

// Throws std::invalid_argument for a stream of fewer than 2 keyframes or a rate that does not put
// a sample on every keyframe time.
StreamImu SynthesizeStreamImu(const SyntheticStereoStream& stream,
                              const StreamImuOptions& options = StreamImuOptions());

}  // namespace cairn::test
