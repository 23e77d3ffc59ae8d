// Bundle adjustment of BAL problems (bal_problem.h) with Ceres' Schur-complement solvers.
//
// Objective: sum_k rho(|r_k|^2) over the observations, r_k the unwhitened Snavely residual
// (factors::SnavelyReprojectionCostFunction, pixels), rho the chosen robust loss with scale
// `loss_scale` (pixels). Every camera block is [w, t, f, k1, k2] (9), every point block 3.
//
// How it is made fast:
//  - analytic Jacobians (SnavelyReprojectionCostFunction) by default, the autodiff twin on
//    request (use_analytic_jacobians = false) for comparison;
//  - an explicit two-group ParameterBlockOrdering, points first (eliminated by the Schur
//    complement), cameras second, so Ceres neither searches for an independent set nor can pick
//    a worse elimination order; the fixed sizes 2x3 / 2x9 hit Ceres' templated Schur
//    eliminator;
//  - the reduced camera system is factorised by SuiteSparse (SPARSE_SCHUR) or dense Cholesky
//    (DENSE_SCHUR, the better choice below a few hundred cameras), or solved by
//    preconditioned CG (ITERATIVE_SCHUR, SCHUR_JACOBI by default: the block-diagonal of the
//    Schur complement, cheap and effective for BA);
//  - residual evaluation and Schur elimination run on `num_threads` threads.
// Gauge: the 7-dof similarity gauge of BA is left free (Levenberg-Marquardt damping keeps the
// steps finite); callers that want it fixed list cameras in `constant_cameras`.
#pragma once

#include <string>
#include <vector>

#include <ceres/types.h>

#include "cairn/backend/bal_problem.h"

namespace cairn::backend {

enum class BundleAdjusterLoss { kTrivial, kHuber, kCauchy };
const char* ToString(BundleAdjusterLoss loss);
// Throws std::invalid_argument listing the known names ("trivial", "huber", "cauchy").
BundleAdjusterLoss BundleAdjusterLossFromString(const std::string& name);

// Which optimiser runs the solve.
//  - kCeres: ceres::Solve with the options below.
//  - kNative: Cairn's own Levenberg-Marquardt over the same objective, with Ceres' trust-region
//    rules and stopping tests (initial radius 1e4, radius update max(1/3, 1 - (2 rho - 1)^3),
//    step accepted when rho > 1e-3, damping diag(J^T J) clamped to [1e-6, 1e32], the same
//    function / gradient / parameter tolerance tests), solving each step by eliminating the
//    points into a dense camera Schur complement factorised by Eigen's LLT. It evaluates the
//    analytic Snavely Jacobians in place and avoids Ceres' per-block bookkeeping (evaluation
//    preparers, Jacobian writers, per-cell locks, Jacobi scaling, which does not change LM
//    steps). Single-threaded. Supports only DENSE_SCHUR, LEVENBERG_MARQUARDT, the trivial loss
//    and analytic Jacobians (constant cameras and intrinsics are fine).
//  - kAuto: kNative when it supports the options, else kCeres.
enum class BundleAdjusterEngine { kAuto, kCeres, kNative };
const char* ToString(BundleAdjusterEngine engine);
// Throws std::invalid_argument listing the known names ("auto", "ceres", "native").
BundleAdjusterEngine BundleAdjusterEngineFromString(const std::string& name);

struct BundleAdjusterOptions {
  BundleAdjusterEngine engine = BundleAdjusterEngine::kAuto;  // optimiser (see above)
  // SPARSE_SCHUR (SuiteSparse), DENSE_SCHUR or ITERATIVE_SCHUR.
  ceres::LinearSolverType linear_solver = ceres::DENSE_SCHUR;
  // ITERATIVE_SCHUR only: JACOBI, SCHUR_JACOBI, CLUSTER_JACOBI or CLUSTER_TRIDIAGONAL.
  ceres::PreconditionerType preconditioner = ceres::SCHUR_JACOBI;
  // ITERATIVE_SCHUR only: form the Schur complement explicitly (faster CG products when the
  // camera blocks are few and dense) instead of applying it implicitly.
  bool use_explicit_schur_complement = false;
  // DENSE_SCHUR: the dense Cholesky of the reduced camera system, EIGEN or LAPACK.
  ceres::DenseLinearAlgebraLibraryType dense_linear_algebra = ceres::EIGEN;
  ceres::TrustRegionStrategyType strategy = ceres::LEVENBERG_MARQUARDT;  // or DOGLEG
  BundleAdjusterLoss loss = BundleAdjusterLoss::kTrivial;                // robust loss
  double loss_scale = 1.0;             // pixels: where the robust loss leaves the quadratic
  int max_iterations = 50;             // trust-region iterations (Ceres' default)
  double function_tolerance = 1e-6;    // relative cost decrease to stop (Ceres' default)
  double gradient_tolerance = 1e-10;   // max-norm of the projected gradient (Ceres' default)
  double parameter_tolerance = 1e-8;   // relative step size to stop (Ceres' default)
  int num_threads = 1;                 // Ceres threads (evaluation and Schur elimination)
  bool use_analytic_jacobians = true;  // false: the autodiff twin (SnavelyReprojectionError)
  bool constant_intrinsics = false;    // true: f, k1, k2 held at their initial values
  std::vector<int> constant_cameras;   // camera indices held constant (e.g. to fix the gauge)
  bool verbose = false;                // Ceres' per-iteration log to stdout
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

struct BundleAdjusterSummary {
  std::string engine;         // "ceres" or "native": the optimiser that ran
  double initial_cost = 0.0;  // Ceres cost (sum rho / 2) at the start
  double final_cost = 0.0;    // Ceres cost at the end
  int iterations = 0;         // trust-region iterations (successful + unsuccessful)
  int successful_iterations = 0;
  bool converged = false;      // Ceres reported convergence (a tolerance was met)
  std::string termination;     // CONVERGENCE, NO_CONVERGENCE, FAILURE, ...
  double setup_seconds = 0.0;  // building the ceres::Problem
  double solve_seconds = 0.0;  // ceres::Solve (Ceres' total time)
  double linear_solver_seconds = 0.0;
  double jacobian_seconds = 0.0;  // residual + Jacobian evaluations
  std::string ceres_report;       // Ceres' one-line summary
  std::string ceres_full_report;  // Ceres' FullReport (timings per stage)
};

// Optimises the cameras and points of `problem` in place. Throws std::invalid_argument when the
// options or the problem fail their Check().
BundleAdjusterSummary SolveBal(BalProblem* problem,
                               const BundleAdjusterOptions& options = BundleAdjusterOptions());

}  // namespace cairn::backend
