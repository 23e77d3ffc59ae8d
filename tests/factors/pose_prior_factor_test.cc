#include "cairn/factors/pose_prior_factor.h"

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

Eigen::VectorXd Residuals(const ceres::CostFunction& cost, const std::vector<double>& x) {
  const double* params[] = {x.data()};
  Eigen::VectorXd r(cost.num_residuals());
  EXPECT_TRUE(cost.Evaluate(params, r.data(), nullptr));
  return r;
}

SO3d RotZ(double angle) { return SO3d::Exp(Eigen::Vector3d(0.0, 0.0, angle)); }

// ---- SE(3) prior
// ---------------------------------------------------------------------------------

TEST(SE3Prior, NominalValuesByHand) {
  // T0 = (Rz(90 deg), [1, 0, 0]), T = (Rz(90 deg + 0.3), [1, 2, 0]):
  // R0^T (t - t0) = Rz(-90 deg) [0, 2, 0] = [2, 0, 0]; Log(R0^T R) = [0, 0, 0.3].
  const SE3d prior(RotZ(kPi / 2), {1, 0, 0});
  const std::vector<double> x = test::ToVector(SE3d(RotZ(kPi / 2 + 0.3), {1, 2, 0}));
  Vector6d expected;
  expected << 2, 0, 0, 0, 0, 0.3;
  EXPECT_LT((Residuals(SE3PriorCostFunction(prior), x) - expected).norm(), 1e-12);
  EXPECT_LT((Residuals(*SE3PriorFactor::Create(prior), x) - expected).norm(), 1e-12);
  EXPECT_LT(Residuals(SE3PriorCostFunction(prior), test::ToVector(prior)).norm(), 1e-15);
}

TEST(SE3Prior, ChartAgreesWithSE3ManifoldToFirstOrder) {
  // r(T0 Exp(xi)) = xi + O(|xi|^2), and the tangent Jacobian at T0 is the identity.
  std::mt19937 rng(31);
  const SE3Manifold manifold;
  for (int trial = 0; trial < 20; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 31, trial " << trial);
    const SE3d prior = test::RandomPose(rng);
    const SE3PriorCostFunction cost(prior);
    Vector6d xi;
    xi << test::RandomVector3(rng, 1e-4), test::RandomVector3(rng, 1e-4);
    std::vector<double> x(7);
    const std::vector<double> x0 = test::ToVector(prior);
    manifold.Plus(x0.data(), xi.data(), x.data());
    EXPECT_LT((Residuals(cost, x) - xi).norm(), 1e-7);
    Eigen::VectorXd r;
    std::vector<Eigen::MatrixXd> J;
    ASSERT_TRUE(test::EvaluateTangent(cost, {&manifold}, {x0}, &r, &J));
    EXPECT_TRUE(J[0].isIdentity(1e-12)) << J[0];
  }
}

TEST(SE3Prior, GradientCheckAndAutodiffAgreeAtRandomStates) {
  const SE3Manifold manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&manifold};
  std::mt19937 rng(303);
  for (int trial = 0; trial < kNumRandomStates; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 303, trial " << trial);
    const SE3d prior = test::RandomPose(rng);
    const SE3d pose(prior.rotation() * pose_test::RandomErrorRotation(rng, trial),
                    prior.translation() + test::RandomVector3(rng, 1.0));
    const test::ParameterBlocks params = {test::ToVector(pose)};
    const SE3PriorCostFunction analytic(prior);
    const auto autodiff = SE3PriorFactor::Create(prior);
    EXPECT_GRADIENT_CHECK(analytic, manifolds, params, kGradientPrecision);
    EXPECT_COST_FUNCTIONS_AGREE(analytic, *autodiff, manifolds, params, kAgreeTolerance);
  }
}

TEST(SE3Prior, WhitenedFactoriesAndBadInput) {
  std::mt19937 rng(9);
  const SE3d prior = test::RandomPose(rng);
  const std::vector<double> x = test::ToVector(prior * SE3d::Exp(Vector6d::Constant(0.1)));
  Vector6d sigmas;
  sigmas << 0.1, 0.2, 0.3, 0.01, 0.02, 0.03;
  const Matrix6d covariance = sigmas.cwiseAbs2().asDiagonal();
  const Eigen::VectorXd expected = Residuals(SE3PriorCostFunction(prior), x).cwiseQuotient(sigmas);
  EXPECT_LT((Residuals(*SE3PriorCostWithCovariance(prior, covariance), x) - expected).norm(), 1e-9);
  EXPECT_LT(
      (Residuals(*SE3PriorCostWithInformation(prior, covariance.inverse()), x) - expected).norm(),
      1e-9);

  EXPECT_THROW(SE3PriorCostWithInformation(prior, -Matrix6d::Identity()), std::invalid_argument);
  EXPECT_THROW(SE3PriorCostWithCovariance(prior, Matrix6d::Zero()), std::invalid_argument);
  const SE3d nan_prior(SO3d(), Eigen::Vector3d(0, std::nan(""), 0));
  EXPECT_THROW(SE3PriorCostFunction{nan_prior}, std::invalid_argument);
  EXPECT_THROW(SE3PriorFactor{nan_prior}, std::invalid_argument);
}

