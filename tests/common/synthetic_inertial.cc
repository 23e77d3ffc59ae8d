#include "common/synthetic_inertial.h"

#include <cmath>
#include <memory>
#include <stdexcept>

#include "cairn/sim/imu_synthesis.h"
#include "cairn/sim/se3_spline.h"

namespace cairn::test {
namespace {

using Eigen::Vector3d;
using factors::SE3d;
using factors::SO3d;

constexpr double kKnotSpacing = 0.1;  // [s]

// The continuous motion the control points sample (excited, or straight at constant velocity).
SE3d Motion(double t, const InertialScenarioOptions& options) {
  if (options.constant_velocity) {
    const SO3d rotation =
        SO3d::Exp(Vector3d(0.1, -0.2, 0.0)) * SO3d::Exp(Vector3d(0.0, 0.05, 0.3) * t);
    const Vector3d wiggle(std::sin(t), 0.5 * std::sin(2.0 * t), 0.0);
    return SE3d(rotation, Vector3d(0.8 * t, 0.1 * t, 1.4) + options.wiggle * wiggle);
  }
  const SO3d rotation = SO3d::Exp(
      Vector3d(0.3 * std::sin(0.8 * t), 0.25 * std::sin(1.1 * t + 1.0), 0.6 * std::sin(0.5 * t)));
  const Vector3d position(std::sin(t), 0.5 * std::sin(2.0 * t),
                          1.4 + 0.15 * std::sin(1.5 * t + 0.3));
  return SE3d(rotation, position);
}

sim::SE3Spline MakeSpline(const InertialScenarioOptions& options) {
  const int num_control_points = static_cast<int>(std::ceil(options.duration / kKnotSpacing)) + 4;
  std::vector<SO3d> rotations;
  std::vector<Vector3d> positions;
  for (int k = 0; k < num_control_points; ++k) {
    const SE3d pose = Motion((k - 1) * kKnotSpacing, options);
    rotations.push_back(pose.rotation());
    positions.push_back(pose.translation());
  }
  return sim::SE3Spline(0.0, kKnotSpacing, rotations, positions);
}

}  // namespace

Vector3d InertialScenario::GravityDirection() const {
  return visual_from_world * Vector3d(0.0, 0.0, -1.0);
}

InertialScenario MakeInertialScenario(const InertialScenarioOptions& options) {
  const sim::SE3Spline spline = MakeSpline(options);
  sim::ImuSynthesisOptions synthesis;
  synthesis.add_noise = options.noisy;
  synthesis.initial_bias = options.bias;
  synthesis.seed = options.seed;
  const std::vector<sim::ImuSample> samples = sim::SynthesizeImu(spline, synthesis);

  InertialScenario scenario;
  scenario.scale = options.scale;
  scenario.visual_from_world =
      SO3d::Exp(Vector3d(0.25, -0.26, 0.0)) * SO3d::Exp(Vector3d(0.0, 0.0, 1.1));
  const Vector3d visual_from_world_translation(2.0, -1.0, 0.5);
  frontend::ImuBuffer buffer;
  const std::int64_t period_ns = std::llround(options.keyframe_period * 1e9);
  const std::int64_t end_ns = spline.start_ns() + std::llround(options.duration * 1e9);
  int bias_count = 0;
  for (const sim::ImuSample& s : samples) {
    const double t = spline.TimeFromNs(s.timestamp_ns);
    scenario.imu.push_back({t, s.gyro, s.accel});
    if (buffer.Add(scenario.imu.back()) != frontend::ImuSampleStatus::kAccepted) {
      throw std::logic_error("MakeInertialScenario: a synthesised sample was refused");
    }
    if (s.timestamp_ns > end_ns) continue;
    scenario.mean_bias.gyro += s.bias.gyro;
    scenario.mean_bias.accel += s.bias.accel;
    ++bias_count;
  }
  scenario.mean_bias.gyro /= bias_count;
  scenario.mean_bias.accel /= bias_count;

  double previous_time = 0.0;
  for (std::int64_t ns = spline.start_ns(); ns <= end_ns; ns += period_ns) {
    const double t = spline.TimeFromNs(ns);
    const sim::SplineState state = spline.Evaluate(t);
    frontend::InertialInitKeyframe keyframe;
    keyframe.timestamp = t;
    keyframe.world_from_body =
        SE3d(scenario.visual_from_world * state.world_from_body.rotation(),
             (scenario.visual_from_world * state.world_from_body.translation() +
              visual_from_world_translation) /
                 options.scale);
    if (!scenario.keyframes.empty()) {
      const frontend::ImuIntegration integration =
          buffer.Integrate(previous_time, t, factors::ImuNoise(), factors::ImuBias());
      if (!integration.ok()) throw std::logic_error("MakeInertialScenario: integration failed");
      keyframe.preintegration = integration.preintegration;
    }
    scenario.keyframes.push_back(keyframe);
    scenario.velocities.push_back(scenario.visual_from_world * state.velocity);
    previous_time = t;
  }
  return scenario;
}

double AngleDeg(const Vector3d& a, const Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

}  // namespace cairn::test
