#include "cairn/factors/relative_pose_factors.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "cairn/factors/pose_manifold.h"
#include "common/jacobian_check.h"
#include "factors/pose_factor_test_utils.h"

namespace cairn::factors {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix7d = Eigen::Matrix<double, 7, 7>;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Vector7d = Eigen::Matrix<double, 7, 1>;

constexpr double kPi = 3.14159265358979323846;
constexpr int kNumRandomStates = 120;
constexpr double kGradientPrecision = 1e-6;
constexpr double kAgreeTolerance = 1e-9;

using pose_test::Residuals;

SO3d RotZ(double angle) { return SO3d::Exp(Eigen::Vector3d(0.0, 0.0, angle)); }

// A measurement noise with rotation angle in the trial's regime (pose_factor_test_utils.h).
SE3d RandomNoise(std::mt19937& rng, int trial) {
  return {pose_test::RandomErrorRotation(rng, trial),
          pose_test::IsExactTrial(trial) ? Eigen::Vector3d::Zero() : test::RandomVector3(rng, 1.0)};
}

// ---- Relative SE(3)
// ------------------------------------------------------------------------------

TEST(RelativeSE3, NominalValuesByHand) {
  // T_i = I, T_j = (Rz(90 deg), [1, 2, 3]), Z = (I, [1, 0, 0]):
  // E = Z^-1 T_j = (Rz(90 deg), [0, 2, 3]) -> r = [0, 2, 3, 0, 0, pi/2].
  const SE3d Z(SO3d(), Eigen::Vector3d(1, 0, 0));
  const test::ParameterBlocks params = {test::ToVector(SE3d()),
                                        test::ToVector(SE3d(RotZ(kPi / 2), {1, 2, 3}))};
  Vector6d expected;
  expected << 0, 2, 3, 0, 0, kPi / 2;
  const RelativeSE3CostFunction analytic(Z);
  const auto autodiff = RelativeSE3Factor::Create(Z);
  EXPECT_TRUE(Residuals(analytic, params).isApprox(expected, 1e-12));
  EXPECT_TRUE(Residuals(*autodiff, params).isApprox(expected, 1e-12));

  // T_i = (Rz(90 deg), [1, 0, 0]), T_j = (Rz(90 deg), [1, 1, 0]), Z = I:
  // T_i^-1 T_j = (I, Rz(-90 deg) [0, 1, 0]) = (I, [1, 0, 0]).
  const test::ParameterBlocks params2 = {test::ToVector(SE3d(RotZ(kPi / 2), {1, 0, 0})),
                                         test::ToVector(SE3d(RotZ(kPi / 2), {1, 1, 0}))};
  Vector6d expected2;
  expected2 << 1, 0, 0, 0, 0, 0;
  EXPECT_LT((Residuals(RelativeSE3CostFunction(SE3d()), params2) - expected2).norm(), 1e-12);

  // The measurement met exactly gives zero.
  std::mt19937 rng(5);
  const SE3d Ti = test::RandomPose(rng), Tj = test::RandomPose(rng);
  EXPECT_LT(Residuals(RelativeSE3CostFunction(Ti.Inverse() * Tj),
                      {test::ToVector(Ti), test::ToVector(Tj)})
                .norm(),
            1e-12);
}

TEST(RelativeSE3, GradientCheckAndAutodiffAgreeAtRandomStates) {
  const SE3Manifold manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&manifold, &manifold};
  std::mt19937 rng(101);
  for (int trial = 0; trial < kNumRandomStates; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 101, trial " << trial);
    const SE3d Ti = test::RandomPose(rng), Tj = test::RandomPose(rng);
    const SE3d Z = Ti.Inverse() * Tj * RandomNoise(rng, trial);
    const test::ParameterBlocks params = {test::ToVector(Ti), test::ToVector(Tj)};
    const RelativeSE3CostFunction analytic(Z);
    const auto autodiff = RelativeSE3Factor::Create(Z);
    EXPECT_GRADIENT_CHECK(analytic, manifolds, params, kGradientPrecision);
    EXPECT_COST_FUNCTIONS_AGREE(analytic, *autodiff, manifolds, params, kAgreeTolerance);
  }
}