// ---- Sim(3) prior
// --------------------------------------------------------------------------------

TEST(Sim3Prior, NominalValuesByHand) {
  // S0 = (2, Rz(90 deg), [1, 0, 0]), S = (4, Rz(90 deg + 0.3), [1, 2, 0]):
  // r = [Rz(-90 deg) [0, 2, 0] / 2; [0, 0, 0.3]; log 2] = [1, 0, 0, 0, 0, 0.3, log 2].
  const Sim3d prior(RotZ(kPi / 2), {1, 0, 0}, 2.0);
  const std::vector<double> x = test::ToVector(Sim3d(RotZ(kPi / 2 + 0.3), {1, 2, 0}, 4.0));
  Vector7d expected;
  expected << 1, 0, 0, 0, 0, 0.3, std::log(2.0);
  EXPECT_LT((Residuals(Sim3PriorCostFunction(prior), x) - expected).norm(), 1e-12);
  EXPECT_LT((Residuals(*Sim3PriorFactor::Create(prior), x) - expected).norm(), 1e-12);
}

TEST(Sim3Prior, ChartAgreesWithSim3ManifoldToFirstOrder) {
  std::mt19937 rng(41);
  const Sim3Manifold manifold;
  for (int trial = 0; trial < 20; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 41, trial " << trial);
    const Sim3d prior = test::RandomSim3(rng);
    const Sim3PriorCostFunction cost(prior);
    Vector7d xi;
    xi << test::RandomVector3(rng, 1e-4), test::RandomVector3(rng, 1e-4), 5e-5;
    std::vector<double> x(8);
    const std::vector<double> x0 = test::ToVector(prior);
    manifold.Plus(x0.data(), xi.data(), x.data());
    EXPECT_LT((Residuals(cost, x) - xi).norm(), 1e-7);
    Eigen::VectorXd r;
    std::vector<Eigen::MatrixXd> J;
    ASSERT_TRUE(test::EvaluateTangent(cost, {&manifold}, {x0}, &r, &J));
    EXPECT_TRUE(J[0].isIdentity(1e-12)) << J[0];
  }
}

TEST(Sim3Prior, GradientCheckAndAutodiffAgreeAtRandomStates) {
  const Sim3Manifold manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&manifold};
  std::mt19937 rng(404);
  for (int trial = 0; trial < kNumRandomStates; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 404, trial " << trial);
    const Sim3d prior = pose_test::RandomSim3(rng);
    const Sim3d pose(prior.rotation() * pose_test::RandomErrorRotation(rng, trial),
                     prior.translation() + test::RandomVector3(rng, 1.0),
                     pose_test::RandomScale(rng));
    const test::ParameterBlocks params = {test::ToVector(pose)};
    const Sim3PriorCostFunction analytic(prior);
    const auto autodiff = Sim3PriorFactor::Create(prior);
    EXPECT_GRADIENT_CHECK(analytic, manifolds, params, kGradientPrecision);
    EXPECT_COST_FUNCTIONS_AGREE(analytic, *autodiff, manifolds, params, kAgreeTolerance);
  }
}

TEST(Sim3Prior, WhitenedFactoriesAndBadInput) {
  std::mt19937 rng(10);
  const Sim3d prior = test::RandomSim3(rng);
  const std::vector<double> x = test::ToVector(Sim3d(
      prior.rotation(), prior.translation() + Eigen::Vector3d(0.1, 0, 0), 1.1 * prior.scale()));
  const Matrix7d covariance = Vector7d::Constant(0.04).asDiagonal();
  const Eigen::VectorXd expected = Residuals(Sim3PriorCostFunction(prior), x) / 0.2;
  EXPECT_LT((Residuals(*Sim3PriorCostWithCovariance(prior, covariance), x) - expected).norm(),
            1e-9);
  EXPECT_LT(
      (Residuals(*Sim3PriorCostWithInformation(prior, covariance.inverse()), x) - expected).norm(),
      1e-9);
  EXPECT_THROW(Sim3PriorCostWithInformation(prior, Matrix7d::Zero()), std::invalid_argument);
  const Sim3d zero_scale(SO3d(), Eigen::Vector3d::Zero(), 0.0);
  EXPECT_THROW(Sim3PriorCostFunction{zero_scale}, std::invalid_argument);
  EXPECT_THROW(Sim3PriorFactor{zero_scale}, std::invalid_argument);
  std::vector<double> bad = test::ToVector(prior);
  bad[7] = -1.0;
  const double* params[] = {bad.data()};
  double r[7];
  EXPECT_FALSE(Sim3PriorCostFunction(prior).Evaluate(params, r, nullptr));
  EXPECT_FALSE(Sim3PriorFactor::Create(prior)->Evaluate(params, r, nullptr));
}

}  // namespace
}  // namespace cairn::factors
