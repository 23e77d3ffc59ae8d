// Whitening of residuals, in one place (STYLE.md 2).
//
// A measurement with covariance Sigma contributes |S r|^2 to the cost, where S is the upper-
// triangular square root of the information, S^T S = Sigma^-1. Whitening maps a residual r and
// each of its Jacobian blocks J to
//   r_w = S r,   J_w = S J,
// which Whiten() below does, for every whitened residual of Cairn:
//  - SqrtInformationWeighted: any cost function, a dense S (IMU, pose priors, relative poses);
//  - DiagonalSqrtInformationWeighted: a fixed-size cost function with independent rows,
//    S = diag(w), w_i = 1 / sigma_i (the visual factors of backend::Smoother and global BA, no
//    allocation on that hot path);
//  - frontend::OptimizePose's hand-written residuals (diagonal, as above).
// The factors themselves stay unwhitened and their tests compare raw residuals. Robust losses
// are chosen when the residual block is added.
#pragma once

#include <cstddef>
#include <memory>
#include <utility>

#include <ceres/cost_function.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

namespace cairn::factors {

// S with S^T S = covariance^-1 (upper triangular). Throws std::invalid_argument when `covariance`
// is not square, not symmetric, not finite or not positive definite.
Eigen::MatrixXd SqrtInformationFromCovariance(const Eigen::MatrixXd& covariance);
// S with S^T S = information (upper triangular); same checks.
Eigen::MatrixXd SqrtInformationFromInformation(const Eigen::MatrixXd& information);

// x <- S x for a residual (vector) or a Jacobian block (matrix) x with S's row count. S is a
// dense matrix or a diagonal one (w.asDiagonal(), a row scaling); x may be an Eigen::Map or a
// block expression (Eigen's const-reference idiom for writable temporaries).
template <typename SqrtInformation, typename Derived>
void Whiten(const SqrtInformation& sqrt_information, const Eigen::MatrixBase<Derived>& x) {
  Eigen::MatrixBase<Derived>& out = const_cast<Eigen::MatrixBase<Derived>&>(x);
  out = sqrt_information * out;
}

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

// A `Cost` (a ceres::SizedCostFunction<kRows, kBlocks...>, held by value and built in place)
// whitened by the diagonal S = diag(weights): r_w_i = w_i r_i, J_w = diag(w) J.
template <typename Cost, int kRows, int... kBlocks>
class DiagonalSqrtInformationWeighted final : public ceres::SizedCostFunction<kRows, kBlocks...> {
 public:
  using Weights = Eigen::Matrix<double, kRows, 1>;
  template <typename... Args>
  explicit DiagonalSqrtInformationWeighted(const Weights& weights, Args&&... args)
      : cost_(std::forward<Args>(args)...), weights_(weights) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    if (!cost_.Evaluate(parameters, residuals, jacobians)) return false;
    Whiten(weights_.asDiagonal(), Eigen::Map<Eigen::Matrix<double, kRows, 1>>(residuals));
    if (jacobians != nullptr) {
      WhitenJacobians(jacobians, std::make_index_sequence<sizeof...(kBlocks)>());
    }
    return true;
  }

  const Cost& inner() const { return cost_; }
  const Weights& weights() const { return weights_; }

 private:
  template <std::size_t... kIndex>
  void WhitenJacobians(double** jacobians, std::index_sequence<kIndex...>) const {
    (WhitenJacobian<kBlocks>(jacobians[kIndex]), ...);
  }
  template <int kCols>
  void WhitenJacobian(double* jacobian) const {
    if (jacobian == nullptr) return;
    constexpr int kOrder = kCols == 1 ? Eigen::ColMajor : Eigen::RowMajor;  // Ceres: row-major
    Whiten(weights_.asDiagonal(),
           Eigen::Map<Eigen::Matrix<double, kRows, kCols, kOrder>>(jacobian));
  }

  const Cost cost_;
  const Weights weights_;
};

}  // namespace cairn::factors
