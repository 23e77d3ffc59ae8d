// GravityErrorDegrees: known tilts between the estimate's world and the reference's, with a body
// that barely moves (where an SE(3) position alignment would be undetermined).
#include "cairn/eval/gravity.h"

#include <stdexcept>

#include <gtest/gtest.h>

namespace cairn::eval {
namespace {

factors::Trajectory StillBody(const factors::SO3d& world_from_body, int n) {
  factors::Trajectory t;
  for (int k = 0; k < n; ++k) {
    const factors::SO3d wobble = factors::SO3d::Exp(Eigen::Vector3d(0.01 * k, -0.02 * k, 0.005));
    t.push_back(
        {0.05 * k, factors::SE3d(world_from_body * wobble, Eigen::Vector3d(1e-4 * k, 0, 0))});
  }
  return t;
}

TEST(GravityErrorTest, RecoversAKnownTiltOfTheEstimatedGravity) {
  const factors::SO3d est_from_ref = factors::SO3d::Exp(Eigen::Vector3d(0.3, -1.2, 0.7));
  const factors::Trajectory ref = StillBody(factors::SO3d::Exp(Eigen::Vector3d(0.1, 0.2, 0.3)), 20);
  factors::Trajectory est;
  for (const auto& p : ref) {
    est.push_back(
        {p.timestamp, factors::SE3d(est_from_ref, Eigen::Vector3d::Zero()) * p.world_from_body});
  }
  const Eigen::Vector3d g_est_exact = est_from_ref * Eigen::Vector3d(0, 0, -9.81);
  EXPECT_NEAR(GravityErrorDegrees(ref, est, g_est_exact), 0.0, 1e-6);
  const double tilt = 0.4 * M_PI / 180.0;
  const Eigen::Vector3d g_est_tilted =
      est_from_ref *
      (factors::SO3d::Exp(Eigen::Vector3d(tilt, 0, 0)) * Eigen::Vector3d(0, 0, -9.81));
  EXPECT_NEAR(GravityErrorDegrees(ref, est, g_est_tilted), 0.4, 1e-6);
}

TEST(GravityErrorTest, RejectsBadInput) {
  const factors::Trajectory ref = StillBody(factors::SO3d(), 5);
  EXPECT_THROW(GravityErrorDegrees(ref, ref, Eigen::Vector3d::Zero()), std::invalid_argument);
  factors::Trajectory later = ref;
  for (auto& p : later) p.timestamp += 100.0;
  EXPECT_THROW(GravityErrorDegrees(ref, later, Eigen::Vector3d(0, 0, -1)), std::invalid_argument);
}

}  // namespace
}  // namespace cairn::eval
