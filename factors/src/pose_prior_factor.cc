#include "cairn/factors/pose_prior_factor.h"

#include "cairn/factors/pose_manifold.h"
#include "cairn/factors/sqrt_information.h"

namespace cairn::factors {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix7d = Eigen::Matrix<double, 7, 7>;

// ---- SE(3) prior
// ---------------------------------------------------------------------------------

SE3PriorCostFunction::SE3PriorCostFunction(const SE3d& world_from_body_prior)
    : prior_((CheckPoseArgument(world_from_body_prior, "world_from_body_prior"),
              world_from_body_prior)),
      prior_rotation_inverse_(prior_.rotation().Inverse()) {}

bool SE3PriorCostFunction::Evaluate(double const* const* parameters, double* residuals,
                                    double** jacobians) const {
  const SE3d pose = SE3d::FromData(parameters[0]);
  const bool want_jacobian = jacobians != nullptr && jacobians[0] != nullptr;
  Matrix6d d_r_d_pose;
  Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
  r = SE3ChartOffset(prior_, prior_rotation_inverse_, pose, want_jacobian ? &d_r_d_pose : nullptr);
  if (!r.allFinite()) return false;
  if (want_jacobian) LiftSE3Jacobian<6>(d_r_d_pose, parameters[0], jacobians[0]);
  return true;
}

std::unique_ptr<ceres::CostFunction> SE3PriorCostWithInformation(const SE3d& world_from_body_prior,
                                                                 const Matrix6d& information) {
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<SE3PriorCostFunction>(world_from_body_prior),
      SqrtInformationFromInformation(information));
}

std::unique_ptr<ceres::CostFunction> SE3PriorCostWithCovariance(const SE3d& world_from_body_prior,
                                                                const Matrix6d& covariance) {
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<SE3PriorCostFunction>(world_from_body_prior),
      SqrtInformationFromCovariance(covariance));
}

// ---- Sim(3) prior
// --------------------------------------------------------------------------------

Sim3PriorCostFunction::Sim3PriorCostFunction(const Sim3d& world_from_body_prior)
    : prior_((CheckPoseArgument(world_from_body_prior, "world_from_body_prior"),
              world_from_body_prior)),
      prior_rotation_inverse_(prior_.rotation().Inverse()) {}

bool Sim3PriorCostFunction::Evaluate(double const* const* parameters, double* residuals,
                                     double** jacobians) const {
  if (!(parameters[0][7] > 0.0)) return false;
  const Sim3d pose = Sim3d::FromData(parameters[0]);
  const bool want_jacobian = jacobians != nullptr && jacobians[0] != nullptr;
  Matrix7d d_r_d_pose;
  Eigen::Map<Eigen::Matrix<double, 7, 1>> r(residuals);
  r = Sim3ChartOffset(prior_, prior_rotation_inverse_, pose, want_jacobian ? &d_r_d_pose : nullptr);
  if (!r.allFinite()) return false;
  if (want_jacobian) LiftSim3Jacobian<7>(d_r_d_pose, parameters[0], jacobians[0]);
  return true;
}

std::unique_ptr<ceres::CostFunction> Sim3PriorCostWithInformation(
    const Sim3d& world_from_body_prior, const Matrix7d& information) {
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<Sim3PriorCostFunction>(world_from_body_prior),
      SqrtInformationFromInformation(information));
}

std::unique_ptr<ceres::CostFunction> Sim3PriorCostWithCovariance(const Sim3d& world_from_body_prior,
                                                                 const Matrix7d& covariance) {
  return std::make_unique<SqrtInformationWeighted>(
      std::make_unique<Sim3PriorCostFunction>(world_from_body_prior),
      SqrtInformationFromCovariance(covariance));
}

}  // namespace cairn::factors
