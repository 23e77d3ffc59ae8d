// The nonlinear least-squares options shared by Cairn's solves, declared once:
// backend::Smoother (SmootherOptions::solver), backend::GlobalBundleAdjustment
// (GlobalBundleAdjustmentOptions::solver) and frontend::OptimizePose
// (PoseOptimizerOptions::solver).
//
// Every solve minimises 1/2 sum_i rho(|S_i r_i|^2) over its parameters, with S_i the residual's
// square-root information (sqrt_information.h) and rho the robust loss below (Ceres' convention:
// rho(s) = s for kNone; Huber rho(s) = s for s <= b^2, 2 b sqrt(s) - b^2 beyond; Cauchy
// rho(s) = b^2 log(1 + s / b^2); b = loss_scale, in whitened units).
//
// Stopping criteria are Ceres' (ceres::Solver::Options of the same names): the solve ends after
// max_iterations, or when |delta cost| / cost <= function_tolerance, or max |gradient| <=
// gradient_tolerance, or |delta x| <= parameter_tolerance (|x| + parameter_tolerance).
// The pose optimiser (a hand-written 6x6 Levenberg-Marquardt, pose_optimizer.h) reads
// max_iterations (per classification round), function_tolerance and parameter_tolerance (there an
// absolute tangent step in radians and metres) and the loss (kHuber or kNone; its Huber threshold
// is the residual's chi-square threshold, ORB-SLAM's rule, not loss_scale); it has no linear
// solver or threads to choose.
#pragma once

#include <memory>
#include <string>

#include <ceres/loss_function.h>
#include <ceres/solver.h>
#include <ceres/types.h>

namespace cairn::factors {

enum class RobustLoss { kNone, kHuber, kCauchy };
const char* ToString(RobustLoss loss);
// "none", "huber", "cauchy"; throws std::invalid_argument listing the known names.
RobustLoss RobustLossFromString(const std::string& name);

struct SolverOptions {
  int max_iterations = 10;                                     // Levenberg-Marquardt (>= 1)
  double function_tolerance = 1e-6;                            // relative cost decrease (>= 0)
  double gradient_tolerance = 1e-10;                           // max gradient norm (>= 0)
  double parameter_tolerance = 1e-8;                           // relative step (>= 0)
  ceres::LinearSolverType linear_solver = ceres::DENSE_SCHUR;  // the owner says which it accepts
  int num_threads = 1;                                         // Ceres threads (>= 1)
  RobustLoss loss = RobustLoss::kHuber;                        // on the visual residuals
  double loss_scale = 2.447;                                   // whitened units (sqrt(5.991)); > 0

  // Throws std::invalid_argument "<owner>.<field> <why>" (e.g. "SmootherOptions.solver.
  // max_iterations must be >= 1"). Does not check linear_solver (see RequireLinearSolver).
  void Check(const std::string& owner) const;
  // Throws std::invalid_argument "<owner>.linear_solver must be <names>" unless linear_solver is
  // one of `allowed`.
  void RequireLinearSolver(const std::string& owner,
                           std::initializer_list<ceres::LinearSolverType> allowed) const;
};

// The ceres::Solver::Options of `options` (linear solver, iterations, tolerances, threads), with
// logging off.
ceres::Solver::Options ToCeresSolverOptions(const SolverOptions& options);

// The loss of `loss` with scale `scale`; nullptr for kNone (Ceres' trivial loss).
std::unique_ptr<ceres::LossFunction> MakeLossFunction(RobustLoss loss, double scale);

}  // namespace cairn::factors
