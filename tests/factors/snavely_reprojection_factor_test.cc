#include "cairn/factors/snavely_reprojection_factor.h"

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <ceres/rotation.h>
#include <gtest/gtest.h>

#include "common/jacobian_check.h"

namespace cairn::factors {
namespace {

using test::ParameterBlocks;

constexpr int kTrials = 150;
constexpr double kGradientPrecision = 1e-6;
constexpr double kAgreeTolerance = 1e-9;
constexpr double kPi = 3.14159265358979323846;

const std::vector<const ceres::Manifold*> kEuclidean = {nullptr, nullptr};

// A random BAL state: camera [w, t, f, k1, k2] and a point in front of it (P.z < 0). Rotation
// angles span the Taylor branch (|w| < 1e-2), moderate and near-pi rotations.
ParameterBlocks RandomState(std::mt19937& rng, int trial) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> depth(2.0, 20.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d axis(normal(rng), normal(rng), normal(rng));
  axis.normalize();
  double angle;
  switch (trial % 5) {
    case 0:
      angle = 1e-7 * std::abs(u(rng));
      break;
    case 1:
      angle = 5e-3 * std::abs(u(rng));
      break;
    case 2:
      angle = kPi - 1e-3 * std::abs(u(rng));
      break;
    default:
      angle = kPi * std::abs(u(rng));
      break;
  }
  const Eigen::Vector3d w = axis * angle;
  const Eigen::Vector3d t(5.0 * u(rng), 5.0 * u(rng), 5.0 * u(rng));
  std::vector<double> camera = {
      w[0],         w[1],         w[2], t[0], t[1], t[2], 300.0 + 500.0 * std::abs(u(rng)),
      0.1 * u(rng), 0.05 * u(rng)};
  // P in the camera with p = -P.xy / P.z in [-0.6, 0.6]^2; X = R^T (P - t).
  const double z = -depth(rng);
  const double px = 0.6 * u(rng), py = 0.6 * u(rng);
  const Eigen::Vector3d P(-px * z, -py * z, z);
  double X[3];
  const double minus_w[3] = {-w[0], -w[1], -w[2]};
  const Eigen::Vector3d P_minus_t = P - t;
  ceres::AngleAxisRotatePoint(minus_w, P_minus_t.data(), X);
  return {camera, {X[0], X[1], X[2]}};
}

bool Evaluate(const ceres::CostFunction& cost, const ParameterBlocks& state, double* r) {
  const double* params[2] = {state[0].data(), state[1].data()};
  return cost.Evaluate(params, r, nullptr);
}

TEST(SnavelyReprojectionFactor, NominalValueByHand) {
  // Identity rotation: P = X + t = (1, 2, -4); p = -(1, 2) / -4 = (0.25, 0.5); |p|^2 = 0.3125;
  // d = 1 + 0.1 * 0.3125 + 0.01 * 0.3125^2 = 1.0322265625; r = 2 d p - obs.
  const ParameterBlocks state = {{0, 0, 0, 0, 0, -1, 2.0, 0.1, 0.01}, {1, 2, -3}};
  const Eigen::Vector2d obs(0.5, 1.0);
  const double d = 1.0322265625;
  SnavelyReprojectionCostFunction analytic(obs);
  const auto autodiff = SnavelyReprojectionError::Create(obs);
  double r[2];
  ASSERT_TRUE(Evaluate(analytic, state, r));
  EXPECT_NEAR(r[0], 2.0 * d * 0.25 - 0.5, 1e-14);
  EXPECT_NEAR(r[1], 2.0 * d * 0.5 - 1.0, 1e-14);
  ASSERT_TRUE(Evaluate(*autodiff, state, r));
  EXPECT_NEAR(r[0], 2.0 * d * 0.25 - 0.5, 1e-14);
  EXPECT_NEAR(r[1], 2.0 * d * 0.5 - 1.0, 1e-14);

  // A quarter turn about z maps X = (1, 0, -2) to (0, 1, -2); with t = (0.5, 0, 0) P = (0.5, 1,
  // -2), p = (0.25, 0.5) again; f = 10, k1 = k2 = 0: r = 10 p - 0.
  const ParameterBlocks rotated = {{0, 0, kPi / 2, 0.5, 0, 0, 10.0, 0, 0}, {1, 0, -2}};
  SnavelyReprojectionCostFunction zero_obs(Eigen::Vector2d::Zero());
  ASSERT_TRUE(Evaluate(zero_obs, rotated, r));
  EXPECT_NEAR(r[0], 2.5, 1e-13);
  EXPECT_NEAR(r[1], 5.0, 1e-13);

  // The Jacobian with respect to f is d p, to t is J_P: check the f column by hand.
  double J_cam[18], J_point[6];
  double* jacobians[2] = {J_cam, J_point};
  const double* params[2] = {state[0].data(), state[1].data()};
  ASSERT_TRUE(analytic.Evaluate(params, r, jacobians));
  EXPECT_NEAR(J_cam[6], d * 0.25, 1e-14);
  EXPECT_NEAR(J_cam[15], d * 0.5, 1e-14);
  EXPECT_NEAR(J_cam[7], 2.0 * 0.3125 * 0.25, 1e-14);
  EXPECT_NEAR(J_cam[8], 2.0 * 0.3125 * 0.3125 * 0.25, 1e-14);
}

TEST(SnavelyReprojectionFactor, JacobiansMatchNumericDifferences) {
  std::mt19937 rng(20260613);
  for (int trial = 0; trial < kTrials; ++trial) {
    SCOPED_TRACE("seed 20260613, trial " + std::to_string(trial));
    const ParameterBlocks state = RandomState(rng, trial);
    SnavelyReprojectionCostFunction analytic(Eigen::Vector2d(3.0, -7.0));
    EXPECT_GRADIENT_CHECK(analytic, kEuclidean, state, kGradientPrecision);
  }
}

TEST(SnavelyReprojectionFactor, AnalyticAgreesWithAutodiff) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < kTrials; ++trial) {
    SCOPED_TRACE("seed 7, trial " + std::to_string(trial));
    const ParameterBlocks state = RandomState(rng, trial);
    const Eigen::Vector2d obs(12.5, -3.25);
    SnavelyReprojectionCostFunction analytic(obs);
    const auto autodiff = SnavelyReprojectionError::Create(obs);
    EXPECT_COST_FUNCTIONS_AGREE(analytic, *autodiff, kEuclidean, state, kAgreeTolerance);
  }
  // Exactly zero rotation (the Taylor branch at its centre).
  ParameterBlocks state = RandomState(rng, 0);
  state[0][0] = state[0][1] = state[0][2] = 0.0;
  SnavelyReprojectionCostFunction analytic(Eigen::Vector2d(1.0, 2.0));
  const auto autodiff = SnavelyReprojectionError::Create(Eigen::Vector2d(1.0, 2.0));
  EXPECT_COST_FUNCTIONS_AGREE(analytic, *autodiff, kEuclidean, state, kAgreeTolerance);
}

