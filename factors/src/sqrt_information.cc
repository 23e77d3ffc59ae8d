#include "cairn/factors/sqrt_information.h"

#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace cairn::factors {
namespace {

Eigen::MatrixXd UpperCholesky(const Eigen::MatrixXd& m, const char* what) {
  if (m.rows() != m.cols() || m.rows() == 0) {
    std::ostringstream msg;
    msg << what << " must be square and non-empty, got " << m.rows() << "x" << m.cols();
    throw std::invalid_argument(msg.str());
  }
  if (!m.allFinite()) throw std::invalid_argument(std::string(what) + " has non-finite entries");
  if (!m.isApprox(m.transpose(), 1e-9) && (m - m.transpose()).cwiseAbs().maxCoeff() > 1e-12) {
    throw std::invalid_argument(std::string(what) + " is not symmetric");
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (m + m.transpose()));
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument(std::string(what) + " is not positive definite");
  }
  return llt.matrixU();
}

}  // namespace

Eigen::MatrixXd SqrtInformationFromCovariance(const Eigen::MatrixXd& covariance) {
  UpperCholesky(covariance, "covariance");  // validates
  const Eigen::MatrixXd information =
      covariance.ldlt().solve(Eigen::MatrixXd::Identity(covariance.rows(), covariance.cols()));
  return UpperCholesky(information, "information (inverse covariance)");
}

Eigen::MatrixXd SqrtInformationFromInformation(const Eigen::MatrixXd& information) {
  return UpperCholesky(information, "information");
}

SqrtInformationWeighted::SqrtInformationWeighted(std::unique_ptr<ceres::CostFunction> cost,
                                                 Eigen::MatrixXd sqrt_information)
    : cost_(std::move(cost)), sqrt_information_(std::move(sqrt_information)) {
  if (cost_ == nullptr) throw std::invalid_argument("SqrtInformationWeighted: null cost function");
  const int n = cost_->num_residuals();
  if (sqrt_information_.rows() != n || sqrt_information_.cols() != n) {
    std::ostringstream msg;
    msg << "SqrtInformationWeighted: sqrt_information is " << sqrt_information_.rows() << "x"
        << sqrt_information_.cols() << " but the cost function has " << n << " residuals";
    throw std::invalid_argument(msg.str());
  }
  if (!sqrt_information_.allFinite()) {
    throw std::invalid_argument("SqrtInformationWeighted: sqrt_information is not finite");
  }
  set_num_residuals(n);
  *mutable_parameter_block_sizes() = cost_->parameter_block_sizes();
}

bool SqrtInformationWeighted::Evaluate(double const* const* parameters, double* residuals,
                                       double** jacobians) const {
  if (!cost_->Evaluate(parameters, residuals, jacobians)) return false;
  const int n = num_residuals();
  Whiten(sqrt_information_, Eigen::Map<Eigen::VectorXd>(residuals, n));
  if (jacobians != nullptr) {
    const auto& sizes = parameter_block_sizes();
    for (size_t i = 0; i < sizes.size(); ++i) {
      if (jacobians[i] == nullptr) continue;
      Whiten(sqrt_information_,
             Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
                 jacobians[i], n, sizes[i]));
    }
  }
  return true;
}

}  // namespace cairn::factors
