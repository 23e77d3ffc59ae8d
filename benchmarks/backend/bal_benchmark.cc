// cairn_bench_ba: Cairn's bundle adjuster (backend::SolveBal) against a plain Ceres solve of the
// same BAL problem, side by side in one run.
//
//   cairn_bench_ba --problem problem-49-7776-pre.txt [--json] [--threads N] [--iterations N]
//                  [--engine auto|ceres|native] [--solver dense_schur|sparse_schur|iterative_schur]
//                  [--repeats N] [--report]
//
// The "plain" solve is what a user writing a first Ceres bundle adjuster would do, following
// Ceres' examples/simple_bundle_adjuster.cc: one ceres::AutoDiffCostFunction<Functor, 2, 9, 3>
// per observation with the Snavely functor (factors::SnavelyReprojectionError: the residual of
// Ceres' examples/snavely_reprojection_error.h, with a Taylor branch for small rotations), no
// loss, linear solver DENSE_SCHUR as in that example (right for 49 cameras: the 441 x 441
// reduced camera system is small and dense enough that SuiteSparse is not faster; Ceres finds
// the point/camera elimination order itself), every other ceres::Solver::Options field at its
// default (Levenberg-Marquardt, initial trust region 1e4, Jacobi scaling, Eigen dense Cholesky).
//
// Both solves start from the file's parameters and share the SAME stopping criteria: max
// iterations (default 50, Ceres' default), function_tolerance 1e-6, gradient_tolerance 1e-10,
// parameter_tolerance 1e-8 (Ceres' defaults), and the same num_threads. The Cairn solve is
// SolveBal with default options (engine auto -> native for DENSE_SCHUR + trivial loss): the same
// objective and the same Levenberg-Marquardt rules as Ceres (see bundle_adjuster.h), analytic
// Jacobians, points eliminated into a dense camera Schur complement, without Ceres' generic
// per-block machinery. `--engine ceres` runs SolveBal through ceres::Solve instead (analytic
// Jacobians + explicit ordering only) to show how much of the gain that alone gives.
// Times are wall-clock seconds including building the problem, the best of --repeats runs (each
// from the file's parameters); "linsol s" and "eval s" are the solvers' own stage timings.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

#include <ceres/ceres.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "benchmark_main.h"
#include "cairn/backend/bal_problem.h"
#include "cairn/backend/bundle_adjuster.h"
#include "cairn/factors/snavely_reprojection_factor.h"

