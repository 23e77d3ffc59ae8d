#include "cairn/factors/solver_options.h"

#include <stdexcept>

namespace cairn::factors {
namespace {

[[noreturn]] void Bad(const std::string& owner, const std::string& field, const std::string& why) {
  throw std::invalid_argument(owner + "." + field + " " + why);
}

}  // namespace

const char* ToString(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kNone:
      return "none";
    case RobustLoss::kHuber:
      return "huber";
    case RobustLoss::kCauchy:
      return "cauchy";
  }
  return "unknown";
}

RobustLoss RobustLossFromString(const std::string& name) {
  if (name == "none") return RobustLoss::kNone;
  if (name == "huber") return RobustLoss::kHuber;
  if (name == "cauchy") return RobustLoss::kCauchy;
  throw std::invalid_argument("unknown robust loss '" + name + "' (known: none, huber, cauchy)");
}

void SolverOptions::Check(const std::string& owner) const {
  if (max_iterations < 1) Bad(owner, "max_iterations", "must be >= 1");
  if (!(function_tolerance >= 0.0)) Bad(owner, "function_tolerance", "must be >= 0");
  if (!(gradient_tolerance >= 0.0)) Bad(owner, "gradient_tolerance", "must be >= 0");
  if (!(parameter_tolerance >= 0.0)) Bad(owner, "parameter_tolerance", "must be >= 0");
  if (num_threads < 1) Bad(owner, "num_threads", "must be >= 1");
  if (loss != RobustLoss::kNone && loss != RobustLoss::kHuber && loss != RobustLoss::kCauchy) {
    Bad(owner, "loss", "is not a RobustLoss value");
  }
  if (!(loss_scale > 0.0)) Bad(owner, "loss_scale", "must be > 0");
}

void SolverOptions::RequireLinearSolver(
    const std::string& owner, std::initializer_list<ceres::LinearSolverType> allowed) const {
  std::string names;
  for (const ceres::LinearSolverType type : allowed) {
    if (type == linear_solver) return;
    names += (names.empty() ? "" : ", ") + std::string(ceres::LinearSolverTypeToString(type));
  }
  Bad(owner, "linear_solver", "must be one of " + names);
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
