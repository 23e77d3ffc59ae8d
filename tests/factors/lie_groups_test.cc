#include <random>

#include <gtest/gtest.h>

#include "cairn/factors/sim3.h"
#include "common/jacobian_check.h"

namespace cairn::factors {
namespace {

TEST(SO3, ExpLogRoundTrip) {
  std::mt19937 rng(1);
  for (int i = 0; i < 200; ++i) {
    const SO3d R = test::RandomRotation(rng);
    EXPECT_TRUE(SO3d::Exp(R.Log()).Matrix().isApprox(R.Matrix(), 1e-12));
  }
}

TEST(SE3, ExpLogRoundTrip) {
  std::mt19937 rng(2);
  for (int i = 0; i < 200; ++i) {
    const SE3d T = test::RandomPose(rng);
    EXPECT_TRUE(SE3d::Exp(T.Log()).Matrix().isApprox(T.Matrix(), 1e-10));
  }
}

TEST(Sim3, ExpLogRoundTrip) {
  std::mt19937 rng(3);
  for (int i = 0; i < 200; ++i) {
    const Sim3d S = test::RandomSim3(rng);
    EXPECT_TRUE(Sim3d::Exp(S.Log()).Matrix().isApprox(S.Matrix(), 1e-10));
  }
}

}  // namespace
}  // namespace cairn::factors
