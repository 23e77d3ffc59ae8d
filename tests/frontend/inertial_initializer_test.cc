// The IMU initialisers on synthetic motion with known answers (tests/common/synthetic_inertial.h):
// the inertial-only residual against factors::ImuFactor and numeric differences; the MAP
// initialiser noise-free and at EuRoC noise, mono (scaled visual world) and stereo (metric),
// refusing unobservable motion and bad input; the standstill initialiser.
#include "cairn/frontend/inertial_initializer.h"

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/factors/imu_factor.h"
#include "cairn/frontend/inertial_only_factor.h"
#include "cairn/sim/imu_synthesis.h"
#include "cairn/sim/se3_spline.h"
#include "common/jacobian_check.h"
#include "common/synthetic_inertial.h"

namespace cairn::frontend {
namespace {

using Eigen::Vector3d;
using factors::ImuBias;
using factors::SE3d;
using factors::SO3d;
using test::InertialScenario;
using test::InertialScenarioOptions;

constexpr double kGravity = 9.81;

ImuBias IssueBias() {
  ImuBias bias;
  bias.gyro = Vector3d(0.002, -0.003, 0.001);
  bias.accel = Vector3d(0.05, -0.03, 0.08);
  return bias;
}

InertialScenarioOptions Scenario(double scale, bool noisy) {
  InertialScenarioOptions options;
  options.scale = scale;
  options.noisy = noisy;
  options.bias = IssueBias();
  return options;
}

InertialInitializerOptions Options(bool estimate_scale) {
  InertialInitializerOptions options;
  options.estimate_scale = estimate_scale;
  options.gravity_magnitude = kGravity;
  // The synthetic poses are exact (the pose-noise inflation is tested on its own below).
  options.pose_position_sigma = 0.0;
  options.pose_rotation_sigma = 0.0;
  return options;
}

struct Errors {
  double gravity_deg, scale_relative, gyro_bias, accel_bias, velocity;
};

Errors Compare(const InertialInitialization& result, const InertialScenario& scenario) {
  Errors e{};
  e.gravity_deg =
      test::AngleDeg(result.world_from_gravity * Vector3d(0, 0, -1), scenario.GravityDirection());
  e.scale_relative = std::abs(result.scale / scenario.scale - 1.0);
  e.gyro_bias = (result.bias.gyro - scenario.mean_bias.gyro).norm();
  e.accel_bias = (result.bias.accel - scenario.mean_bias.accel).norm();
  e.velocity = 0.0;
  for (std::size_t k = 0; k < scenario.velocities.size(); ++k) {
    e.velocity = std::max(e.velocity, (result.velocities[k] - scenario.velocities[k]).norm());
  }
  std::cout << result.ToString() << "\n  errors: gravity " << e.gravity_deg << " deg, scale "
            << e.scale_relative * 100 << " %, b_g " << e.gyro_bias << " rad/s, b_a " << e.accel_bias
            << " m/s^2, velocity " << e.velocity << " m/s\n";
  return e;
}

// ---- the residual ----

struct FactorCase {
  std::shared_ptr<const factors::ImuPreintegration> preintegration;
  SE3d pose_i, pose_j;
  SO3d world_from_gravity_origin;
  test::ParameterBlocks parameters;  // tilt, log_scale, v_i, v_j, bias
};

FactorCase RandomFactorCase(std::mt19937& rng) {
  const InertialScenario scenario = test::MakeInertialScenario(Scenario(1.0, true));
  std::uniform_int_distribution<int> pick(1, static_cast<int>(scenario.keyframes.size()) - 1);
  const int k = pick(rng);
  FactorCase c;
  c.preintegration = scenario.keyframes[k].preintegration;
  c.pose_i = scenario.keyframes[k - 1].world_from_body;
  c.pose_j = scenario.keyframes[k].world_from_body;
  c.world_from_gravity_origin = test::RandomRotation(rng);
  const Vector3d v_i = test::RandomVector3(rng, 1.0), v_j = test::RandomVector3(rng, 1.0);
  const Vector3d bg = test::RandomVector3(rng, 0.01), ba = test::RandomVector3(rng, 0.1);
  const Vector3d tilt = test::RandomVector3(rng, 0.2);
  c.parameters = {{tilt.x(), tilt.y()},
                  {std::log(1.5) + 0.1 * tilt.z()},
                  {v_i.x(), v_i.y(), v_i.z()},
                  {v_j.x(), v_j.y(), v_j.z()},
                  {bg.x(), bg.y(), bg.z(), ba.x(), ba.y(), ba.z()}};
  return c;
}

// Rows 0..8 of the 15-row IMU factor at the mapped state (metric poses, g_W, bias_i = bias).
TEST(InertialOnlyFactor, EqualsTheImuFactorRowsAtTheMappedState) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 5; ++trial) {
    SCOPED_TRACE("seed 7, trial " + std::to_string(trial));
    const FactorCase c = RandomFactorCase(rng);
    const double s = std::exp(c.parameters[1][0]);
    const Vector3d gravity = c.world_from_gravity_origin *
                             (SO3d::Exp(Vector3d(c.parameters[0][0], c.parameters[0][1], 0)) *
                              Vector3d(0, 0, -kGravity));
    const SE3d metric_i(c.pose_i.rotation(), s * c.pose_i.translation());
    const SE3d metric_j(c.pose_j.rotation(), s * c.pose_j.translation());
    std::vector<double> pose_i(7), pose_j(7);
    metric_i.ToData(pose_i.data());
    metric_j.ToData(pose_j.data());
    const factors::ImuFactor imu(*c.preintegration, gravity);
    Eigen::Matrix<double, 15, 1> expected;
    ASSERT_TRUE(imu(pose_i.data(), c.parameters[2].data(), c.parameters[4].data(), pose_j.data(),
                    c.parameters[3].data(), c.parameters[4].data(), expected.data()));
    const InertialOnlyFactor factor(*c.preintegration, c.pose_i, c.pose_j,
                                    c.world_from_gravity_origin, kGravity);
    Eigen::Matrix<double, 9, 1> actual;
    ASSERT_TRUE(factor(c.parameters[0].data(), c.parameters[1].data(), c.parameters[2].data(),
                       c.parameters[3].data(), c.parameters[4].data(), actual.data()));
    EXPECT_LT((actual - expected.head<9>()).norm(), 1e-9 * (1.0 + expected.norm()));
    EXPECT_GT(actual.norm(), 1e-3);  // a random state is not a solution
  }
}

