// IMU factor between two keyframe states (Forster et al., TRO 2017; see imu_preintegration.h
// for the preintegrated measurements and their bias Jacobians).
//
// Parameter blocks (6):
//   pose_i [7]  world_from_body at t_i, [qx qy qz qw tx ty tz] (SE3Manifold, tangent [rho; phi])
//   v_i    [3]  body velocity at t_i in the world frame [m/s]
//   bias_i [6]  [b_g (rad/s); b_a (m/s^2)] at t_i
//   pose_j [7], v_j [3], bias_j [6]  the same at t_j = t_i + delta_t.
// Residual (15) = [r_R, r_v, r_p, r_bg, r_ba], with delta_bg = b_g,i - b_bar_g and
// delta_ba = b_a,i - b_bar_a measured from the preintegration's linearisation bias b_bar:
//   r_R  = Log( (DeltaR Exp(d_R_d_bg delta_bg))^T R_i^T R_j )
//   r_v  = R_i^T (v_j - v_i - g delta_t) - (DeltaV + d_v_d_bg delta_bg + d_v_d_ba delta_ba)
//   r_p  = R_i^T (p_j - p_i - v_i delta_t - 1/2 g delta_t^2)
//          - (DeltaP + d_p_d_bg delta_bg + d_p_d_ba delta_ba)
//   r_bg = b_g,j - b_g,i,   r_ba = b_a,j - b_a,i   (bias random walk)
// Gravity g is in the world frame (default (0, 0, -9.81) m/s^2).
//
// Tangent Jacobians (right perturbations; E = DeltaR(b)^T R_i^T R_j, Jr^-1 = Jr^-1(r_R)):
//   d r_R / d phi_i = -Jr^-1 R_j^T R_i          d r_R / d phi_j = Jr^-1
//   d r_R / d b_g,i = -Jr^-1 E^T Jr(d_R_d_bg delta_bg) d_R_d_bg
//   d r_v / d phi_i = hat(R_i^T (v_j - v_i - g dt)),   d r_v / d v_i = -R_i^T,  d r_v / d v_j =
//   R_i^T d r_p / d rho_i = -I,  d r_p / d phi_i = hat(R_i^T (p_j - p_i - v_i dt - g dt^2 / 2)), d
//   r_p / d rho_j = R_i^T R_j,  d r_p / d v_i = -R_i^T dt d r_v / d b_i = -[d_v_d_bg, d_v_d_ba],  d
//   r_p / d b_i = -[d_p_d_bg, d_p_d_ba] d r_b / d b_i = -I,  d r_b / d b_j = I.
// ImuCostFunction (analytic) writes the pose blocks through LiftSE3Jacobian; ImuFactor is the
// autodiff twin. Both are unwhitened; MakeImuFactor() / MakeImuFactorAutoDiff() return them
// whitened with the 15x15 covariance of ImuFactorCovariance().
#pragma once

#include <memory>

#include <ceres/cost_function.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "cairn/factors/imu_preintegration.h"
#include "cairn/factors/se3.h"
#include "cairn/factors/so3.h"

namespace cairn::factors {

// What the factor needs from a preintegration (the samples are not copied).
struct ImuFactorMeasurement {
  // Throws std::invalid_argument when `preintegration` holds no samples.
  explicit ImuFactorMeasurement(const ImuPreintegration& preintegration);

