#include "cairn/factors/se2.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include <ceres/manifold_test_utils.h>
#include <gtest/gtest.h>

#include "common/jacobian_check.h"
#include "factors/pose_factor_test_utils.h"

namespace cairn::factors {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kNumRandomStates = 150;
constexpr double kGradientPrecision = 1e-6;
constexpr double kAgreeTolerance = 1e-9;

using pose_test::Residuals;

std::vector<double> ToVector(const SE2d& T) {
  std::vector<double> v(3);
  T.ToData(v.data());
  return v;
}

SE2d RandomSE2(std::mt19937& rng, double translation_scale = 3.0) {
  std::uniform_real_distribution<double> t(-translation_scale, translation_scale);
  std::uniform_real_distribution<double> a(-kPi, kPi);
  const double x = t(rng), y = t(rng);
  return {x, y, a(rng)};
}

// A state (T_i, T_j) and a measurement Z whose angular error Wrap(theta_j - theta_i - theta_z)
// lies in [-2.5, 2.5], away from the jump of Wrap at +-pi (where no derivative exists); the raw
// difference crosses +-pi in about half the trials, so the wrap itself is exercised.
struct EdgeState {
  SE2d Ti, Tj, Z;
};
EdgeState RandomEdgeState(std::mt19937& rng) {
  std::uniform_real_distribution<double> error(-2.5, 2.5);
  EdgeState s{RandomSE2(rng), RandomSE2(rng), RandomSE2(rng, 1.0)};
  const double e = error(rng);
  s.Z = SE2d(s.Z.translation.x(), s.Z.translation.y(), s.Tj.angle - s.Ti.angle - e);
  return s;
}

TEST(WrapAngle, MapsIntoHalfOpenRangeAndKeepsInRangeValuesExactly) {
  EXPECT_EQ(WrapAngle(0.3), 0.3);
  EXPECT_EQ(WrapAngle(-kPi), -kPi);
  EXPECT_NEAR(WrapAngle(kPi), -kPi, 1e-15);
  EXPECT_NEAR(WrapAngle(3 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_NEAR(WrapAngle(-7 * kPi / 2), kPi / 2, 1e-14);
  EXPECT_NEAR(WrapAngle(20.0), 20.0 - 6 * kPi, 1e-14);
}

TEST(SE2d, ComposeAndInverseByHand) {
  // (90 deg, [1, 0]) * (0, [1, 0]) = (90 deg, [1, 1]).
  const SE2d a(1, 0, kPi / 2), b(1, 0, 0);
  const SE2d ab = a * b;
  EXPECT_NEAR(ab.translation.x(), 1.0, 1e-15);
  EXPECT_NEAR(ab.translation.y(), 1.0, 1e-15);
  EXPECT_NEAR(ab.angle, kPi / 2, 1e-15);
  const SE2d id = a * a.Inverse();
  EXPECT_LT(id.translation.norm(), 1e-15);
  EXPECT_NEAR(id.angle, 0.0, 1e-15);
  // Angles wrap: 3 * 90 deg + 180 deg = 90 deg.
  EXPECT_NEAR((SE2d(0, 0, 3 * kPi / 2) * SE2d(0, 0, kPi)).angle, kPi / 2, 1e-14);
}

TEST(SE2Manifold, InvariantsHoldAtRandomPoints) {
  std::mt19937 rng(17);
  const SE2Manifold manifold;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 17, trial " << trial);
    const std::vector<double> x = ToVector(RandomSE2(rng));
    const std::vector<double> y = ToVector(RandomSE2(rng));
    Eigen::Map<const Eigen::VectorXd> xv(x.data(), 3), yv(y.data(), 3);
    Eigen::VectorXd delta(3);
    delta << u(rng), u(rng), 2.0 * u(rng);
    using namespace ceres;  // NOLINT: the invariant macro names its helpers unqualified
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, xv, delta, yv, 1e-9);
  }
}

TEST(SE2Manifold, PlusIsABodyFramePerturbationAndWrapsTheAngle) {
  const SE2Manifold manifold;
  const double x[3] = {1.0, 2.0, kPi / 2};
  const double d[3] = {1.0, 0.0, kPi};  // one metre forward (+y in the world), half a turn
  double y[3];
  ASSERT_TRUE(manifold.Plus(x, d, y));
  EXPECT_NEAR(y[0], 1.0, 1e-15);
  EXPECT_NEAR(y[1], 3.0, 1e-15);
  EXPECT_NEAR(y[2], -kPi / 2, 1e-15);
}

TEST(RelativeSE2, NominalValuesByHand) {
  // T_i = (90 deg, [1, 0]), T_j = (180 deg - 0.1, [1, 2]), Z = (90 deg, [1, 1]):
  // R_i^T (t_j - t_i) = Rz(-90)[0, 2] = [2, 0]; minus t_z = [1, -1]; R_z^T [1, -1] = [-1, -1];
  // angle: (pi - 0.1) - pi/2 - pi/2 = -0.1.
  const SE2d Ti(1, 0, kPi / 2), Tj(1, 2, kPi - 0.1), Z(1, 1, kPi / 2);
  const test::ParameterBlocks params = {ToVector(Ti), ToVector(Tj)};
  const Eigen::Vector3d expected(-1, -1, -0.1);
  EXPECT_LT((Residuals(RelativeSE2CostFunction(Z), params) - expected).norm(), 1e-14);
  EXPECT_LT((Residuals(*RelativeSE2Factor::Create(Z), params) - expected).norm(), 1e-14);
  // Wrapping: theta_j - theta_i - theta_z = -3 - 3 - 0.2 = -6.2 -> 2 pi - 6.2.
  const test::ParameterBlocks wrap = {ToVector(SE2d(0, 0, 3.0)), ToVector(SE2d(0, 0, -3.0))};
  EXPECT_NEAR(Residuals(RelativeSE2CostFunction(SE2d(0, 0, 0.2)), wrap)(2), 2 * kPi - 6.2, 1e-14);
  // Met exactly: zero.
  const test::ParameterBlocks exact = {ToVector(Ti), ToVector(Ti * Z)};
  EXPECT_LT(Residuals(RelativeSE2CostFunction(Z), exact).norm(), 1e-15);
}

TEST(RelativeSE2, JacobiansMatchNumericAndAutodiff) {
  std::mt19937 rng(23);
  const SE2Manifold manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&manifold, &manifold};
  for (int trial = 0; trial < kNumRandomStates; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 23, trial " << trial);
    const EdgeState s = RandomEdgeState(rng);
    const test::ParameterBlocks params = {ToVector(s.Ti), ToVector(s.Tj)};
    const RelativeSE2CostFunction analytic(s.Z);
    EXPECT_GRADIENT_CHECK(analytic, manifolds, params, kGradientPrecision);
    EXPECT_COST_FUNCTIONS_AGREE(analytic, *RelativeSE2Factor::Create(s.Z), manifolds, params,
                                kAgreeTolerance);
  }
}