TEST(InertialOnlyFactor, JacobiansPassGradientCheck) {
  std::mt19937 rng(11);
  const std::vector<const ceres::Manifold*> euclidean(5, nullptr);
  for (int trial = 0; trial < 5; ++trial) {
    SCOPED_TRACE("seed 11, trial " + std::to_string(trial));
    const FactorCase c = RandomFactorCase(rng);
    const auto raw = InertialOnlyFactor::Create(*c.preintegration, c.pose_i, c.pose_j,
                                                c.world_from_gravity_origin, kGravity);
    EXPECT_GRADIENT_CHECK(*raw, euclidean, c.parameters, 1e-6);
    const auto whitened = MakeInertialOnlyFactor(*c.preintegration, c.pose_i, c.pose_j,
                                                 c.world_from_gravity_origin, kGravity);
    EXPECT_GRADIENT_CHECK(*whitened, euclidean, c.parameters, 1e-6);
  }
}

TEST(InertialOnlyFactor, RejectsBadArguments) {
  const InertialScenario scenario = test::MakeInertialScenario(Scenario(1.0, false));
  const factors::ImuPreintegration& p = *scenario.keyframes[1].preintegration;
  const SE3d pose = scenario.keyframes[0].world_from_body;
  SE3d bad = pose;
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(InertialOnlyFactor(p, pose, bad, SO3d(), kGravity), std::invalid_argument);
  EXPECT_THROW(InertialOnlyFactor(p, pose, pose, SO3d(), -1.0), std::invalid_argument);
  EXPECT_THROW(InertialOnlyFactor(factors::ImuPreintegration(), pose, pose, SO3d(), kGravity),
               std::invalid_argument);
}