  double delta_t;
  SO3d delta_R;
  Eigen::Vector3d delta_v, delta_p;
  Eigen::Matrix3d d_R_d_bg, d_v_d_bg, d_v_d_ba, d_p_d_bg, d_p_d_ba;
  ImuBias linearization_bias;
};

// Covariance of the residual: blockdiag(preintegration.Covariance() [dphi, dv, dp],
// gyro_random_walk^2 delta_t I3, accel_random_walk^2 delta_t I3). The correlation between the
// preintegrated noise and the bias drift within the interval is neglected.
Eigen::Matrix<double, 15, 15> ImuFactorCovariance(const ImuPreintegration& preintegration);

// The 15 residuals of the header comment for gravity `g` (world frame), on raw parameter blocks;
// shared by ImuFactor and ImuGravityFactor (imu_gravity_factor.h).
template <typename T>
bool ImuResidual(const ImuFactorMeasurement& m, const T* pose_i, const T* vel_i, const T* bias_i,
                 const T* pose_j, const T* vel_j, const T* bias_j, const Eigen::Matrix<T, 3, 1>& g,
                 T* residuals) {
  using Vector3 = Eigen::Matrix<T, 3, 1>;
  using Matrix3 = Eigen::Matrix<T, 3, 3>;
  const SE3<T> T_i = SE3<T>::FromData(pose_i);
  const SE3<T> T_j = SE3<T>::FromData(pose_j);
  const Eigen::Map<const Vector3> v_i(vel_i), v_j(vel_j);
  const Eigen::Map<const Vector3> bg_i(bias_i), ba_i(bias_i + 3);
  const Eigen::Map<const Vector3> bg_j(bias_j), ba_j(bias_j + 3);
  const Vector3 dbg = bg_i - m.linearization_bias.gyro.cast<T>();
  const Vector3 dba = ba_i - m.linearization_bias.accel.cast<T>();
  const Matrix3 d_R_d_bg = m.d_R_d_bg.cast<T>();
  const SO3<T> delta_R = m.delta_R.Cast<T>() * SO3<T>::Exp(Vector3(d_R_d_bg * dbg));
  const Vector3 delta_v =
      m.delta_v.cast<T>() + m.d_v_d_bg.cast<T>() * dbg + m.d_v_d_ba.cast<T>() * dba;
  const Vector3 delta_p =
      m.delta_p.cast<T>() + m.d_p_d_bg.cast<T>() * dbg + m.d_p_d_ba.cast<T>() * dba;
  const SO3<T> R_i_inv = T_i.rotation().Inverse();
  const T dt(m.delta_t);
  Eigen::Map<Eigen::Matrix<T, 15, 1>> r(residuals);
  r.template segment<3>(0) = (delta_R.Inverse() * R_i_inv * T_j.rotation()).Log();
  r.template segment<3>(3) = R_i_inv * Vector3(v_j - v_i - g * dt) - delta_v;
  r.template segment<3>(6) =
      R_i_inv * Vector3(T_j.translation() - T_i.translation() - v_i * dt - T(0.5) * g * dt * dt) -
      delta_p;
  r.template segment<3>(9) = bg_j - bg_i;
  r.template segment<3>(12) = ba_j - ba_i;
  return true;
}

// The factor as a functor: the autodiff twin of ImuCostFunction.
class ImuFactor {
 public:
  static constexpr int kNumResiduals = 15;

  // Throws std::invalid_argument for an empty preintegration or a non-finite gravity.
  explicit ImuFactor(const ImuPreintegration& preintegration,
                     const Eigen::Vector3d& gravity = DefaultGravity());

  // ceres::AutoDiffCostFunction<ImuFactor, 15, 7, 3, 6, 7, 3, 6> (unwhitened).
  static std::unique_ptr<ceres::CostFunction> Create(
      const ImuPreintegration& preintegration, const Eigen::Vector3d& gravity = DefaultGravity());

  template <typename T>
  bool operator()(const T* pose_i, const T* vel_i, const T* bias_i, const T* pose_j, const T* vel_j,
                  const T* bias_j, T* residuals) const {
    return ImuResidual(measurement_, pose_i, vel_i, bias_i, pose_j, vel_j, bias_j,
                       Eigen::Matrix<T, 3, 1>(gravity_.cast<T>()), residuals);
  }

 private:
  const ImuFactorMeasurement measurement_;
  const Eigen::Vector3d gravity_;
};

// Analytic cost function (unwhitened), same residual as ImuFactor.
class ImuCostFunction final : public ceres::SizedCostFunction<15, 7, 3, 6, 7, 3, 6> {
 public:
  // Throws std::invalid_argument for an empty preintegration or a non-finite gravity.
  explicit ImuCostFunction(const ImuPreintegration& preintegration,
                           const Eigen::Vector3d& gravity = DefaultGravity());

  // Returns false when a pose quaternion is zero or not finite.
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  const ImuFactorMeasurement& measurement() const { return measurement_; }
  const Eigen::Vector3d& gravity() const { return gravity_; }

 private:
  const ImuFactorMeasurement measurement_;
  const Eigen::Vector3d gravity_;
};

// ImuCostFunction / ImuFactor whitened with SqrtInformationWeighted by ImuFactorCovariance()
// (std::invalid_argument when the covariance is not positive definite, e.g. no samples).
std::unique_ptr<ceres::CostFunction> MakeImuFactor(
    const ImuPreintegration& preintegration, const Eigen::Vector3d& gravity = DefaultGravity());
std::unique_ptr<ceres::CostFunction> MakeImuFactorAutoDiff(
    const ImuPreintegration& preintegration, const Eigen::Vector3d& gravity = DefaultGravity());

}  // namespace cairn::factors
