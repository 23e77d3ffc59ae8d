// Helpers shared by the pose-factor tests (relative pose, pose prior, marginalisation prior).
//
// Random states are drawn in three regimes, by trial number:
//   trials 0-9:   the error is exactly zero (identity rotation error): checked only against the
//                 autodiff twin, because ceres::GradientChecker compares entries by RELATIVE error
//                 and fails on entries that should be 0 but carry round-off (1e-17 analytic vs
//                 1e-16 numeric);
//   trials 10-19: error angles in [1e-3, 1e-2], the Taylor-series branches of so3.h;
//   later trials: error angles in [1e-2, 1.5] (well below pi, where Log is discontinuous).
// Scales are drawn in [1, e], well clear of 0 for the finite-difference steps.
#pragma once

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <ceres/cost_function.h>
#include <ceres/gradient_checker.h>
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

namespace cairn::factors::pose_test {

// ceres::GradientChecker on the manifolds, like test::GradientCheck (common/jacobian_check.h), but
// with a small initial step for its Ridders differences: the default (ridders_relative_initial_
// step_size = 1e-2, i.e. a first step of max(1e-2, 1e-2 |x|) * 2^5 >= 0.32 in every ambient
// coordinate) makes it report errors of 1e-3 or worse on unit quaternions and scales where the
// analytic Jacobians agree with central differences to 1e-9. Returns "" or Ceres' report.
inline std::string GradientCheck(const ceres::CostFunction& cost,
                                 const std::vector<const ceres::Manifold*>& manifolds,
                                 const test::ParameterBlocks& parameters,
                                 double relative_precision) {
  ceres::NumericDiffOptions options;
  options.relative_step_size = 1e-6;
  options.ridders_relative_initial_step_size = 1e-4;
  std::vector<const ceres::Manifold*> padded = manifolds;
  padded.resize(parameters.size(), nullptr);
  ceres::GradientChecker checker(&cost, &padded, options);
  ceres::GradientChecker::ProbeResults results;
  std::vector<const double*> params;
  for (const auto& p : parameters) params.push_back(p.data());
  if (!checker.Probe(params.data(), relative_precision, &results)) {
    return results.error_log.empty() ? std::string("gradient check failed (evaluation failed)")
                                     : results.error_log;
  }
  return {};
}

}  // namespace cairn::factors::pose_test

// As EXPECT_GRADIENT_CHECK, through pose_test::GradientCheck.
#define EXPECT_POSE_GRADIENT_CHECK(cost, manifolds, parameters, precision)                        \
  EXPECT_EQ(                                                                                      \
      ::cairn::factors::pose_test::GradientCheck((cost), (manifolds), (parameters), (precision)), \
      std::string())
