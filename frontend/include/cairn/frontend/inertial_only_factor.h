// The residual of the inertial-only initialisation (inertial_initializer.h): factors::ImuFactor's
// rotation, velocity and position rows for FIXED visual poses, with gravity direction, scale,
// velocities and one bias as the unknowns (Campos et al., ICRA 2020).
//
// Constants: visual poses world_from_body_i = (R_i, pbar_i), world_from_body_j = (R_j, pbar_j) in
// the visual world W (metric = s * visual), the origin R_WG0 of world_from_gravity, the gravity
// magnitude g [m/s^2] and the preintegration i -> j (delta_t, DeltaR, DeltaV, DeltaP, their bias
// Jacobians, linearisation bias b_bar).
// Parameter blocks (5):
//   gravity_tilt [2]  (dx, dy) [rad]: world_from_gravity R_WG = R_WG0 Exp((dx, dy, 0)), gravity in
//                     W g_W = R_WG (0, 0, -g) (rotations about G's z leave g_W unchanged)
//   log_scale    [1]  log s (metric = s * visual)
//   v_i, v_j     [3]  metric velocities in W [m/s]
//   bias         [6]  [b_g (rad/s); b_a (m/s^2)], one bias for the window
// Residual (9), with delta_bg = b_g - b_bar_g, delta_ba = b_a - b_bar_a:
//   r_R = Log( (DeltaR Exp(d_R_d_bg delta_bg))^T R_i^T R_j )
//   r_v = R_i^T (v_j - v_i - g_W delta_t) - (DeltaV + d_v_d_bg delta_bg + d_v_d_ba delta_ba)
//   r_p = R_i^T (s (pbar_j - pbar_i) - v_i delta_t - 1/2 g_W delta_t^2)
//         - (DeltaP + d_p_d_bg delta_bg + d_p_d_ba delta_ba)
// For s = 1, R_WG = R_WG0 Exp(tilt) and bias_i = bias these are rows 0..8 of factors::ImuFactor at
// the poses (R_i, pbar_i), (R_j, pbar_j) with gravity g_W. Autodiff only (a cheap, small solve);
// InertialOnlyFactor::Create gives the unwhitened cost, MakeInertialOnlyFactor whitens it with
// the preintegration's 9x9 covariance of [dphi, dv, dp] (factors::SqrtInformationWeighted).
#pragma once

#include <cmath>
#include <memory>
#include <optional>

#include <ceres/cost_function.h>

#include <Eigen/Core>

#include "cairn/factors/imu_factor.h"
#include "cairn/factors/imu_preintegration.h"
#include "cairn/factors/pose_factor_common.h"
#include "cairn/factors/se3.h"
#include "cairn/factors/so3.h"

namespace cairn::frontend {

class InertialOnlyFactor
    : public factors::AutoDiffPoseFunctor<InertialOnlyFactor, 9, 2, 1, 3, 3, 6> {
 public:
  // Throws std::invalid_argument for an empty preintegration, non-finite poses or a gravity
  // magnitude that is not finite and positive.
  InertialOnlyFactor(const factors::ImuPreintegration& preintegration,
                     const factors::SE3d& world_from_body_i, const factors::SE3d& world_from_body_j,
                     const factors::SO3d& world_from_gravity_origin, double gravity_magnitude);

  template <typename T>
  bool operator()(const T* gravity_tilt, const T* log_scale, const T* v_i, const T* v_j,
                  const T* bias, T* residuals) const {
    using std::exp;
    using Vector3 = Eigen::Matrix<T, 3, 1>;
    using SO3T = factors::SO3<T>;
    const factors::ImuFactorMeasurement& m = measurement_;
    const Vector3 tilt(gravity_tilt[0], gravity_tilt[1], T(0));
    const Vector3 g = world_from_gravity_origin_.Cast<T>() *
                      (SO3T::Exp(tilt) * Vector3(T(0), T(0), T(-gravity_magnitude_)));
    const T s = exp(log_scale[0]);
    const Eigen::Map<const Vector3> vel_i(v_i), vel_j(v_j), bg(bias), ba(bias + 3);
    const Vector3 dbg = bg - m.linearization_bias.gyro.cast<T>();
    const Vector3 dba = ba - m.linearization_bias.accel.cast<T>();
    const SO3T delta_R = m.delta_R.Cast<T>() * SO3T::Exp(Vector3(m.d_R_d_bg.cast<T>() * dbg));
    const Vector3 delta_v =
        m.delta_v.cast<T>() + m.d_v_d_bg.cast<T>() * dbg + m.d_v_d_ba.cast<T>() * dba;
    const Vector3 delta_p =
        m.delta_p.cast<T>() + m.d_p_d_bg.cast<T>() * dbg + m.d_p_d_ba.cast<T>() * dba;
    const SO3T R_i_inv = rotation_i_inverse_.Cast<T>();
    const T dt(m.delta_t);
    Eigen::Map<Eigen::Matrix<T, 9, 1>> r(residuals);
    r.template segment<3>(0) = (delta_R.Inverse() * relative_rotation_.Cast<T>()).Log();
    r.template segment<3>(3) = R_i_inv * Vector3(vel_j - vel_i - g * dt) - delta_v;
    r.template segment<3>(6) =
        R_i_inv * Vector3(s * visual_displacement_.cast<T>() - vel_i * dt - T(0.5) * g * dt * dt) -
        delta_p;
    return true;
  }

 private:
  const factors::ImuFactorMeasurement measurement_;
  const factors::SO3d rotation_i_inverse_;         // R_i^T
  const factors::SO3d relative_rotation_;          // R_i^T R_j
  const Eigen::Vector3d visual_displacement_;      // pbar_j - pbar_i (visual units)
  const factors::SO3d world_from_gravity_origin_;  // R_WG0
  const double gravity_magnitude_;                 // g [m/s^2]
};

// InertialOnlyFactor whitened by `covariance` of [r_R, r_v, r_p] (default: the preintegration's)
// (std::invalid_argument when it is not positive definite, e.g. no samples).
std::unique_ptr<ceres::CostFunction> MakeInertialOnlyFactor(
    const factors::ImuPreintegration& preintegration, const factors::SE3d& world_from_body_i,
    const factors::SE3d& world_from_body_j, const factors::SO3d& world_from_gravity_origin,
    double gravity_magnitude,
    const std::optional<Eigen::Matrix<double, 9, 9>>& covariance = std::nullopt);

}  // namespace cairn::frontend
