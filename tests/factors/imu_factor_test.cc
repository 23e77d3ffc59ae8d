#include "cairn/factors/imu_factor.h"
#include "cairn/factors/imu_gravity_factor.h"

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/factors/pose_manifold.h"
#include "cairn/factors/sqrt_information.h"
#include "common/jacobian_check.h"

namespace cairn::factors {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Vector15 = Eigen::Matrix<double, 15, 1>;

std::vector<double> ToVector(const Vector3d& v) { return {v.x(), v.y(), v.z()}; }
std::vector<double> ToVector(const ImuBias& b) {
  return {b.gyro.x(), b.gyro.y(), b.gyro.z(), b.accel.x(), b.accel.y(), b.accel.z()};
}

test::ParameterBlocks Parameters(const NavState& i, const ImuBias& bi, const NavState& j,
                                 const ImuBias& bj) {
  return {test::ToVector(i.world_from_body), ToVector(i.velocity), ToVector(bi),
          test::ToVector(j.world_from_body), ToVector(j.velocity), ToVector(bj)};
}

Vector15 Residual(const ceres::CostFunction& cost, const test::ParameterBlocks& params) {
  std::vector<const double*> ptrs;
  for (const auto& p : params) ptrs.push_back(p.data());
  Vector15 r;
  EXPECT_TRUE(cost.Evaluate(ptrs.data(), r.data(), nullptr));
  return r;
}

// A smooth analytic trajectory: R(t) = R0 Exp(alpha(t)), p(t), in a z-up world.
struct Trajectory {
  SO3d R0 = SO3d::Exp(Vector3d(0.2, -0.1, 0.4));
  Vector3d Alpha(double t) const {
    return {0.3 * std::sin(0.7 * t), 0.2 * std::cos(0.9 * t) - 0.2,
            0.5 * t + 0.1 * std::sin(1.3 * t)};
  }
  Vector3d AlphaDot(double t) const {
    return {0.21 * std::cos(0.7 * t), -0.18 * std::sin(0.9 * t), 0.5 + 0.13 * std::cos(1.3 * t)};
  }
  Vector3d Position(double t) const {
    return {2.0 * std::sin(0.5 * t), std::cos(0.4 * t), 0.3 * t * t};
  }
  Vector3d Velocity(double t) const {
    return {std::cos(0.5 * t), -0.4 * std::sin(0.4 * t), 0.6 * t};
  }
  Vector3d Acceleration(double t) const {
    return {-0.5 * std::sin(0.5 * t), -0.16 * std::cos(0.4 * t), 0.6};
  }
  SO3d Rotation(double t) const { return R0 * SO3d::Exp(Alpha(t)); }
  NavState State(double t) const {
    NavState s;
    s.world_from_body = SE3d(Rotation(t), Position(t));
    s.velocity = Velocity(t);
    return s;
  }
  // Body rate (d/dt Exp(alpha) = Exp(alpha) hat(Jr(alpha) alpha_dot)) and specific force.
  Vector3d Gyro(double t) const { return SO3d::RightJacobian(Alpha(t)) * AlphaDot(t); }
  Vector3d Accel(double t, const Vector3d& g) const {
    return Rotation(t).Inverse() * (Acceleration(t) - g);
  }
};

// A random preintegration of n samples (dt = 0.01) with a random linearisation bias.
ImuPreintegration RandomPreintegration(std::mt19937& rng, int n) {
  ImuBias bias;
  bias.gyro = test::RandomVector3(rng, 0.05);
  bias.accel = test::RandomVector3(rng, 0.3);
  ImuPreintegration p(ImuNoise(), bias);
  const Vector3d w0 = test::RandomVector3(rng, 1.0), w1 = test::RandomVector3(rng, 1.0);
  const Vector3d a0 = test::RandomVector3(rng, 5.0) + Vector3d(0, 0, 9.81);
  const Vector3d a1 = test::RandomVector3(rng, 3.0);
  for (int k = 0; k < n; ++k) {
    const double s = static_cast<double>(k) / n;
    p.Integrate(0.01 * k, 0.01 * (k + 1), w0 + s * w1, a0 + std::sin(3.0 * s) * a1);
  }
  return p;
}

struct RandomCase {
  ImuPreintegration preintegration;
  test::ParameterBlocks parameters;
};

// States near the prediction (so that r_R stays well inside the ball |r_R| < pi), biases away
// from the linearisation point so that every bias-correction term is exercised.
RandomCase MakeRandomCase(std::mt19937& rng) {
  ImuPreintegration p = RandomPreintegration(rng, 5 + static_cast<int>(rng() % 40));
  NavState i;
  i.world_from_body = test::RandomPose(rng, 3.0);
  i.velocity = test::RandomVector3(rng, 2.0);
  ImuBias bi;
  bi.gyro = p.linearization_bias().gyro + test::RandomVector3(rng, 0.3);
  bi.accel = p.linearization_bias().accel + test::RandomVector3(rng, 0.5);
  NavState j = p.Predict(i, bi, DefaultGravity());
  j.world_from_body = SE3d(j.world_from_body.rotation() * test::RandomRotation(rng, 1.0),
                           j.world_from_body.translation() + test::RandomVector3(rng, 0.5));
  j.velocity += test::RandomVector3(rng, 0.5);
  ImuBias bj;
  bj.gyro = bi.gyro + test::RandomVector3(rng, 0.01);
  bj.accel = bi.accel + test::RandomVector3(rng, 0.1);
  return {p, Parameters(i, bi, j, bj)};
}

const SE3Manifold kSE3;
const std::vector<const ceres::Manifold*> kManifolds = {&kSE3, nullptr, nullptr,
                                                        &kSE3, nullptr, nullptr};

TEST(ImuFactor, ResidualIsZeroForPredictedStates) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 5, trial " << trial);
    const ImuPreintegration p = RandomPreintegration(rng, 30);
    NavState i;
    i.world_from_body = test::RandomPose(rng);
    i.velocity = test::RandomVector3(rng, 2.0);
    // At the linearisation bias, and away from it (Predict applies the same first-order
    // correction as the residual).
    ImuBias b = p.linearization_bias();
    const Vector3d g(0.1, -0.2, -9.79);
    EXPECT_LT(Residual(ImuCostFunction(p, g), Parameters(i, b, p.Predict(i, g), b)).norm(), 1e-12);
    b.gyro += test::RandomVector3(rng, 0.02);
    b.accel += test::RandomVector3(rng, 0.2);
    const test::ParameterBlocks params = Parameters(i, b, p.Predict(i, b, g), b);
    EXPECT_LT(Residual(ImuCostFunction(p, g), params).norm(), 1e-12);
    EXPECT_LT(Residual(*ImuFactor::Create(p, g), params).norm(), 1e-12);
  }
}

