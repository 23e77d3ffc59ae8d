// Whitening of residuals, in one place (STYLE.md 2).
//
// A measurement with covariance Sigma contributes |S r|^2 to the cost, where S is the upper-
// triangular square root of the information, S^T S = Sigma^-1. SqrtInformationWeighted wraps any
// cost function and returns r_w = S r and J_w = S J, so the factors themselves stay unwhitened and
// their tests compare raw residuals. Robust losses are chosen when the residual block is added.
#pragma once

#include <memory>

#include <ceres/cost_function.h>

#include <Eigen/Core>

namespace cairn::factors {

// S with S^T S = covariance^-1 (upper triangular). Throws std::invalid_argument when `covariance`
// is not square, not symmetric, not finite or not positive definite.
Eigen::MatrixXd SqrtInformationFromCovariance(const Eigen::MatrixXd& covariance);
// S with S^T S = information (upper triangular); same checks.
Eigen::MatrixXd SqrtInformationFromInformation(const Eigen::MatrixXd& information);

class SqrtInformationWeighted final : public ceres::CostFunction {
 public:
  // `sqrt_information` must be num_residuals x num_residuals of `cost` (std::invalid_argument
  // otherwise).
  SqrtInformationWeighted(std::unique_ptr<ceres::CostFunction> cost,
                          Eigen::MatrixXd sqrt_information);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  const ceres::CostFunction& inner() const { return *cost_; }
  const Eigen::MatrixXd& sqrt_information() const { return sqrt_information_; }

 private:
  std::unique_ptr<ceres::CostFunction> cost_;
  Eigen::MatrixXd sqrt_information_;
};

}  // namespace cairn::factors