TEST(SnavelyReprojectionFactor, FailsOnDegenerateDepthAndRejectsBadObservations) {
  // P.z = 0: the projection is undefined, both twins report failure.
  const ParameterBlocks state = {{0, 0, 0, 0, 0, 0, 500.0, 0, 0}, {1, 2, 0}};
  SnavelyReprojectionCostFunction analytic(Eigen::Vector2d::Zero());
  const auto autodiff = SnavelyReprojectionError::Create(Eigen::Vector2d::Zero());
  double r[2];
  EXPECT_FALSE(Evaluate(analytic, state, r));
  EXPECT_FALSE(Evaluate(*autodiff, state, r));
  // A point behind the camera (P.z > 0) is still evaluated (the BAL model is defined there).
  const ParameterBlocks behind = {{0, 0, 0, 0, 0, 0, 500.0, 0, 0}, {1, 2, 3}};
  EXPECT_TRUE(Evaluate(analytic, behind, r));
  EXPECT_THROW(SnavelyReprojectionCostFunction(Eigen::Vector2d(NAN, 0.0)), std::invalid_argument);
  EXPECT_THROW(SnavelyReprojectionError::Create(Eigen::Vector2d(0.0, INFINITY)),
               std::invalid_argument);
}

}  // namespace
}  // namespace cairn::factors
