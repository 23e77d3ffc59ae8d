#include "cairn/factors/solver_options.h"

#include <stdexcept>

#include "cairn/core/check.h"
#include "cairn/core/enum_names.h"

namespace cairn::factors {

constexpr core::EnumNames<RobustLoss, 3> kRobustLossNames("robust loss",
                                                          {{{RobustLoss::kNone, "none"},
                                                            {RobustLoss::kHuber, "huber"},
                                                            {RobustLoss::kCauchy, "cauchy"}}});

const char* ToString(RobustLoss loss) { return kRobustLossNames.ToString(loss); }
RobustLoss RobustLossFromString(const std::string& name) {
  return kRobustLossNames.FromString(name);
}

void SolverOptions::Check(const std::string& owner) const {
  const core::Checker check(owner);
  if (max_iterations < 1) check.Fail("max_iterations must be >= 1");
  if (!(function_tolerance >= 0.0)) check.Fail("function_tolerance must be >= 0");
  if (!(gradient_tolerance >= 0.0)) check.Fail("gradient_tolerance must be >= 0");
  if (!(parameter_tolerance >= 0.0)) check.Fail("parameter_tolerance must be >= 0");
  if (num_threads < 1) check.Fail("num_threads must be >= 1");
  if (loss != RobustLoss::kNone && loss != RobustLoss::kHuber && loss != RobustLoss::kCauchy) {
    check.Fail("loss is not a RobustLoss value");
  }
  if (!(loss_scale > 0.0)) check.Fail("loss_scale must be > 0");
}

void SolverOptions::RequireLinearSolver(
    const std::string& owner, std::initializer_list<ceres::LinearSolverType> allowed) const {
  std::string names;
  for (const ceres::LinearSolverType type : allowed) {
    if (type == linear_solver) return;
    names += (names.empty() ? "" : ", ") + std::string(ceres::LinearSolverTypeToString(type));
  }
  core::Checker(owner).Fail("linear_solver must be one of " + names);
}

ceres::Solver::Options ToCeresSolverOptions(const SolverOptions& options) {
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = options.linear_solver;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.num_threads = options.num_threads;
  solver_options.logging_type = ceres::SILENT;
  return solver_options;
}

std::unique_ptr<ceres::LossFunction> MakeLossFunction(RobustLoss loss, double scale) {
  switch (loss) {
    case RobustLoss::kNone:
      return nullptr;
    case RobustLoss::kHuber:
      return std::make_unique<ceres::HuberLoss>(scale);
    case RobustLoss::kCauchy:
      return std::make_unique<ceres::CauchyLoss>(scale);
  }
  return nullptr;
}

}  // namespace cairn::factors
