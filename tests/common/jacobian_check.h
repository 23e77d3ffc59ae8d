// Jacobian checks shared by every factor test (STYLE.md 4).
//
//  - ExpectGradientCheckPasses: ceres::GradientChecker (numeric central differences on the
//    manifolds of the parameter blocks) at the given state; fails the test with Ceres' report.
//  - ExpectCostFunctionsAgree: residuals and tangent-space Jacobians (J_ambient * PlusJacobian) of
//    two implementations of the same residual, e.g. analytic vs autodiff, to a tolerance.
// Manifold pointers may be nullptr for Euclidean blocks. Parameters are one vector per block.
#pragma once

#include <random>
#include <string>
#include <vector>

#include <ceres/cost_function.h>
#include <ceres/manifold.h>

#include <Eigen/Core>

#include "cairn/factors/se3.h"
#include "cairn/factors/sim3.h"

namespace cairn::test {

using ParameterBlocks = std::vector<std::vector<double>>;

// Evaluates `cost` and returns residuals and tangent Jacobians (one rows x tangent matrix per
// block).
bool EvaluateTangent(const ceres::CostFunction& cost,
                     const std::vector<const ceres::Manifold*>& manifolds,
                     const ParameterBlocks& parameters, Eigen::VectorXd* residuals,
                     std::vector<Eigen::MatrixXd>* tangent_jacobians);

// Returns "" on success, else a description of the failure (used by the EXPECT_ helpers).
std::string GradientCheck(const ceres::CostFunction& cost,
                          const std::vector<const ceres::Manifold*>& manifolds,
                          const ParameterBlocks& parameters, double relative_precision);

std::string CompareCostFunctions(const ceres::CostFunction& a, const ceres::CostFunction& b,
                                 const std::vector<const ceres::Manifold*>& manifolds,
                                 const ParameterBlocks& parameters, double tolerance);

// Seeded random states.
Eigen::Vector3d RandomVector3(std::mt19937& rng, double scale);
factors::SO3d RandomRotation(std::mt19937& rng, double max_angle = 3.14159);
factors::SE3d RandomPose(std::mt19937& rng, double translation_scale = 2.0);
factors::Sim3d RandomSim3(std::mt19937& rng, double translation_scale = 2.0);
std::vector<double> ToVector(const factors::SE3d& T);
std::vector<double> ToVector(const factors::Sim3d& S);

}  // namespace cairn::test

#define EXPECT_GRADIENT_CHECK(cost, manifolds, parameters, precision)                     \
  EXPECT_EQ(::cairn::test::GradientCheck((cost), (manifolds), (parameters), (precision)), \
            std::string())

#define EXPECT_COST_FUNCTIONS_AGREE(a, b, manifolds, parameters, tolerance)                        \
  EXPECT_EQ(::cairn::test::CompareCostFunctions((a), (b), (manifolds), (parameters), (tolerance)), \
            std::string())
