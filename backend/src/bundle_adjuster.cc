#include "cairn/backend/bundle_adjuster.h"

#include <chrono>
#include <memory>
#include <stdexcept>

#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/ordered_groups.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include "bal_native_solver.h"
#include "cairn/core/check.h"
#include "cairn/core/enum_names.h"
#include "cairn/factors/snavely_reprojection_factor.h"

namespace cairn::backend {

namespace {
constexpr core::EnumNames<BundleAdjusterLoss, 3> kLossNames(
    "loss", {{{BundleAdjusterLoss::kTrivial, "trivial"},
              {BundleAdjusterLoss::kHuber, "huber"},
              {BundleAdjusterLoss::kCauchy, "cauchy"}}});
}  // namespace

const char* ToString(BundleAdjusterLoss loss) { return kLossNames.ToString(loss); }

BundleAdjusterLoss BundleAdjusterLossFromString(const std::string& name) {
  return kLossNames.FromString(name);
}

namespace {
constexpr core::EnumNames<BundleAdjusterEngine, 3> kEngineNames(
    "engine", {{{BundleAdjusterEngine::kAuto, "auto"},
                {BundleAdjusterEngine::kCeres, "ceres"},
                {BundleAdjusterEngine::kNative, "native"}}});
}  // namespace

const char* ToString(BundleAdjusterEngine engine) { return kEngineNames.ToString(engine); }

BundleAdjusterEngine BundleAdjusterEngineFromString(const std::string& name) {
  return kEngineNames.FromString(name);
}

void BundleAdjusterOptions::Check() const {
  core::Require(linear_solver == ceres::SPARSE_SCHUR || linear_solver == ceres::DENSE_SCHUR ||
                    linear_solver == ceres::ITERATIVE_SCHUR,
                "linear_solver must be SPARSE_SCHUR, DENSE_SCHUR or ITERATIVE_SCHUR");
  core::Require(
      preconditioner == ceres::JACOBI || preconditioner == ceres::SCHUR_JACOBI ||
          preconditioner == ceres::CLUSTER_JACOBI || preconditioner == ceres::CLUSTER_TRIDIAGONAL,
      "preconditioner must be JACOBI, SCHUR_JACOBI, CLUSTER_JACOBI or CLUSTER_TRIDIAGONAL");
  core::Require(dense_linear_algebra == ceres::EIGEN || dense_linear_algebra == ceres::LAPACK,
                "dense_linear_algebra must be EIGEN or LAPACK");
  core::Require(strategy == ceres::LEVENBERG_MARQUARDT || strategy == ceres::DOGLEG,
                "strategy must be LEVENBERG_MARQUARDT or DOGLEG");
  core::Require(loss_scale > 0.0, "loss_scale must be > 0");
  core::Require(max_iterations >= 0, "max_iterations must be >= 0");
  core::Require(function_tolerance >= 0.0, "function_tolerance must be >= 0");
  core::Require(gradient_tolerance >= 0.0, "gradient_tolerance must be >= 0");
  core::Require(parameter_tolerance >= 0.0, "parameter_tolerance must be >= 0");
  core::Require(num_threads >= 1, "num_threads must be >= 1");
  core::Require(engine != BundleAdjusterEngine::kNative || internal::NativeSolverSupports(*this),
                "engine: native supports only linear_solver DENSE_SCHUR, strategy "
                "LEVENBERG_MARQUARDT, loss trivial and use_analytic_jacobians");
}

BundleAdjusterSummary SolveBal(BalProblem* problem, const BundleAdjusterOptions& options) {
  using Clock = std::chrono::steady_clock;
  options.Check();
  if (problem == nullptr) throw std::invalid_argument("problem must not be null");
  problem->Check();
  for (const int i : options.constant_cameras) {
    if (i < 0 || i >= problem->num_cameras()) {
      throw std::invalid_argument("constant_cameras: index " + std::to_string(i) + " out of range");
    }
  }
  if (options.engine == BundleAdjusterEngine::kNative ||
      (options.engine == BundleAdjusterEngine::kAuto && internal::NativeSolverSupports(options))) {
    BundleAdjusterSummary summary = internal::SolveBalNative(problem, options);
    summary.engine = "native";
    return summary;
  }
  const auto t0 = Clock::now();

  ceres::Problem::Options problem_options;
  // One loss object for every residual block, owned here (Ceres must not delete it n times).
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem ceres_problem(problem_options);
  std::unique_ptr<ceres::LossFunction> loss;
  switch (options.loss) {
    case BundleAdjusterLoss::kTrivial:
      break;
    case BundleAdjusterLoss::kHuber:
      loss = std::make_unique<ceres::HuberLoss>(options.loss_scale);
      break;
    case BundleAdjusterLoss::kCauchy:
      loss = std::make_unique<ceres::CauchyLoss>(options.loss_scale);
      break;
  }
  for (const BalObservation& o : problem->observations) {
    ceres::CostFunction* cost =
        options.use_analytic_jacobians
            ? static_cast<ceres::CostFunction*>(new factors::SnavelyReprojectionCostFunction(o.uv))
            : factors::SnavelyReprojectionError::Create(o.uv).release();
    ceres_problem.AddResidualBlock(cost, loss.get(), problem->camera(o.camera),
                                   problem->point(o.point));
  }
  // Points first (eliminated), cameras second. Blocks without observations are not in the
  // problem and are left untouched.
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (int j = 0; j < problem->num_points(); ++j) {
    if (ceres_problem.HasParameterBlock(problem->point(j))) {
      ordering->AddElementToGroup(problem->point(j), 0);
    }
  }
  ceres::SubsetManifold intrinsics_fixed(kBalCameraSize, {6, 7, 8});
  for (int i = 0; i < problem->num_cameras(); ++i) {
    double* cam = problem->camera(i);
    if (!ceres_problem.HasParameterBlock(cam)) continue;
    ordering->AddElementToGroup(cam, 1);
    if (options.constant_intrinsics) ceres_problem.SetManifold(cam, &intrinsics_fixed);
  }
  for (const int i : options.constant_cameras) {
    if (ceres_problem.HasParameterBlock(problem->camera(i))) {
      ceres_problem.SetParameterBlockConstant(problem->camera(i));
    }
  }

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = options.linear_solver;
  solver_options.preconditioner_type = options.preconditioner;
  solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  solver_options.dense_linear_algebra_library_type = options.dense_linear_algebra;
  solver_options.use_explicit_schur_complement = options.use_explicit_schur_complement;
  solver_options.trust_region_strategy_type = options.strategy;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.num_threads = options.num_threads;
  solver_options.linear_solver_ordering.reset(ordering);
  solver_options.minimizer_progress_to_stdout = options.verbose;
  solver_options.logging_type = options.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  const auto t1 = Clock::now();

  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver_options, &ceres_problem, &ceres_summary);

  BundleAdjusterSummary summary;
  summary.engine = "ceres";
  summary.initial_cost = ceres_summary.initial_cost;
  summary.final_cost = ceres_summary.final_cost;
  summary.successful_iterations = ceres_summary.num_successful_steps;
  summary.iterations = ceres_summary.num_successful_steps + ceres_summary.num_unsuccessful_steps;
  summary.converged = ceres_summary.termination_type == ceres::CONVERGENCE;
  summary.termination = ceres::TerminationTypeToString(ceres_summary.termination_type);
  summary.setup_seconds = std::chrono::duration<double>(t1 - t0).count();
  summary.solve_seconds = ceres_summary.total_time_in_seconds;
  summary.linear_solver_seconds = ceres_summary.linear_solver_time_in_seconds;
  summary.jacobian_seconds = ceres_summary.jacobian_evaluation_time_in_seconds +
                             ceres_summary.residual_evaluation_time_in_seconds;
  summary.ceres_report = ceres_summary.BriefReport();
  summary.ceres_full_report = ceres_summary.FullReport();
  return summary;
}

}  // namespace cairn::backend
