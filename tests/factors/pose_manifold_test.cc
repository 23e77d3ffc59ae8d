#include "cairn/factors/pose_manifold.h"

#include <random>

#include <ceres/manifold_test_utils.h>
#include <gtest/gtest.h>

#include "cairn/factors/sim3.h"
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

// Near the identity and with tiny (or zero) deltas, where Exp/Log take their Taylor branches.
// Ceres checks Minus(Plus(x, d), x) = d RELATIVE to |d|, while the ambient rounding of Plus is
// ~1e-15 absolute at a general x (translations ~2; and in the stored scale s ~ 1 of Sim3 always),
// so deltas below 1e-4 are only checked where the ambient coordinates that carry them are near
// zero: x near the identity, and no sigma part for Sim3. x is also tried as a stored quaternion
// with w < 0 (Plus can produce one); y = Plus(x, small).
TEST(SE3Manifold, InvariantsHoldNearIdentityWithTinyDeltas) {
  std::mt19937 rng(13);
  const SE3Manifold manifold;
  const double scales[] = {0.0, 1e-12, 1e-9, 1e-6, 1e-4, 1e-2};
  for (int trial = 0; trial < 30; ++trial) {
    for (double scale : scales) {
      SCOPED_TRACE(testing::Message() << "seed 13, trial " << trial << ", scale " << scale);
      Eigen::Matrix<double, 6, 1> small, delta;
      small << test::RandomVector3(rng, scale), test::RandomVector3(rng, scale);
      delta << test::RandomVector3(rng, scale), test::RandomVector3(rng, scale);
      std::vector<double> x = test::ToVector(SE3d::Exp(small));
      const bool near_identity = trial % 3 == 0;
      if (!near_identity) {
        if (scale > 0.0 && scale < 1e-4) continue;
        x = test::ToVector(test::RandomPose(rng));
        if (trial % 3 == 2) {
          for (int k = 0; k < 4; ++k) x[k] = -x[k];  // the same rotation, w < 0
        }
      }
      std::vector<double> y(7);
      manifold.Plus(x.data(), small.data(), y.data());
      Eigen::Map<const Eigen::VectorXd> xv(x.data(), 7), yv(y.data(), 7);
      const Eigen::VectorXd dv = delta;
      using namespace ceres;  // NOLINT: the invariant macro names its helpers unqualified
      EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, xv, dv, yv, kTolerance);
    }
  }
}

TEST(Sim3Manifold, InvariantsHoldNearIdentityWithTinyDeltas) {
  std::mt19937 rng(17);
  const Sim3Manifold manifold;
  const double scales[] = {0.0, 1e-12, 1e-9, 1e-6, 1e-4, 1e-2};
  for (int trial = 0; trial < 30; ++trial) {
    for (double scale : scales) {
      SCOPED_TRACE(testing::Message() << "seed 17, trial " << trial << ", scale " << scale);
      const bool near_identity = trial % 3 == 0;
      const bool tiny = scale > 0.0 && scale < 1e-4;
      if (!near_identity && tiny) continue;
      // sigma = log(s) of a tiny delta is lost in s = exp(sigma) ~ 1 to 1e-16 absolute.
      const double sigma_scale = tiny ? 0.0 : scale;
      Eigen::Matrix<double, 7, 1> small, delta;
      small << test::RandomVector3(rng, scale), test::RandomVector3(rng, scale), sigma_scale;
      delta << test::RandomVector3(rng, scale), test::RandomVector3(rng, scale), -sigma_scale;
      std::vector<double> x = test::ToVector(Sim3d::Exp(small));
      if (!near_identity) {
        x = test::ToVector(test::RandomSim3(rng));
        if (trial % 3 == 2) {
          for (int k = 0; k < 4; ++k) x[k] = -x[k];  // the same rotation, w < 0
        }
      }
      std::vector<double> y(8);
      manifold.Plus(x.data(), small.data(), y.data());
      Eigen::Map<const Eigen::VectorXd> xv(x.data(), 8), yv(y.data(), 8);
      const Eigen::VectorXd dv = delta;
      using namespace ceres;  // NOLINT: the invariant macro names its helpers unqualified
      EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, xv, dv, yv, kTolerance);
    }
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

// y is x's rotation stored with the opposite quaternion sign: Minus is finite and measures only
// the translation offset (the rotation is the same).
TEST(PoseManifolds, MinusOfOppositeQuaternionSignIsFinite) {
  std::mt19937 rng(17);
  for (int trial = 0; trial < 10; ++trial) {
    std::vector<double> x = test::ToVector(test::RandomSim3(rng));
    std::vector<double> y = x;
    for (int k = 0; k < 4; ++k) y[k] = -y[k];
    y[4] += 0.1;
    Eigen::Matrix<double, 6, 1> d6;
    ASSERT_TRUE(SE3Manifold().Minus(y.data(), x.data(), d6.data()));
    EXPECT_TRUE(d6.allFinite());
    EXPECT_LT(d6.tail<3>().norm(), 1e-12);
    EXPECT_NEAR(d6.head<3>().norm(), 0.1, 1e-12);
    Eigen::Matrix<double, 7, 1> d7;
    ASSERT_TRUE(Sim3Manifold().Minus(y.data(), x.data(), d7.data()));
    EXPECT_TRUE(d7.allFinite());
    EXPECT_LT(d7.segment<3>(3).norm(), 1e-12);
  }
}

}  // namespace
}  // namespace cairn::factors