// IMU samples synthesised from an analytic trajectory (with a true bias), preintegrated at a
// nearby linearisation bias: the residual at the true states and bias is the discretisation and
// second-order bias-correction error only.
TEST(ImuFactor, ResidualIsSmallForTheTrueTrajectory) {
  const Trajectory traj;
  const Vector3d g = DefaultGravity();
  ImuBias true_bias;
  true_bias.gyro = Vector3d(0.01, -0.02, 0.015);
  true_bias.accel = Vector3d(0.1, -0.05, 0.2);
  ImuBias lin_bias = true_bias;
  lin_bias.gyro += Vector3d(1e-3, -1e-3, 2e-3);
  lin_bias.accel += Vector3d(-0.02, 0.03, 0.01);
  const double t_i = 0.3, dt = 1e-3;
  const int n = 1000;
  ImuPreintegration p(ImuNoise(), lin_bias);
  for (int k = 0; k <= n; ++k) {
    const double t = t_i + k * dt;
    p.AddMeasurement(t, traj.Gyro(t) + true_bias.gyro, traj.Accel(t, g) + true_bias.accel);
  }
  const double t_j = p.end_time();
  const test::ParameterBlocks truth =
      Parameters(traj.State(t_i), true_bias, traj.State(t_j), true_bias);
  const Vector15 r = Residual(ImuCostFunction(p, g), truth);
  // Discretisation at 1 kHz: ~1e-7; second-order bias terms ~ |a| T^2 |d_bg|^2 ~ 1e-5.
  EXPECT_LT(r.head<3>().norm(), 1e-5) << r.transpose();
  EXPECT_LT(r.segment<3>(3).norm(), 1e-4) << r.transpose();
  EXPECT_LT(r.segment<3>(6).norm(), 1e-4) << r.transpose();
  EXPECT_EQ(r.tail<6>().norm(), 0.0);
  // Without the bias correction (bias_i at the linearisation point) the residual is ~|d_ba| T.
  const test::ParameterBlocks uncorrected =
      Parameters(traj.State(t_i), lin_bias, traj.State(t_j), lin_bias);
  EXPECT_GT(Residual(ImuCostFunction(p, g), uncorrected).segment<3>(3).norm(), 1e-2);
  // The whitened residual of the truth is of the order of the noise (chi^2 of 15 dof).
  EXPECT_LT(Residual(*MakeImuFactor(p, g), truth).squaredNorm(), 50.0);
}

TEST(ImuFactor, AnalyticJacobiansPassGradientCheck) {
  std::mt19937 rng(42);
  for (int trial = 0; trial < 100; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 42, trial " << trial);
    const RandomCase c = MakeRandomCase(rng);
    EXPECT_GRADIENT_CHECK(ImuCostFunction(c.preintegration), kManifolds, c.parameters, 1e-6);
    EXPECT_GRADIENT_CHECK(*MakeImuFactor(c.preintegration), kManifolds, c.parameters, 1e-6);
  }
}