// ---- dynamic initialisation ----

TEST(InitializeInertial, MonoNoiseFreeRecoversGravityScaleBiasesAndVelocities) {
  const InertialScenario scenario = test::MakeInertialScenario(Scenario(2.5, false));
  const InertialInitialization result =
      InitializeInertial(scenario.keyframes, Options(/*estimate_scale=*/true));
  ASSERT_TRUE(result.success) << result.reason;
  ASSERT_EQ(result.velocities.size(), scenario.keyframes.size());
  const Errors e = Compare(result, scenario);
  EXPECT_LT(e.gravity_deg, 0.5);
  EXPECT_LT(e.scale_relative, 0.005);
  EXPECT_LT(e.gyro_bias, 5e-4);
  EXPECT_LT(e.accel_bias, 0.05);
  EXPECT_LT(e.velocity, 0.02);
  EXPECT_GT(result.scale_relative_std, 0.0);
  EXPECT_LT(result.scale_relative_std, 0.02);
  EXPECT_GT(result.iterations, 0);
}

TEST(InitializeInertial, MonoAtEurocNoise) {
  for (std::uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    InertialScenarioOptions scenario_options = Scenario(0.4, true);
    scenario_options.seed = seed;
    const InertialScenario scenario = test::MakeInertialScenario(scenario_options);
    const InertialInitialization result = InitializeInertial(scenario.keyframes, Options(true));
    ASSERT_TRUE(result.success) << result.reason;
    const Errors e = Compare(result, scenario);
    EXPECT_LT(e.gravity_deg, 1.0);
    EXPECT_LT(e.scale_relative, 0.02);
    EXPECT_LT(e.gyro_bias, 2e-3);
    EXPECT_LT(e.accel_bias, 0.05);
    EXPECT_LT(e.velocity, 0.05);
    // The reported standard deviations describe the errors.
    EXPECT_LT(e.scale_relative, 4.0 * result.scale_relative_std);
    EXPECT_LT(e.gravity_deg, 4.0 * result.gravity_std_deg);
  }
}

TEST(InitializeInertial, StereoAtEurocNoiseKeepsTheScale) {
  const InertialScenario scenario = test::MakeInertialScenario(Scenario(1.0, true));
  const InertialInitialization result =
      InitializeInertial(scenario.keyframes, Options(/*estimate_scale=*/false));
  ASSERT_TRUE(result.success) << result.reason;
  EXPECT_EQ(result.scale, 1.0);
  EXPECT_EQ(result.scale_relative_std, 0.0);
  const Errors e = Compare(result, scenario);
  EXPECT_LT(e.gravity_deg, 1.0);
  EXPECT_LT(e.gyro_bias, 2e-3);
  EXPECT_LT(e.accel_bias, 0.05);
  EXPECT_LT(e.velocity, 0.05);
  EXPECT_GT(result.gravity_std_deg, 0.0);
}

// Visual poses with 5 mm / 2 mrad of noise, keyframes 50 ms apart at first (as a tracker makes
// them at the start): treating the poses as exact, the short intervals dominate and the noise
// biases gravity; with pose_*_sigma the covariance accounts for it.
TEST(InitializeInertial, PoseNoiseInflationKeepsNoisyVisualPosesFromBiasingGravity) {
  test::InertialScenarioOptions o = Scenario(1.0, true);
  o.keyframe_period = 0.05;
  InertialScenario scenario = test::MakeInertialScenario(o);
  std::mt19937 rng(3);
  std::normal_distribution<double> position(0.0, 0.005), angle(0.0, 0.002);
  for (frontend::InertialInitKeyframe& kf : scenario.keyframes) {
    const Eigen::Vector3d dp(position(rng), position(rng), position(rng));
    const Eigen::Vector3d dr(angle(rng), angle(rng), angle(rng));
    kf.world_from_body = factors::SE3d(kf.world_from_body.rotation() * factors::SO3d::Exp(dr),
                                       kf.world_from_body.translation() + dp);
  }
  const Errors exact = Compare(InitializeInertial(scenario.keyframes, Options(false)), scenario);
  InertialInitializerOptions inflated = Options(false);
  inflated.pose_position_sigma = 0.005;
  inflated.pose_rotation_sigma = 0.002;
  const InertialInitialization result = InitializeInertial(scenario.keyframes, inflated);
  ASSERT_TRUE(result.success) << result.reason;
  const Errors e = Compare(result, scenario);
  EXPECT_LT(e.gravity_deg, 1.0);
  EXPECT_LT(e.gravity_deg, 0.5 * exact.gravity_deg);
}

