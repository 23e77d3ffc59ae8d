// Synthetic inputs with known answers for the IMU initialisers (frontend/inertial_initializer.h),
// shared by their tests and benchmark (no GoogleTest dependency).
//
// MakeInertialScenario: an SE3Spline (knots every 0.1 s) of excited motion, a horizontal
// figure-8 of amplitudes 1 m x 0.5 m at 1 rad/s with a vertical bob (accelerations ~1-2 m/s^2)
// and a rotating body (rates up to ~0.6 rad/s), or, with constant_velocity, a straight line at
// 0.8 m/s while turning at a constant rate (plus an optional small figure-8, `wiggle`). IMU at 200
// Hz from sim::SynthesizeImu (EuRoC noise when `noisy`, biases from `bias`), preintegrated between
// keyframes (every keyframe_period s) through frontend::ImuBuffer at zero linearisation bias. The
// keyframes' poses are the true poses expressed in a visual world W: world_vis_from_world = (R_VW,
// t_VW) with yaw 1.1 rad and a tilt of ~0.36 rad, and positions divided by `scale` (metric = scale
// * visual).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/imu_preintegration.h"
#include "cairn/factors/so3.h"
#include "cairn/frontend/imu_buffer.h"
#include "cairn/frontend/inertial_initializer.h"

namespace cairn::test {

struct InertialScenarioOptions {
  double duration = 3.0;          // [s] first to last keyframe
  double keyframe_period = 0.25;  // [s]
  double scale = 1.0;             // metric = scale * visual (1: a metric, stereo-like world)
  bool noisy = false;             // EuRoC white noise and bias random walk
  bool constant_velocity = false;
  // [m] amplitude of a figure-8 (period 2 pi s) added to the straight constant-velocity line:
  // accelerations of ~wiggle m/s^2, a weakly excited accelerometer.
  double wiggle = 0.0;
  factors::ImuBias bias;  // initial true bias
  std::uint64_t seed = 1;
};

struct InertialScenario {
  std::vector<frontend::InertialInitKeyframe> keyframes;
  std::vector<frontend::ImuMeasurement> imu;  // every synthesised sample
  factors::SO3d visual_from_world;            // R_VW
  double scale = 1.0;
  std::vector<Eigen::Vector3d> velocities;  // true, metric, in W, per keyframe
  factors::ImuBias mean_bias;               // true bias averaged over the samples
  // Gravity direction in W: R_VW (0, 0, -1).
  Eigen::Vector3d GravityDirection() const;
};

InertialScenario MakeInertialScenario(const InertialScenarioOptions& options);

// Angle [deg] between two non-zero vectors.
double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace cairn::test
