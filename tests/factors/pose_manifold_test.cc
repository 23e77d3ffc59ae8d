#include "cairn/factors/pose_manifold.h"

#include <random>

#include <ceres/manifold_test_utils.h>
#include <gtest/gtest.h>

#include "common/jacobian_check.h"

namespace cairn::factors {
namespace {

constexpr double kTolerance = 1e-9;

TEST(SE3Manifold, InvariantsHoldAtRandomPoints) {
  std::mt19937 rng(7);
  const SE3Manifold manifold;
  for (int trial = 0; trial < 100; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 7, trial " << trial);
    const std::vector<double> x = test::ToVector(test::RandomPose(rng));
    const std::vector<double> y = test::ToVector(test::RandomPose(rng));
    Eigen::Map<const Eigen::VectorXd> xv(x.data(), 7), yv(y.data(), 7);
    Eigen::VectorXd delta(6);
    delta << test::RandomVector3(rng, 1.0), test::RandomVector3(rng, 1.0);
    using namespace ceres;  // NOLINT: the invariant macro names its helpers unqualified
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, xv, delta, yv, kTolerance);
  }
}

TEST(Sim3Manifold, InvariantsHoldAtRandomPoints) {
  std::mt19937 rng(11);
  const Sim3Manifold manifold;
  for (int trial = 0; trial < 100; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 11, trial " << trial);
    const std::vector<double> x = test::ToVector(test::RandomSim3(rng));
    const std::vector<double> y = test::ToVector(test::RandomSim3(rng));
    Eigen::Map<const Eigen::VectorXd> xv(x.data(), 8), yv(y.data(), 8);
    Eigen::VectorXd delta(7);
    delta << test::RandomVector3(rng, 1.0), test::RandomVector3(rng, 1.0), 0.5;
    using namespace ceres;  // NOLINT: the invariant macro names its helpers unqualified
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, xv, delta, yv, kTolerance);
  }
}

TEST(PoseLift, IsLeftInverseOfPlusJacobian) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<double> x = test::ToVector(test::RandomSim3(rng));
    Eigen::Matrix<double, 8, 7, Eigen::RowMajor> P;
    Sim3Manifold().PlusJacobian(x.data(), P.data());
    EXPECT_TRUE((Sim3LiftJacobian(x.data()) * P).isIdentity(1e-12));
    Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P6;
    SE3Manifold().PlusJacobian(x.data(), P6.data());
    EXPECT_TRUE((SE3LiftJacobian(x.data()) * P6).isIdentity(1e-12));
  }
}

}  // namespace
}  // namespace cairn::factors