// The preintegrations are linearised at zero bias; a larger true accelerometer bias than the
// re-integration threshold (0.1 m/s^2) makes the initialiser re-integrate and still converge.
TEST(InitializeInertial, ReintegratesWhenTheBiasMovesFar) {
  InertialScenarioOptions scenario_options = Scenario(1.0, false);
  scenario_options.bias.accel = Vector3d(0.15, -0.1, 0.12);
  scenario_options.bias.gyro = Vector3d(0.02, -0.01, 0.015);
  scenario_options.duration = 4.0;
  const InertialScenario scenario = test::MakeInertialScenario(scenario_options);
  InertialInitializerOptions options = Options(false);
  options.accel_bias_prior_sigma = 1.0;
  const InertialInitialization result = InitializeInertial(scenario.keyframes, options);
  ASSERT_TRUE(result.success) << result.reason;
  EXPECT_GE(result.reintegrations, 1);
  const Errors e = Compare(result, scenario);
  EXPECT_LT(e.gravity_deg, 0.5);
  EXPECT_LT(e.gyro_bias, 5e-4);
  EXPECT_LT(e.accel_bias, 0.02);
}

TEST(InitializeInertial, RefusesConstantVelocityInMono) {
  InertialScenarioOptions scenario_options = Scenario(2.0, false);
  scenario_options.constant_velocity = true;
  const InertialScenario scenario = test::MakeInertialScenario(scenario_options);
  const InertialInitialization result = InitializeInertial(scenario.keyframes, Options(true));
  std::cout << "noise-free: " << result.ToString() << "\n";
  EXPECT_FALSE(result.success);
  EXPECT_NE(result.reason.find("not observable"), std::string::npos) << result.reason;
  // The same window at EuRoC noise.
  scenario_options.noisy = true;
  const InertialInitialization noisy =
      InitializeInertial(test::MakeInertialScenario(scenario_options).keyframes, Options(true));
  std::cout << "noisy: " << noisy.ToString() << "\n";
  EXPECT_FALSE(noisy.success);
  EXPECT_NE(noisy.reason.find("not observable"), std::string::npos) << noisy.reason;
}

// A 1 cm figure-8 on the straight line: the linear alignment has full rank, but the scale's
// standard deviation from H^-1 is far above max_scale_relative_std.
TEST(InitializeInertial, RefusesAWeaklyExcitedWindowOnTheScaleStd) {
  InertialScenarioOptions scenario_options = Scenario(2.0, true);
  scenario_options.constant_velocity = true;
  scenario_options.wiggle = 0.01;
  const InertialScenario scenario = test::MakeInertialScenario(scenario_options);
  const InertialInitialization result = InitializeInertial(scenario.keyframes, Options(true));
  std::cout << result.ToString() << "\n";
  EXPECT_FALSE(result.success);
  EXPECT_NE(result.reason.find("scale not observable enough"), std::string::npos) << result.reason;
  EXPECT_GT(result.scale_relative_std, 0.02);
  // The estimates are still reported, for the caller's information.
  EXPECT_EQ(result.velocities.size(), scenario.keyframes.size());
  // A 10 cm figure-8 is enough.
  scenario_options.wiggle = 0.1;
  const InertialScenario excited = test::MakeInertialScenario(scenario_options);
  const InertialInitialization accepted = InitializeInertial(excited.keyframes, Options(true));
  ASSERT_TRUE(accepted.success) << accepted.reason;
  const Errors e = Compare(accepted, excited);
  EXPECT_LT(e.scale_relative, 4.0 * accepted.scale_relative_std);
}

