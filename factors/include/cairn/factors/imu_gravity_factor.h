// The IMU factor (imu_factor.h) with the gravity DIRECTION as a variable, for a smoother that
// keeps refining the gravity of its world frame after the IMU initialisation (the visual world is
// not gravity-aligned, system/inertial.h).
//
// Gravity is parameterised by a 2-dof tilt theta = (t_x, t_y) [rad] around a reference g0:
//   g(theta) = |g0| R0 Exp((t_x, t_y, 0)) (0, 0, -1),
// with R0 the smallest rotation taking (0, 0, -1) to g0 / |g0| (so g(0) = g0; a rotation about
// the gravity axis does not change g and is not a parameter). Parameter blocks: those of
// ImuFactor, then theta [2]; residual: ImuFactor's 15 rows at g(theta). Autodiff; whitened by
// ImuFactorCovariance like MakeImuFactor.
#pragma once

#include <memory>

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Core>

#include "cairn/factors/imu_factor.h"
#include "cairn/factors/so3.h"

namespace cairn::factors {

// R0: the smallest rotation taking (0, 0, -1) to gravity / |gravity| (gravity finite, non-zero).
SO3d GravityReferenceRotation(const Eigen::Vector3d& gravity);
// g(theta) of the header comment around `gravity` (= g0).
Eigen::Vector3d TiltedGravity(const Eigen::Vector3d& gravity, const double* tilt);

class ImuGravityFactor {
 public:
  // Throws std::invalid_argument for an empty preintegration or a non-finite or zero gravity.
  ImuGravityFactor(const ImuPreintegration& preintegration, const Eigen::Vector3d& gravity);

  template <typename T>
  bool operator()(const T* pose_i, const T* vel_i, const T* bias_i, const T* pose_j, const T* vel_j,
                  const T* bias_j, const T* tilt, T* residuals) const {
    using Vector3 = Eigen::Matrix<T, 3, 1>;
    const Vector3 theta(tilt[0], tilt[1], T(0));
    const Vector3 down(T(0), T(0), T(-magnitude_));
    const Vector3 g = reference_.Cast<T>() * (SO3<T>::Exp(theta) * down);
    return ImuResidual(measurement_, pose_i, vel_i, bias_i, pose_j, vel_j, bias_j, g, residuals);
  }

 private:
  const ImuFactorMeasurement measurement_;
  SO3d reference_;
  double magnitude_ = 0.0;
};

// ceres::AutoDiffCostFunction<ImuGravityFactor, 15, 7, 3, 6, 7, 3, 6, 2>, whitened with
// SqrtInformationWeighted by ImuFactorCovariance(preintegration).
std::unique_ptr<ceres::CostFunction> MakeImuGravityFactor(const ImuPreintegration& preintegration,
                                                          const Eigen::Vector3d& gravity);

}  // namespace cairn::factors