TEST(RelativeSE2, WhitenedCostIsTheMahalanobisDistance) {
  std::mt19937 rng(29);
  const EdgeState s = RandomEdgeState(rng);
  Eigen::Matrix3d A = Eigen::Matrix3d::Random();
  const Eigen::Matrix3d info = A * A.transpose() + Eigen::Matrix3d::Identity();
  const test::ParameterBlocks params = {ToVector(s.Ti), ToVector(s.Tj)};
  const Eigen::Vector3d r = Residuals(RelativeSE2CostFunction(s.Z), params);
  const Eigen::VectorXd rw = Residuals(*RelativeSE2CostWithInformation(s.Z, info), params);
  EXPECT_NEAR(rw.squaredNorm(), r.dot(info * r), 1e-10 * r.dot(info * r));
}

TEST(ChordalSE2, NominalValuesAndSeSyncTerm) {
  // T_i = (90 deg, [1, 0]), T_j = (0, [1, 2]), Z = (90 deg, [2, 0]):
  // t_j - t_i - R_i t_z = [0, 2] - [0, 2] = 0; angles: cos 0 - cos pi = 2, sin 0 - sin pi = 0.
  const SE2d Ti(1, 0, kPi / 2), Tj(1, 2, 0), Z(2, 0, kPi / 2);
  const test::ParameterBlocks params = {ToVector(Ti), ToVector(Tj)};
  const Eigen::Vector4d expected(0, 0, 2, 0);
  EXPECT_LT((Residuals(ChordalSE2CostFunction(Z), params) - expected).norm(), 1e-14);
  EXPECT_LT((Residuals(*ChordalSE2Factor::Create(Z), params) - expected).norm(), 1e-14);
  // Whitened: |r_w|^2 = kappa |R_j - R_i R_z|_F^2 + tau |...|^2 for random states.
  std::mt19937 rng(31);
  for (int trial = 0; trial < 20; ++trial) {
    const EdgeState s = RandomEdgeState(rng);
    const double tau = 3.0, kappa = 7.0;
    const test::ParameterBlocks p = {ToVector(s.Ti), ToVector(s.Tj)};
    const Eigen::Matrix2d Ri = s.Ti.Rotation(), Rj = s.Tj.Rotation();
    const double term =
        kappa * (Rj - Ri * s.Z.Rotation()).squaredNorm() +
        tau * (s.Tj.translation - s.Ti.translation - Ri * s.Z.translation).squaredNorm();
    EXPECT_NEAR(Residuals(*ChordalSE2CostWithWeights(s.Z, tau, kappa), p).squaredNorm(), term,
                1e-11 * std::max(1.0, term));
  }
}