namespace {

using namespace cairn::backend;  // NOLINT: a benchmark driver

struct Result {
  std::string name, linear_solver, jacobians, termination, report;
  double initial_cost = 0, final_cost = 0, seconds = 0, linear_solver_seconds = 0,
         jacobian_seconds = 0;
  int iterations = 0;
};

Result PlainCeresSolve(BalProblem problem, const BundleAdjusterOptions& stop) {
  const auto t0 = std::chrono::steady_clock::now();
  ceres::Problem ceres_problem;
  for (const BalObservation& o : problem.observations) {
    ceres_problem.AddResidualBlock(cairn::factors::SnavelyReprojectionError::Create(o.uv).release(),
                                   nullptr, problem.camera(o.camera), problem.point(o.point));
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_SCHUR;
  options.max_num_iterations = stop.max_iterations;
  options.function_tolerance = stop.function_tolerance;
  options.gradient_tolerance = stop.gradient_tolerance;
  options.parameter_tolerance = stop.parameter_tolerance;
  options.num_threads = stop.num_threads;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &ceres_problem, &summary);
  Result r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.name = "plain ceres";
  r.linear_solver = "DENSE_SCHUR";
  r.jacobians = "autodiff";
  r.initial_cost = summary.initial_cost;
  r.final_cost = summary.final_cost;
  r.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  r.termination = ceres::TerminationTypeToString(summary.termination_type);
  r.report = summary.FullReport();
  r.linear_solver_seconds = summary.linear_solver_time_in_seconds;
  r.jacobian_seconds =
      summary.jacobian_evaluation_time_in_seconds + summary.residual_evaluation_time_in_seconds;
  return r;
}

Result CairnSolve(BalProblem problem, const BundleAdjusterOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const BundleAdjusterSummary s = SolveBal(&problem, options);
  Result r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.name = "cairn " + s.engine;
  r.linear_solver = ceres::LinearSolverTypeToString(options.linear_solver);
  r.jacobians = options.use_analytic_jacobians ? "analytic" : "autodiff";
  r.initial_cost = s.initial_cost;
  r.final_cost = s.final_cost;
  r.iterations = s.iterations;
  r.termination = s.termination;
  r.report = s.ceres_full_report;
  r.linear_solver_seconds = s.linear_solver_seconds;
  r.jacobian_seconds = s.jacobian_seconds;
  return r;
}

template <typename F>
Result Best(int repeats, F&& solve) {
  Result best = solve();
  for (int k = 1; k < repeats; ++k) {
    const Result r = solve();
    if (r.seconds < best.seconds) best = r;
  }
  return best;
}

int Run(int argc, char** argv) {
  CLI::App app{"BAL bundle adjustment: Cairn vs a plain Ceres solve"};
  std::string path, solver = "dense_schur";
  bool json = false, autodiff = false, report = false, explicit_schur = false;
  std::string dense = "eigen", engine = "auto";
  int threads = 1, iterations = 50, repeats = 3;
  app.add_option("--problem", path, "BAL problem file")->required()->check(CLI::ExistingFile);
  app.add_flag("--json", json, "print JSON instead of a table");
  app.add_option("--threads", threads, "Ceres threads (both solves)")->check(CLI::PositiveNumber);
  app.add_option("--iterations", iterations, "max trust-region iterations (both solves)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--solver", solver, "Cairn's linear solver")
      ->check(CLI::IsMember({"dense_schur", "sparse_schur", "iterative_schur"}));
  app.add_option("--repeats", repeats, "runs per solve; the fastest is reported")
      ->check(CLI::PositiveNumber);
  app.add_flag("--autodiff", autodiff, "Cairn with autodiff Jacobians (ablation)");
  app.add_option("--dense", dense, "Cairn's dense Cholesky (DENSE_SCHUR): eigen or lapack")
      ->check(CLI::IsMember({"eigen", "lapack"}));
  app.add_flag("--explicit-schur", explicit_schur,
               "Cairn's ITERATIVE_SCHUR with an explicit Schur complement");
  app.add_option("--engine", engine, "Cairn's optimiser: auto, ceres or native")
      ->check(CLI::IsMember({"auto", "ceres", "native"}));
  app.add_flag("--report", report, "print both Ceres full reports (timings per stage)");
  CLI11_PARSE(app, argc, argv);

  BalProblem problem;
  try {
    problem = ReadBal(path);
  } catch (const BalError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  BundleAdjusterOptions options;
  options.max_iterations = iterations;
  options.num_threads = threads;
  options.use_analytic_jacobians = !autodiff;
  options.dense_linear_algebra = dense == "lapack" ? ceres::LAPACK : ceres::EIGEN;
  options.use_explicit_schur_complement = explicit_schur;
  options.engine = BundleAdjusterEngineFromString(engine);
  options.linear_solver = solver == "dense_schur"    ? ceres::DENSE_SCHUR
                          : solver == "sparse_schur" ? ceres::SPARSE_SCHUR
                                                     : ceres::ITERATIVE_SCHUR;

  const Result plain = Best(repeats, [&] { return PlainCeresSolve(problem, options); });
  const Result cairn = Best(repeats, [&] { return CairnSolve(problem, options); });
  const double relative_cost_difference = (cairn.final_cost - plain.final_cost) / plain.final_cost;
  const double speed_ratio = plain.seconds / cairn.seconds;

  if (report) {
    std::printf("---- plain ceres\n%s\n---- cairn\n%s\n", plain.report.c_str(),
                cairn.report.c_str());
  }
  if (json) {
    nlohmann::json out;
    out["problem"] = path;
    out["cameras"] = problem.num_cameras();
    out["points"] = problem.num_points();
    out["observations"] = problem.num_observations();
    out["threads"] = threads;
    out["max_iterations"] = iterations;
    for (const Result* r : {&plain, &cairn}) {
      out["solves"].push_back({{"name", r->name},
                               {"linear_solver", r->linear_solver},
                               {"jacobians", r->jacobians},
                               {"initial_cost", r->initial_cost},
                               {"final_cost", r->final_cost},
                               {"iterations", r->iterations},
                               {"seconds", r->seconds},
                               {"linear_solver_seconds", r->linear_solver_seconds},
                               {"evaluation_seconds", r->jacobian_seconds},
                               {"termination", r->termination}});
    }
    out["relative_cost_difference"] = relative_cost_difference;
    out["speed_ratio"] = speed_ratio;
    std::printf("%s\n", out.dump(2).c_str());
    return 0;
  }
  std::printf("%s: %d cameras, %d points, %d observations, %d thread(s), max %d iterations\n",
              path.c_str(), problem.num_cameras(), problem.num_points(), problem.num_observations(),
              threads, iterations);
  std::printf("%-12s %-16s %-9s %14s %14s %6s %9s %9s %9s  %s\n", "solve", "linear solver",
              "jacobians", "initial cost", "final cost", "iters", "time s", "linsol s", "eval s",
              "termination");
  for (const Result* r : {&plain, &cairn}) {
    std::printf("%-12s %-16s %-9s %14.8g %14.8g %6d %9.3f %9.3f %9.3f  %s\n", r->name.c_str(),
                r->linear_solver.c_str(), r->jacobians.c_str(), r->initial_cost, r->final_cost,
                r->iterations, r->seconds, r->linear_solver_seconds, r->jacobian_seconds,
                r->termination.c_str());
  }
  std::printf("relative final-cost difference (cairn - plain) / plain: %+.3e\n",
              relative_cost_difference);
  std::printf("speed ratio (plain time / cairn time): %.2fx\n", speed_ratio);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return cairn::benchmarks::RunOrReport(Run, argc, argv); }
