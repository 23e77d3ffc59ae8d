#include "cairn/factors/imu_factor.h"

#include <cmath>
#include <stdexcept>

#include <ceres/autodiff_cost_function.h>

#include "cairn/factors/pose_manifold.h"
#include "cairn/factors/sqrt_information.h"

namespace cairn::factors {
namespace {

const ImuPreintegration& CheckedPreintegration(const ImuPreintegration& preintegration) {
  if (preintegration.num_samples() == 0 || !(preintegration.delta_t() > 0.0)) {
    throw std::invalid_argument("ImuFactor: the preintegration holds no samples");
  }
  return preintegration;
}

const Eigen::Vector3d& CheckedGravity(const Eigen::Vector3d& gravity) {
  if (!gravity.allFinite()) throw std::invalid_argument("ImuFactor: gravity is not finite");
  return gravity;
}

bool ValidQuaternion(const double* q) {
  const double n = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  return std::isfinite(n) && n > 0.0;
}

}  // namespace

ImuFactorMeasurement::ImuFactorMeasurement(const ImuPreintegration& p)
    : delta_t(CheckedPreintegration(p).delta_t()),
      delta_R(p.DeltaR()),
      delta_v(p.DeltaV()),
      delta_p(p.DeltaP()),
      d_R_d_bg(p.d_R_d_bg()),
      d_v_d_bg(p.d_v_d_bg()),
      d_v_d_ba(p.d_v_d_ba()),
      d_p_d_bg(p.d_p_d_bg()),
      d_p_d_ba(p.d_p_d_ba()),
      linearization_bias(p.linearization_bias()) {}

Eigen::Matrix<double, 15, 15> ImuFactorCovariance(const ImuPreintegration& preintegration) {
  Eigen::Matrix<double, 15, 15> cov = Eigen::Matrix<double, 15, 15>::Zero();
  cov.topLeftCorner<9, 9>() = preintegration.Covariance();
  const ImuNoise& n = preintegration.noise();
  const double dt = preintegration.delta_t();
  cov.block<3, 3>(9, 9).diagonal().setConstant(n.gyro_random_walk * n.gyro_random_walk * dt);
  cov.block<3, 3>(12, 12).diagonal().setConstant(n.accel_random_walk * n.accel_random_walk * dt);
  return cov;
}

ImuFactor::ImuFactor(const ImuPreintegration& preintegration, const Eigen::Vector3d& gravity)
    : measurement_(preintegration), gravity_(CheckedGravity(gravity)) {}

std::unique_ptr<ceres::CostFunction> ImuFactor::Create(const ImuPreintegration& preintegration,
                                                       const Eigen::Vector3d& gravity) {
  return std::make_unique<ceres::AutoDiffCostFunction<ImuFactor, 15, 7, 3, 6, 7, 3, 6>>(
      new ImuFactor(preintegration, gravity));
}

ImuCostFunction::ImuCostFunction(const ImuPreintegration& preintegration,
                                 const Eigen::Vector3d& gravity)
    : measurement_(preintegration), gravity_(CheckedGravity(gravity)) {}

bool ImuCostFunction::Evaluate(double const* const* parameters, double* residuals,
                               double** jacobians) const {
  using Eigen::Matrix3d;
  using Eigen::Vector3d;
  if (!ValidQuaternion(parameters[0]) || !ValidQuaternion(parameters[3])) return false;
  const SE3d T_i = SE3d::FromData(parameters[0]);
  const SE3d T_j = SE3d::FromData(parameters[3]);
  const Eigen::Map<const Vector3d> v_i(parameters[1]), v_j(parameters[4]);
  const Eigen::Map<const Vector3d> bg_i(parameters[2]), ba_i(parameters[2] + 3);
  const Eigen::Map<const Vector3d> bg_j(parameters[5]), ba_j(parameters[5] + 3);
  const ImuFactorMeasurement& m = measurement_;
  const double dt = m.delta_t;

  const Vector3d dbg = bg_i - m.linearization_bias.gyro;
  const Vector3d dba = ba_i - m.linearization_bias.accel;
  Matrix3d Jr_correction;  // Jr(d_R_d_bg dbg)
  const SO3d correction = SO3d::Exp(m.d_R_d_bg * dbg, &Jr_correction);
  const SO3d delta_R = m.delta_R * correction;
  const Matrix3d R_i = T_i.rotation().Matrix();
  const Matrix3d R_j = T_j.rotation().Matrix();
  const Matrix3d R_i_t = R_i.transpose();
  const SO3d E = delta_R.Inverse() * T_i.rotation().Inverse() * T_j.rotation();
  Matrix3d Jr_inv;
  const Vector3d r_R = E.Log(&Jr_inv);
  const Vector3d v_body = R_i_t * (v_j - v_i - gravity_ * dt);
  const Vector3d p_body =
      R_i_t * (T_j.translation() - T_i.translation() - v_i * dt - 0.5 * dt * dt * gravity_);

  Eigen::Map<Eigen::Matrix<double, 15, 1>> r(residuals);
  r.segment<3>(0) = r_R;
  r.segment<3>(3) = v_body - (m.delta_v + m.d_v_d_bg * dbg + m.d_v_d_ba * dba);
  r.segment<3>(6) = p_body - (m.delta_p + m.d_p_d_bg * dbg + m.d_p_d_ba * dba);
  r.segment<3>(9) = bg_j - bg_i;
  r.segment<3>(12) = ba_j - ba_i;
  if (jacobians == nullptr) return true;

  using RowMajor3 = Eigen::Matrix<double, 15, 3, Eigen::RowMajor>;
  using RowMajor6 = Eigen::Matrix<double, 15, 6, Eigen::RowMajor>;
  if (jacobians[0] != nullptr) {
    Eigen::Matrix<double, 15, 6> J = Eigen::Matrix<double, 15, 6>::Zero();  // [rho, phi]
    J.block<3, 3>(0, 3) = -Jr_inv * (R_j.transpose() * R_i);
    J.block<3, 3>(3, 3) = SO3d::Hat(v_body);
    J.block<3, 3>(6, 0) = -Matrix3d::Identity();
    J.block<3, 3>(6, 3) = SO3d::Hat(p_body);
    LiftSE3Jacobian<15>(J, parameters[0], jacobians[0]);
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<RowMajor3> J(jacobians[1]);
    J.setZero();
    J.block<3, 3>(3, 0) = -R_i_t;
    J.block<3, 3>(6, 0) = -dt * R_i_t;
  }
  if (jacobians[2] != nullptr) {
    Eigen::Map<RowMajor6> J(jacobians[2]);
    J.setZero();
    J.block<3, 3>(0, 0) = -Jr_inv * E.Matrix().transpose() * Jr_correction * m.d_R_d_bg;
    J.block<3, 3>(3, 0) = -m.d_v_d_bg;
    J.block<3, 3>(3, 3) = -m.d_v_d_ba;
    J.block<3, 3>(6, 0) = -m.d_p_d_bg;
    J.block<3, 3>(6, 3) = -m.d_p_d_ba;
    J.block<6, 6>(9, 0).diagonal().setConstant(-1.0);
  }
  if (jacobians[3] != nullptr) {
    Eigen::Matrix<double, 15, 6> J = Eigen::Matrix<double, 15, 6>::Zero();
    J.block<3, 3>(0, 3) = Jr_inv;
    J.block<3, 3>(6, 0) = R_i_t * R_j;
    LiftSE3Jacobian<15>(J, parameters[3], jacobians[3]);
  }
  if (jacobians[4] != nullptr) {
    Eigen::Map<RowMajor3> J(jacobians[4]);
    J.setZero();
    J.block<3, 3>(3, 0) = R_i_t;
  }
  if (jacobians[5] != nullptr) {
    Eigen::Map<RowMajor6> J(jacobians[5]);
    J.setZero();
    J.block<6, 6>(9, 0).diagonal().setConstant(1.0);
  }
  return true;
}

std::unique_ptr<ceres::CostFunction> MakeImuFactor(const ImuPreintegration& preintegration,
                                                   const Eigen::Vector3d& gravity) {
  auto cost = std::make_unique<ImuCostFunction>(preintegration, gravity);
  return std::make_unique<SqrtInformationWeighted>(
      std::move(cost), SqrtInformationFromCovariance(ImuFactorCovariance(preintegration)));
}

std::unique_ptr<ceres::CostFunction> MakeImuFactorAutoDiff(const ImuPreintegration& preintegration,
                                                           const Eigen::Vector3d& gravity) {
  return std::make_unique<SqrtInformationWeighted>(
      ImuFactor::Create(preintegration, gravity),
      SqrtInformationFromCovariance(ImuFactorCovariance(preintegration)));
}

}  // namespace cairn::factors