// The thresholds are applied as documented: the same good window refused when they are tighter
// than its standard deviations.
TEST(InitializeInertial, AppliesTheObservabilityThresholds) {
  const InertialScenario scenario = test::MakeInertialScenario(Scenario(2.0, true));
  InertialInitializerOptions options = Options(true);
  const InertialInitialization good = InitializeInertial(scenario.keyframes, options);
  ASSERT_TRUE(good.success) << good.reason;
  options.max_scale_relative_std = 0.5 * good.scale_relative_std;
  InertialInitialization result = InitializeInertial(scenario.keyframes, options);
  EXPECT_NE(result.reason.find("scale not observable enough"), std::string::npos) << result.reason;
  EXPECT_EQ(result.scale, good.scale);
  options = Options(true);
  options.max_gravity_std_deg = 0.5 * good.gravity_std_deg;
  result = InitializeInertial(scenario.keyframes, options);
  EXPECT_NE(result.reason.find("gravity not observable enough"), std::string::npos)
      << result.reason;
}

TEST(InitializeInertial, RefusesBadInputWithAReason) {
  const InertialScenario scenario = test::MakeInertialScenario(Scenario(1.0, false));
  const InertialInitializerOptions options = Options(true);
  const auto expect_refused = [&](const std::vector<InertialInitKeyframe>& keyframes,
                                  const std::string& what) {
    InertialInitialization result;
    EXPECT_NO_THROW(result = InitializeInertial(keyframes, options));
    EXPECT_FALSE(result.success);
    EXPECT_NE(result.reason.find(what), std::string::npos) << result.reason;
  };
  expect_refused({}, "too few keyframes");
  expect_refused({scenario.keyframes.begin(), scenario.keyframes.begin() + 5}, "too few keyframes");
  std::vector<InertialInitKeyframe> keyframes = scenario.keyframes;
  keyframes[4].preintegration = nullptr;
  expect_refused(keyframes, "keyframe 4: no preintegration");
  keyframes = scenario.keyframes;
  keyframes[3].world_from_body.translation().y() = std::numeric_limits<double>::infinity();
  expect_refused(keyframes, "keyframe 3: world_from_body is not finite");
  keyframes = scenario.keyframes;
  keyframes[2].world_from_body = SE3d(Eigen::Quaterniond(std::nan(""), 0, 0, 0), Vector3d::Zero());
  expect_refused(keyframes, "keyframe 2: world_from_body is not finite");
  keyframes = scenario.keyframes;
  std::swap(keyframes[5], keyframes[6]);
  expect_refused(keyframes, "keyframe 6: timestamp");
  keyframes = scenario.keyframes;
  std::swap(keyframes[5].preintegration, keyframes[6].preintegration);
  expect_refused(keyframes, "keyframe 5: the preintegration covers");
  keyframes = scenario.keyframes;
  keyframes[7].preintegration = std::make_shared<factors::ImuPreintegration>();
  expect_refused(keyframes, "keyframe 7: the preintegration holds no samples");
  InertialInitializerOptions long_window = options;
  long_window.min_duration = 10.0;
  InertialInitialization result;
  EXPECT_NO_THROW(result = InitializeInertial(scenario.keyframes, long_window));
  EXPECT_NE(result.reason.find("too short"), std::string::npos) << result.reason;
}