TEST(ChordalSE2, JacobiansMatchNumericAndAutodiff) {
  std::mt19937 rng(37);
  const SE2Manifold manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&manifold, &manifold};
  for (int trial = 0; trial < kNumRandomStates; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 37, trial " << trial);
    const EdgeState s = RandomEdgeState(rng);
    const test::ParameterBlocks params = {ToVector(s.Ti), ToVector(s.Tj)};
    const ChordalSE2CostFunction analytic(s.Z);
    EXPECT_GRADIENT_CHECK(analytic, manifolds, params, kGradientPrecision);
    EXPECT_COST_FUNCTIONS_AGREE(analytic, *ChordalSE2Factor::Create(s.Z), manifolds, params,
                                kAgreeTolerance);
    const auto weighted = ChordalSE2CostWithWeights(s.Z, 2.0, 5.0);
    EXPECT_GRADIENT_CHECK(*weighted, manifolds, params, kGradientPrecision);
  }
}

TEST(SE2Factors, BadInputIsRejected) {
  const double nan = std::nan("");
  EXPECT_THROW(RelativeSE2CostFunction(SE2d(nan, 0, 0)), std::invalid_argument);
  EXPECT_THROW(ChordalSE2Factor(SE2d(0, 0, nan)), std::invalid_argument);
  EXPECT_THROW(ChordalSE2CostWithWeights(SE2d(), 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(ChordalSE2CostWithWeights(SE2d(), 1.0, -1.0), std::invalid_argument);
  EXPECT_THROW(RelativeSE2CostWithInformation(SE2d(), -Eigen::Matrix3d::Identity()),
               std::invalid_argument);
  // A non-finite state: Evaluate returns false.
  const RelativeSE2CostFunction cost(SE2d(1, 0, 0));
  const double xi[3] = {0, 0, 0}, xj[3] = {nan, 0, 0};
  const double* params[2] = {xi, xj};
  double r[3];
  EXPECT_FALSE(cost.Evaluate(params, r, nullptr));
}

}  // namespace
}  // namespace cairn::factors
