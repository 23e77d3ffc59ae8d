#include "cairn/factors/solver_options.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace cairn::factors {
namespace {

using ::testing::HasSubstr;

TEST(SolverOptions, DefaultsPassAndBadFieldsAreNamedWithTheOwner) {
  EXPECT_NO_THROW(SolverOptions().Check("Owner.solver"));
  auto expect_bad = [](auto mutate, const std::string& field) {
    SolverOptions o;
    mutate(o);
    try {
      o.Check("Owner.solver");
      ADD_FAILURE() << "no exception for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("Owner.solver." + field));
    }
  };
  expect_bad([](SolverOptions& o) { o.max_iterations = 0; }, "max_iterations");
  expect_bad([](SolverOptions& o) { o.function_tolerance = -1e-3; }, "function_tolerance");
  expect_bad([](SolverOptions& o) { o.gradient_tolerance = std::nan(""); }, "gradient_tolerance");
  expect_bad([](SolverOptions& o) { o.parameter_tolerance = -1.0; }, "parameter_tolerance");
  expect_bad([](SolverOptions& o) { o.num_threads = 0; }, "num_threads");
  expect_bad([](SolverOptions& o) { o.loss = static_cast<RobustLoss>(7); }, "loss");
  expect_bad([](SolverOptions& o) { o.loss_scale = 0.0; }, "loss_scale");
}

TEST(SolverOptions, LinearSolverMustBeOneTheOwnerAccepts) {
  SolverOptions o;
  o.linear_solver = ceres::SPARSE_SCHUR;
  EXPECT_NO_THROW(o.RequireLinearSolver("X", {ceres::DENSE_SCHUR, ceres::SPARSE_SCHUR}));
  o.linear_solver = ceres::DENSE_QR;
  try {
    o.RequireLinearSolver("X", {ceres::DENSE_SCHUR, ceres::SPARSE_SCHUR});
    ADD_FAILURE() << "DENSE_QR accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("X.linear_solver must be one of DENSE_SCHUR, SPARSE_SCHUR"));
  }
}

TEST(SolverOptions, CeresOptionsCarryEveryField) {
  SolverOptions o;
  o.max_iterations = 17;
  o.function_tolerance = 1e-5;
  o.gradient_tolerance = 1e-9;
  o.parameter_tolerance = 1e-7;
  o.linear_solver = ceres::SPARSE_SCHUR;
  o.num_threads = 3;
  const ceres::Solver::Options c = ToCeresSolverOptions(o);
  EXPECT_EQ(c.max_num_iterations, 17);
  EXPECT_EQ(c.function_tolerance, 1e-5);
  EXPECT_EQ(c.gradient_tolerance, 1e-9);
  EXPECT_EQ(c.parameter_tolerance, 1e-7);
  EXPECT_EQ(c.linear_solver_type, ceres::SPARSE_SCHUR);
  EXPECT_EQ(c.num_threads, 3);
  EXPECT_EQ(c.logging_type, ceres::SILENT);
}

TEST(SolverOptions, LossesFollowCeresConventions) {
  EXPECT_EQ(MakeLossFunction(RobustLoss::kNone, 1.0), nullptr);
  double rho[3];
  // Huber, b = 2: rho(s) = s inside b^2 = 4, 2 b sqrt(s) - b^2 beyond.
  MakeLossFunction(RobustLoss::kHuber, 2.0)->Evaluate(9.0, rho);
  EXPECT_DOUBLE_EQ(rho[0], 2.0 * 2.0 * 3.0 - 4.0);
  MakeLossFunction(RobustLoss::kHuber, 2.0)->Evaluate(1.0, rho);
  EXPECT_DOUBLE_EQ(rho[0], 1.0);
  // Cauchy, b = 2: rho(s) = b^2 log(1 + s / b^2).
  MakeLossFunction(RobustLoss::kCauchy, 2.0)->Evaluate(4.0, rho);
  EXPECT_DOUBLE_EQ(rho[0], 4.0 * std::log(2.0));
}

TEST(SolverOptions, RobustLossNamesRoundTrip) {
  for (RobustLoss l : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
    EXPECT_EQ(RobustLossFromString(ToString(l)), l);
  }
  try {
    RobustLossFromString("tukey");
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("none, huber, cauchy"));
  }
}

}  // namespace
}  // namespace cairn::factors