TEST(RelativeSE3, WhitenedFactoriesApplySqrtInformation) {
  std::mt19937 rng(7);
  const SE3d Ti = test::RandomPose(rng), Tj = test::RandomPose(rng);
  const SE3d Z = Ti.Inverse() * Tj * RandomNoise(rng, 50);
  const test::ParameterBlocks params = {test::ToVector(Ti), test::ToVector(Tj)};
  Vector6d sigmas;
  sigmas << 0.1, 0.2, 0.3, 0.01, 0.02, 0.03;
  const Matrix6d covariance = sigmas.cwiseAbs2().asDiagonal();
  const Matrix6d information = covariance.inverse();
  const Eigen::VectorXd raw = Residuals(RelativeSE3CostFunction(Z), params);
  const Eigen::VectorXd expected = raw.cwiseQuotient(sigmas);
  const auto from_information = RelativeSE3CostWithInformation(Z, information);
  const auto from_covariance = RelativeSE3CostWithCovariance(Z, covariance);
  EXPECT_LT((Residuals(*from_information, params) - expected).norm(), 1e-9);
  EXPECT_LT((Residuals(*from_covariance, params) - expected).norm(), 1e-9);
  const SE3Manifold manifold;
  EXPECT_GRADIENT_CHECK(*from_information,
                        (std::vector<const ceres::Manifold*>{&manifold, &manifold}), params,
                        kGradientPrecision);
}

TEST(RelativeSE3, BadInputThrowsOrFails) {
  Matrix6d not_pd = Matrix6d::Identity();
  not_pd(2, 2) = -1.0;
  EXPECT_THROW(RelativeSE3CostWithInformation(SE3d(), not_pd), std::invalid_argument);
  EXPECT_THROW(RelativeSE3CostWithCovariance(SE3d(), Matrix6d::Zero()), std::invalid_argument);
  Matrix6d asymmetric = Matrix6d::Identity();
  asymmetric(0, 1) = 0.5;
  EXPECT_THROW(RelativeSE3CostWithInformation(SE3d(), asymmetric), std::invalid_argument);
  const SE3d nan_pose(SO3d(), Eigen::Vector3d(std::nan(""), 0, 0));
  EXPECT_THROW(RelativeSE3CostFunction{nan_pose}, std::invalid_argument);
  EXPECT_THROW(RelativeSE3Factor{nan_pose}, std::invalid_argument);
  // A zero quaternion in the state makes Evaluate fail instead of returning NaN.
  const std::vector<double> zero_q = {0, 0, 0, 0, 1, 2, 3};
  const std::vector<double> identity = test::ToVector(SE3d());
  const double* params[] = {zero_q.data(), identity.data()};
  double r[6];
  EXPECT_FALSE(RelativeSE3CostFunction(SE3d()).Evaluate(params, r, nullptr));
}

// ---- Relative Sim(3)
// -----------------------------------------------------------------------------

TEST(RelativeSim3, NominalValuesByHand) {
  // S_i = I, S_j = (2, Rz(90 deg), [1, 2, 3]), S_ij = (1, I, [1, 0, 0]):
  // E = S_ij^-1 S_j = (2, Rz(90 deg), [0, 2, 3]) -> r = [0, 2, 3, 0, 0, pi/2, log 2].
  const Sim3d Z(SO3d(), Eigen::Vector3d(1, 0, 0), 1.0);
  const test::ParameterBlocks params = {test::ToVector(Sim3d()),
                                        test::ToVector(Sim3d(RotZ(kPi / 2), {1, 2, 3}, 2.0))};
  Vector7d expected;
  expected << 0, 2, 3, 0, 0, kPi / 2, std::log(2.0);
  EXPECT_TRUE(Residuals(RelativeSim3CostFunction(Z), params).isApprox(expected, 1e-12));
  EXPECT_TRUE(Residuals(*RelativeSim3Factor::Create(Z), params).isApprox(expected, 1e-12));

  // S_i = (2, I, [1, 0, 0]), S_j = (4, I, [1, 2, 0]), S_ij = I:
  // S_i^-1 S_j = (2, I, [0, 2, 0] / 2) = (2, I, [0, 1, 0]) -> r = [0, 1, 0, 0, 0, 0, log 2].
  const test::ParameterBlocks params2 = {test::ToVector(Sim3d(SO3d(), {1, 0, 0}, 2.0)),
                                         test::ToVector(Sim3d(SO3d(), {1, 2, 0}, 4.0))};
  Vector7d expected2;
  expected2 << 0, 1, 0, 0, 0, 0, std::log(2.0);
  EXPECT_LT((Residuals(RelativeSim3CostFunction(Sim3d()), params2) - expected2).norm(), 1e-12);
}