TEST(InitializeInertial, BadOptionsThrowNamingTheField) {
  const auto expect_throw = [](const InertialInitializerOptions& options,
                               const std::string& field) {
    try {
      options.Check();
      ADD_FAILURE() << "no exception for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("InertialInitializerOptions." + field),
                std::string::npos)
          << e.what();
    }
  };
  EXPECT_NO_THROW(InertialInitializerOptions().Check());
  InertialInitializerOptions o;
  o.gravity_magnitude = 0.0;
  expect_throw(o, "gravity_magnitude");
  o = {};
  o.gyro_bias_prior_sigma = -1.0;
  expect_throw(o, "gyro_bias_prior_sigma");
  o = {};
  o.accel_bias_prior_sigma = std::numeric_limits<double>::quiet_NaN();
  expect_throw(o, "accel_bias_prior_sigma");
  o = {};
  o.prior_bias.accel.x() = std::numeric_limits<double>::infinity();
  expect_throw(o, "prior_bias");
  o = {};
  o.min_keyframes = 3;
  expect_throw(o, "min_keyframes");
  o = {};
  o.min_duration = -1.0;
  expect_throw(o, "min_duration");
  o = {};
  o.max_scale_relative_std = 0.0;
  expect_throw(o, "max_scale_relative_std");
  o = {};
  o.max_gravity_std_deg = 0.0;
  expect_throw(o, "max_gravity_std_deg");
  o = {};
  o.max_iterations = 0;
  expect_throw(o, "max_iterations");
  o = {};
  o.max_iterations = 0;
  EXPECT_THROW(InitializeInertial({}, o), std::invalid_argument);
}

// ---- static initialisation ----

// IMU samples of a body at rest with rotation world_from_body over [0, duration].
std::vector<ImuMeasurement> AtRest(const SO3d& world_from_body, double duration,
                                   const ImuBias& bias, bool noisy) {
  const int n = static_cast<int>(duration / 0.1) + 4;
  const sim::SE3Spline spline(0.0, 0.1, std::vector<SO3d>(n, world_from_body),
                              std::vector<Vector3d>(n, Vector3d(1, 2, 3)));
  sim::ImuSynthesisOptions synthesis;
  synthesis.add_noise = noisy;
  synthesis.initial_bias = bias;
  std::vector<ImuMeasurement> samples;
  for (const sim::ImuSample& s : sim::SynthesizeImu(spline, synthesis)) {
    samples.push_back({spline.TimeFromNs(s.timestamp_ns), s.gyro, s.accel});
  }
  return samples;
}

// The body's up direction in the body frame, R_WB^T (0, 0, 1).
Vector3d BodyUp(const SO3d& world_from_body) {
  return world_from_body.Inverse() * Vector3d::UnitZ();
}

TEST(InitializeStatic, AtRestRecoversGravityAndGyroBias) {
  // EuRoC-like: body +x up, then tilted and turned.
  const SO3d world_from_body =
      SO3d::Exp(Vector3d(0.1, -0.15, 0.8)) * SO3d::Exp(Vector3d(0.0, -M_PI / 2, 0.0));
  ImuBias bias;
  bias.gyro = IssueBias().gyro;
  StaticInitializerOptions options;
  options.window = 2.0;  // gyro noise 2.4e-3 rad/s per sample: ~1.7e-4 per axis over 2 s
  const StaticInitialization result =
      InitializeStatic(AtRest(world_from_body, 3.0, bias, true), options);
  ASSERT_TRUE(result.at_rest) << result.reason;
  const double gravity_error =
      test::AngleDeg(BodyUp(result.world_from_body), BodyUp(world_from_body));
  std::cout << "static: gravity error " << gravity_error << " deg, gyro bias error "
            << (result.bias.gyro - bias.gyro).norm() << " rad/s, accel std " << result.accel_std
            << ", gyro std " << result.gyro_std << ", " << result.num_samples << " samples\n";
  EXPECT_LT(gravity_error, 0.1);
  EXPECT_LT((result.bias.gyro - bias.gyro).norm(), 5e-4);
  EXPECT_EQ(result.bias.accel, Vector3d::Zero());
  EXPECT_EQ(result.num_samples, 401);  // 2 s at 200 Hz, both ends
  // Levelled: the body's up maps to world +z.
  EXPECT_LT(
      test::AngleDeg(result.world_from_body * BodyUp(result.world_from_body), Vector3d::UnitZ()),
      1e-9);
}

