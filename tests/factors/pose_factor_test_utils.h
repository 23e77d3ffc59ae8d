// Helpers shared by the pose-factor tests (relative pose, pose prior, marginalisation prior).
//
// Random states are drawn in three regimes, by trial number:
//   trials 0-9:   the error is exactly zero (identity rotation error);
//   trials 10-19: error angles in [1e-3, 1e-2], the Taylor-series branches of so3.h;
//   later trials: error angles in [1e-2, 1.5] (well below pi, where Log is discontinuous).
// Scales are drawn in [1, e], well clear of 0 for the finite-difference steps.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <ceres/cost_function.h>
#include <gtest/gtest.h>

#include "cairn/factors/sim3.h"
#include "common/jacobian_check.h"

namespace cairn::factors::pose_test {

inline bool IsExactTrial(int trial) { return trial < 10; }

// A rotation whose angle is drawn in the trial's regime (identity for the exact trials).
inline SO3d RandomErrorRotation(std::mt19937& rng, int trial) {
  if (IsExactTrial(trial)) return SO3d();
  const double min_angle = trial < 20 ? 1e-3 : 1e-2;
  const double max_angle = trial < 20 ? 1e-2 : 1.5;
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(min_angle, max_angle);
  Eigen::Vector3d axis(normal(rng), normal(rng), normal(rng));
  return SO3d::Exp(axis.normalized() * uniform(rng));
}

// Scale in [1, e] (see above).
inline double RandomScale(std::mt19937& rng) {
  std::uniform_real_distribution<double> log_scale(0.0, 1.0);
  return std::exp(log_scale(rng));
}

inline Sim3d RandomSim3(std::mt19937& rng) {
  const SE3d T = test::RandomPose(rng);
  return {T.rotation(), T.translation(), RandomScale(rng)};
}

inline Eigen::VectorXd Residuals(const ceres::CostFunction& cost,
                                 const test::ParameterBlocks& params) {
  std::vector<const double*> ptrs;
  for (const auto& p : params) ptrs.push_back(p.data());
  Eigen::VectorXd r(cost.num_residuals());
  EXPECT_TRUE(cost.Evaluate(ptrs.data(), r.data(), nullptr));
  return r;
}

}  // namespace cairn::factors::pose_test