TEST(ImuFactor, AnalyticAgreesWithAutoDiff) {
  std::mt19937 rng(43);
  for (int trial = 0; trial < 100; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 43, trial " << trial);
    const RandomCase c = MakeRandomCase(rng);
    const ImuCostFunction analytic(c.preintegration);
    const std::unique_ptr<ceres::CostFunction> autodiff = ImuFactor::Create(c.preintegration);
    EXPECT_COST_FUNCTIONS_AGREE(analytic, *autodiff, kManifolds, c.parameters, 1e-9);
    const auto analytic_w = MakeImuFactor(c.preintegration);
    const auto autodiff_w = MakeImuFactorAutoDiff(c.preintegration);
    EXPECT_COST_FUNCTIONS_AGREE(*analytic_w, *autodiff_w, kManifolds, c.parameters, 1e-9);
  }
}

// ImuGravityFactor: at tilt 0 it is MakeImuFactor at the reference gravity; at a tilt it is
// MakeImuFactor at TiltedGravity; its Jacobians (the tilt block included) pass the check.
TEST(ImuGravityFactor, EqualsTheImuFactorAtTheTiltedGravity) {
  std::mt19937 rng(44);
  const Vector3d g0(0.3, -0.2, -9.80);
  for (int trial = 0; trial < 50; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 44, trial " << trial);
    RandomCase c = MakeRandomCase(rng);
    const std::vector<double> tilt = {test::RandomVector3(rng, 0.02).x(),
                                      test::RandomVector3(rng, 0.02).y()};
    test::ParameterBlocks with_tilt = c.parameters;
    with_tilt.push_back({0.0, 0.0});
    EXPECT_LT((Residual(*MakeImuGravityFactor(c.preintegration, g0), with_tilt) -
               Residual(*MakeImuFactor(c.preintegration, g0), c.parameters))
                  .norm(),
              1e-9);
    with_tilt.back() = tilt;
    const Vector3d g = TiltedGravity(g0, tilt.data());
    EXPECT_NEAR(g.norm(), g0.norm(), 1e-12);
    EXPECT_NEAR(std::acos(g.normalized().dot(g0.normalized())), std::hypot(tilt[0], tilt[1]), 1e-9);
    EXPECT_LT((Residual(*MakeImuGravityFactor(c.preintegration, g0), with_tilt) -
               Residual(*MakeImuFactor(c.preintegration, g), c.parameters))
                  .norm(),
              1e-9);
    std::vector<const ceres::Manifold*> manifolds = kManifolds;
    manifolds.push_back(nullptr);
    EXPECT_GRADIENT_CHECK(*MakeImuGravityFactor(c.preintegration, g0), manifolds, with_tilt, 1e-6);
  }
  EXPECT_THROW(GravityReferenceRotation(Vector3d::Zero()), std::invalid_argument);
  EXPECT_LT((GravityReferenceRotation(Vector3d(0, 0, -9.81)).Log()).norm(), 1e-12);
}

TEST(ImuFactor, CovarianceIsBlockDiagonalWithBiasRandomWalk) {
  std::mt19937 rng(1);
  const ImuPreintegration p = RandomPreintegration(rng, 50);
  const Eigen::Matrix<double, 15, 15> cov = ImuFactorCovariance(p);
  EXPECT_TRUE((cov.topLeftCorner<9, 9>() == p.Covariance()));
  const ImuNoise& n = p.noise();
  EXPECT_DOUBLE_EQ(cov(9, 9), n.gyro_random_walk * n.gyro_random_walk * p.delta_t());
  EXPECT_DOUBLE_EQ(cov(14, 14), n.accel_random_walk * n.accel_random_walk * p.delta_t());
  EXPECT_EQ((cov.block<9, 6>(0, 9).norm()), 0.0);
  EXPECT_EQ((cov.block<3, 3>(9, 12).norm()), 0.0);
  // The whitened factor scales residual i by ~1/sigma_i.
  const auto whitened = MakeImuFactor(p);
  const auto& w = dynamic_cast<const SqrtInformationWeighted&>(*whitened);
  EXPECT_NEAR(w.sqrt_information()(14, 14) * std::sqrt(cov(14, 14)), 1.0, 1e-9);
}

TEST(ImuFactor, RejectsBadConstructionAndBadPoses) {
  const ImuPreintegration empty;
  EXPECT_THROW(ImuCostFunction{empty}, std::invalid_argument);
  EXPECT_THROW(MakeImuFactor(empty), std::invalid_argument);
  std::mt19937 rng(3);
  const ImuPreintegration p = RandomPreintegration(rng, 10);
  EXPECT_THROW(ImuCostFunction(p, Vector3d(0, 0, std::nan(""))), std::invalid_argument);
  RandomCase c = MakeRandomCase(rng);
  c.parameters[0] = {0, 0, 0, 0, 1, 2, 3};
  std::vector<const double*> ptrs;
  for (const auto& b : c.parameters) ptrs.push_back(b.data());
  Vector15 r;
  EXPECT_FALSE(ImuCostFunction(p).Evaluate(ptrs.data(), r.data(), nullptr));
}

}  // namespace
}  // namespace cairn::factors
