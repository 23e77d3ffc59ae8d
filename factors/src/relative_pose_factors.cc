#include "cairn/factors/relative_pose_factors.h"

#include <cmath>

#include "cairn/factors/pose_manifold.h"
#include "cairn/factors/sqrt_information.h"

namespace cairn::factors {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix7d = Eigen::Matrix<double, 7, 7>;

// ---- Relative SE(3)
// ------------------------------------------------------------------------------

RelativeSE3CostFunction::RelativeSE3CostFunction(const SE3d& i_from_j)
    : j_from_i_measured_((CheckPoseArgument(i_from_j, "i_from_j"), i_from_j.Inverse())) {}

bool RelativeSE3CostFunction::Evaluate(double const* const* parameters, double* residuals,
                                       double** jacobians) const {
  const SE3d world_from_i = SE3d::FromData(parameters[0]);
  const SE3d world_from_j = SE3d::FromData(parameters[1]);
  const SE3d i_from_j = world_from_i.Inverse() * world_from_j;  // A = T_i^-1 T_j
  const SE3d E = j_from_i_measured_ * i_from_j;
  const bool want_jacobians =
      jacobians != nullptr && (jacobians[0] != nullptr || jacobians[1] != nullptr);
  Eigen::Matrix3d jr_inv;
  Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
  r.head<3>() = E.translation();
  r.tail<3>() = E.rotation().Log(want_jacobians ? &jr_inv : nullptr);
  if (!r.allFinite()) return false;
  if (!want_jacobians) return true;

  const Eigen::Matrix3d R_E = E.rotation().Matrix();
  if (jacobians[1] != nullptr) {
    Matrix6d d_r_d_j = Matrix6d::Zero();
    d_r_d_j.topLeftCorner<3, 3>() = R_E;
    d_r_d_j.bottomRightCorner<3, 3>() = jr_inv;
    LiftSE3Jacobian<6>(d_r_d_j, parameters[1], jacobians[1]);
  }
  if (jacobians[0] != nullptr) {
    // -M Ad(A^-1) with Ad(A^-1) = [R_A^T, -R_A^T hat(t_A); 0, R_A^T] and R_E R_A^T = R_Z^T.
    const Eigen::Matrix3d R_A_inv = i_from_j.rotation().Inverse().Matrix();
    const Eigen::Matrix3d R_Z_inv = j_from_i_measured_.rotation().Matrix();
    Matrix6d d_r_d_i;
    d_r_d_i.topLeftCorner<3, 3>() = -R_Z_inv;
    d_r_d_i.topRightCorner<3, 3>() = R_Z_inv * SO3d::Hat(i_from_j.translation());
    d_r_d_i.bottomLeftCorner<3, 3>().setZero();
    d_r_d_i.bottomRightCorner<3, 3>() = -jr_inv * R_A_inv;
    LiftSE3Jacobian<6>(d_r_d_i, parameters[0], jacobians[0]);
  }
  return true;
}

std::unique_ptr<ceres::CostFunction> RelativeSE3CostWithInformation(const SE3d& i_from_j,
                                                                    const Matrix6d& information) {
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<RelativeSE3CostFunction>(i_from_j),
      SqrtInformationFromInformation(information));
}

std::unique_ptr<ceres::CostFunction> RelativeSE3CostWithCovariance(const SE3d& i_from_j,
                                                                   const Matrix6d& covariance) {
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<RelativeSE3CostFunction>(i_from_j),
      SqrtInformationFromCovariance(covariance));
}

// ---- Relative Sim(3)
// -----------------------------------------------------------------------------

RelativeSim3CostFunction::RelativeSim3CostFunction(const Sim3d& i_from_j)
    : j_from_i_measured_((CheckPoseArgument(i_from_j, "i_from_j"), i_from_j.Inverse())) {}

bool RelativeSim3CostFunction::Evaluate(double const* const* parameters, double* residuals,
                                        double** jacobians) const {
  if (!(parameters[0][7] > 0.0) || !(parameters[1][7] > 0.0)) return false;
  const Sim3d world_from_i = Sim3d::FromData(parameters[0]);
  const Sim3d world_from_j = Sim3d::FromData(parameters[1]);
  const Sim3d i_from_j = world_from_i.Inverse() * world_from_j;  // A = S_i^-1 S_j
  const Sim3d E = j_from_i_measured_ * i_from_j;
  const bool want_jacobians =
      jacobians != nullptr && (jacobians[0] != nullptr || jacobians[1] != nullptr);
  Eigen::Matrix3d jr_inv;
  Eigen::Map<Eigen::Matrix<double, 7, 1>> r(residuals);
  r.head<3>() = E.translation();
  r.segment<3>(3) = E.rotation().Log(want_jacobians ? &jr_inv : nullptr);
  r(6) = std::log(E.scale());
  if (!r.allFinite()) return false;
  if (!want_jacobians) return true;

  // M = blockdiag(s_E R_E, Jr^-1(phi_E), 1).
  Matrix7d M = Matrix7d::Zero();
  M.topLeftCorner<3, 3>() = E.scale() * E.rotation().Matrix();
  M.block<3, 3>(3, 3) = jr_inv;
  M(6, 6) = 1.0;
  if (jacobians[1] != nullptr) LiftSim3Jacobian<7>(M, parameters[1], jacobians[1]);
  if (jacobians[0] != nullptr) {
    const Matrix7d d_r_d_i = -M * i_from_j.Inverse().Adjoint();
    LiftSim3Jacobian<7>(d_r_d_i, parameters[0], jacobians[0]);
  }
  return true;
}

std::unique_ptr<ceres::CostFunction> RelativeSim3CostWithInformation(const Sim3d& i_from_j,
                                                                     const Matrix7d& information) {
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<RelativeSim3CostFunction>(i_from_j),
      SqrtInformationFromInformation(information));
}

std::unique_ptr<ceres::CostFunction> RelativeSim3CostWithCovariance(const Sim3d& i_from_j,
                                                                    const Matrix7d& covariance) {
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<RelativeSim3CostFunction>(i_from_j),
      SqrtInformationFromCovariance(covariance));
}

}  // namespace cairn::factors
