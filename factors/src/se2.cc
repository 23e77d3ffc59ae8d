#include "cairn/factors/se2.h"

#include <stdexcept>

#include "cairn/factors/sqrt_information.h"

namespace cairn::factors {
namespace {

using RowMajor3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using RowMajor43 = Eigen::Matrix<double, 4, 3, Eigen::RowMajor>;

bool AllFinite(const double* x) {
  return std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(x[2]);
}

// dR/dtheta = [[-s, -c], [c, -s]].
Eigen::Matrix2d RotationDerivative(double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  Eigen::Matrix2d dR;
  dR << -s, -c, c, -s;
  return dR;
}

}  // namespace

bool SE2Manifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Eigen::Vector2d t =
      Eigen::Vector2d(x[0], x[1]) + Rotation2(x[2]) * Eigen::Vector2d(delta[0], delta[1]);
  x_plus_delta[0] = t.x();
  x_plus_delta[1] = t.y();
  x_plus_delta[2] = WrapAngle(x[2] + delta[2]);
  return AllFinite(x_plus_delta);
}

bool SE2Manifold::PlusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<RowMajor3> J(jacobian);
  J.setIdentity();
  J.topLeftCorner<2, 2>() = Rotation2(x[2]);
  return true;
}

bool SE2Manifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  const Eigen::Vector2d d = Rotation2(x[2]).transpose() * Eigen::Vector2d(y[0] - x[0], y[1] - x[1]);
  y_minus_x[0] = d.x();
  y_minus_x[1] = d.y();
  y_minus_x[2] = WrapAngle(y[2] - x[2]);
  return AllFinite(y_minus_x);
}

bool SE2Manifold::MinusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<RowMajor3> J(jacobian);
  J.setIdentity();
  J.topLeftCorner<2, 2>() = Rotation2(x[2]).transpose();
  return true;
}

void CheckPoseArgument(const SE2d& pose, const std::string& field) {
  if (!pose.translation.allFinite() || !std::isfinite(pose.angle)) {
    throw std::invalid_argument(field + " has non-finite entries");
  }
}

// ---- Relative SE(2)

RelativeSE2CostFunction::RelativeSE2CostFunction(const SE2d& i_from_j)
    : i_from_j_((CheckPoseArgument(i_from_j, "i_from_j"), i_from_j)) {}

bool RelativeSE2CostFunction::Evaluate(double const* const* parameters, double* residuals,
                                       double** jacobians) const {
  const double* pi = parameters[0];
  const double* pj = parameters[1];
  if (!AllFinite(pi) || !AllFinite(pj)) return false;
  const Eigen::Vector2d d(pj[0] - pi[0], pj[1] - pi[1]);
  const Eigen::Matrix2d Rz_t = i_from_j_.Rotation().transpose();
  const Eigen::Matrix2d Ri_t = Rotation2(pi[2]).transpose();
  Eigen::Map<Eigen::Vector3d> r(residuals);
  r.head<2>() = Rz_t * (Ri_t * d - i_from_j_.translation);
  r(2) = WrapAngle(pj[2] - pi[2] - i_from_j_.angle);
  if (jacobians == nullptr) return true;
  const Eigen::Matrix2d A = Rz_t * Ri_t;
  if (jacobians[0] != nullptr) {
    Eigen::Map<RowMajor3> J(jacobians[0]);
    J.setZero();
    J.topLeftCorner<2, 2>() = -A;
    J.block<2, 1>(0, 2) = Rz_t * (RotationDerivative(pi[2]).transpose() * d);
    J(2, 2) = -1.0;
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<RowMajor3> J(jacobians[1]);
    J.setZero();
    J.topLeftCorner<2, 2>() = A;
    J(2, 2) = 1.0;
  }
  return true;
}

std::unique_ptr<ceres::CostFunction> RelativeSE2CostWithInformation(
    const SE2d& i_from_j, const Eigen::Matrix3d& information) {
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<RelativeSE2CostFunction>(i_from_j),
      SqrtInformationFromInformation(information));
}

// ---- Chordal SE(2)

ChordalSE2CostFunction::ChordalSE2CostFunction(const SE2d& i_from_j)
    : i_from_j_((CheckPoseArgument(i_from_j, "i_from_j"), i_from_j)) {}

bool ChordalSE2CostFunction::Evaluate(double const* const* parameters, double* residuals,
                                      double** jacobians) const {
  const double* pi = parameters[0];
  const double* pj = parameters[1];
  if (!AllFinite(pi) || !AllFinite(pj)) return false;
  const double a = pi[2] + i_from_j_.angle;
  const double ca = std::cos(a), sa = std::sin(a);
  const double cj = std::cos(pj[2]), sj = std::sin(pj[2]);
  Eigen::Map<Eigen::Vector4d> r(residuals);
  r.head<2>() =
      Eigen::Vector2d(pj[0] - pi[0], pj[1] - pi[1]) - Rotation2(pi[2]) * i_from_j_.translation;
  r(2) = cj - ca;
  r(3) = sj - sa;
  if (jacobians == nullptr) return true;
  if (jacobians[0] != nullptr) {
    Eigen::Map<RowMajor43> J(jacobians[0]);
    J.setZero();
    J.topLeftCorner<2, 2>() = -Eigen::Matrix2d::Identity();
    J.block<2, 1>(0, 2) = -(RotationDerivative(pi[2]) * i_from_j_.translation);
    J(2, 2) = sa;
    J(3, 2) = -ca;
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<RowMajor43> J(jacobians[1]);
    J.setZero();
    J.topLeftCorner<2, 2>().setIdentity();
    J(2, 2) = -sj;
    J(3, 2) = cj;
  }
  return true;
}

std::unique_ptr<ceres::CostFunction> ChordalSE2CostWithWeights(const SE2d& i_from_j, double tau,
                                                               double kappa) {
  if (!(tau > 0.0) || !std::isfinite(tau) || !(kappa > 0.0) || !std::isfinite(kappa)) {
    throw std::invalid_argument("chordal SE(2) cost: weights tau " + std::to_string(tau) +
                                " and kappa " + std::to_string(kappa) + " must be finite and > 0");
  }
  const double wt = std::sqrt(tau), wr = std::sqrt(2.0 * kappa);
  using Weighted = DiagonalSqrtInformationWeighted<ChordalSE2CostFunction, 4, 3, 3>;
  return std::make_unique<Weighted>(Weighted::Weights(wt, wt, wr, wr), i_from_j);
}

}  // namespace cairn::factors