// A horizontal accelerometer bias b tilts the estimate by atan(|b| / g), the documented limit.
TEST(InitializeStatic, HorizontalAccelBiasTiltsTheEstimateByItsRatioToGravity) {
  const SO3d world_from_body = SO3d::Exp(Vector3d(0.2, 0.1, 0.4));
  ImuBias bias;
  bias.accel = world_from_body.Inverse() * Vector3d(0.08, 0.06, 0.0);  // horizontal, |b| = 0.1
  const StaticInitialization result =
      InitializeStatic(AtRest(world_from_body, 1.5, bias, false), StaticInitializerOptions());
  ASSERT_TRUE(result.at_rest) << result.reason;
  EXPECT_NEAR(test::AngleDeg(BodyUp(result.world_from_body), BodyUp(world_from_body)),
              std::atan2(0.1, kGravity) * 180.0 / M_PI, 1e-6);
}

TEST(InitializeStatic, RefusesAMovingWindowAndBadSamples) {
  StaticInitializerOptions options;
  InertialScenarioOptions moving;
  moving.duration = 2.0;
  const InertialScenario scenario = test::MakeInertialScenario(moving);
  StaticInitialization result = InitializeStatic(scenario.imu, options);
  EXPECT_FALSE(result.at_rest);
  EXPECT_NE(result.reason.find("moving: accel std"), std::string::npos) << result.reason;
  EXPECT_GT(result.accel_std, options.max_accel_std);

  std::vector<ImuMeasurement> rest = AtRest(SO3d(), 2.0, ImuBias(), true);
  EXPECT_TRUE(InitializeStatic(rest, options).at_rest);
  // Rotating slowly: the gyro alone shows it.
  std::vector<ImuMeasurement> turning = rest;
  for (ImuMeasurement& s : turning) s.gyro.z() += 0.05 * std::sin(4.0 * s.timestamp);
  result = InitializeStatic(turning, options);
  EXPECT_FALSE(result.at_rest);
  EXPECT_NE(result.reason.find("gyro std"), std::string::npos) << result.reason;

  result = InitializeStatic({rest.begin(), rest.begin() + 100}, options);  // 0.5 s
  EXPECT_NE(result.reason.find("too few samples"), std::string::npos) << result.reason;
  EXPECT_NE(InitializeStatic({}, options).reason.find("no samples"), std::string::npos);
  std::vector<ImuMeasurement> bad = rest;
  bad[bad.size() - 10].accel.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(InitializeStatic(bad, options).reason.find("is not finite"), std::string::npos);
  bad = rest;
  std::swap(bad[bad.size() - 5], bad[bad.size() - 6]);
  EXPECT_NE(InitializeStatic(bad, options).reason.find("does not follow"), std::string::npos);
  // Free fall (or samples in g instead of m/s^2) is not rest.
  bad = rest;
  for (ImuMeasurement& s : bad) s.accel /= kGravity;
  EXPECT_NE(InitializeStatic(bad, options).reason.find("mean accel magnitude"), std::string::npos);
}

TEST(InitializeStatic, BadOptionsThrowNamingTheField) {
  const auto expect_throw = [](const StaticInitializerOptions& options, const std::string& field) {
    try {
      InitializeStatic({}, options);
      ADD_FAILURE() << "no exception for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("StaticInitializerOptions." + field), std::string::npos)
          << e.what();
    }
  };
  StaticInitializerOptions o;
  o.window = 0.0;
  expect_throw(o, "window");
  o = {};
  o.max_accel_std = -1.0;
  expect_throw(o, "max_accel_std");
  o = {};
  o.max_gyro_std = std::numeric_limits<double>::quiet_NaN();
  expect_throw(o, "max_gyro_std");
  o = {};
  o.gravity_magnitude = 0.0;
  expect_throw(o, "gravity_magnitude");
  o = {};
  o.gravity_magnitude_tolerance = 0.0;
  expect_throw(o, "gravity_magnitude_tolerance");
  o = {};
  o.min_samples = 1;
  expect_throw(o, "min_samples");
}

}  // namespace
}  // namespace cairn::frontend