TEST(RelativeSim3, GradientCheckAndAutodiffAgreeAtRandomStates) {
  const Sim3Manifold manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&manifold, &manifold};
  std::mt19937 rng(202);
  std::uniform_real_distribution<double> log_scale(-0.5, 0.5);
  for (int trial = 0; trial < kNumRandomStates; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 202, trial " << trial);
    const Sim3d Si = pose_test::RandomSim3(rng), Sj = pose_test::RandomSim3(rng);
    const SE3d rigid_noise = RandomNoise(rng, trial);
    const Sim3d noise(rigid_noise.rotation(), rigid_noise.translation(),
                      pose_test::IsExactTrial(trial) ? 1.0 : std::exp(log_scale(rng)));
    const Sim3d Z = Si.Inverse() * Sj * noise;
    const test::ParameterBlocks params = {test::ToVector(Si), test::ToVector(Sj)};
    const RelativeSim3CostFunction analytic(Z);
    const auto autodiff = RelativeSim3Factor::Create(Z);
    EXPECT_GRADIENT_CHECK(analytic, manifolds, params, kGradientPrecision);
    EXPECT_COST_FUNCTIONS_AGREE(analytic, *autodiff, manifolds, params, kAgreeTolerance);
  }
}

TEST(RelativeSim3, WhitenedFactoriesApplySqrtInformation) {
  std::mt19937 rng(8);
  const Sim3d Si = pose_test::RandomSim3(rng), Sj = pose_test::RandomSim3(rng);
  const Sim3d Z = Si.Inverse() * Sj * Sim3d(test::RandomRotation(rng, 0.3), {0.1, 0.2, 0.3}, 1.2);
  const test::ParameterBlocks params = {test::ToVector(Si), test::ToVector(Sj)};
  Vector7d sigmas;
  sigmas << 0.1, 0.2, 0.3, 0.01, 0.02, 0.03, 0.05;
  const Matrix7d covariance = sigmas.cwiseAbs2().asDiagonal();
  const Eigen::VectorXd expected =
      Residuals(RelativeSim3CostFunction(Z), params).cwiseQuotient(sigmas);
  EXPECT_LT(
      (Residuals(*RelativeSim3CostWithInformation(Z, covariance.inverse()), params) - expected)
          .norm(),
      1e-9);
  EXPECT_LT((Residuals(*RelativeSim3CostWithCovariance(Z, covariance), params) - expected).norm(),
            1e-9);
}

TEST(RelativeSim3, BadInputThrowsOrFails) {
  Matrix7d not_pd = Matrix7d::Identity();
  not_pd(6, 6) = 0.0;
  EXPECT_THROW(RelativeSim3CostWithInformation(Sim3d(), not_pd), std::invalid_argument);
  EXPECT_THROW(RelativeSim3CostWithCovariance(Sim3d(), -Matrix7d::Identity()),
               std::invalid_argument);
  const Sim3d negative_scale(SO3d(), Eigen::Vector3d::Zero(), -1.0);
  EXPECT_THROW(RelativeSim3CostFunction{negative_scale}, std::invalid_argument);
  EXPECT_THROW(RelativeSim3Factor{negative_scale}, std::invalid_argument);
  // A non-positive scale in the state makes Evaluate fail (analytic and autodiff).
  const std::vector<double> bad = {0, 0, 0, 1, 0, 0, 0, 0.0};
  const std::vector<double> identity = test::ToVector(Sim3d());
  const double* params[] = {identity.data(), bad.data()};
  double r[7];
  EXPECT_FALSE(RelativeSim3CostFunction(Sim3d()).Evaluate(params, r, nullptr));
  EXPECT_FALSE(RelativeSim3Factor::Create(Sim3d())->Evaluate(params, r, nullptr));
}

}  // namespace
}  // namespace cairn::factors
