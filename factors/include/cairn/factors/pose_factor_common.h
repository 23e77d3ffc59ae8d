// Pieces shared by the pose-level residuals (relative_pose_factors.h, pose_prior_factor.h,
// marginalization_prior_factor.h): the CRTP base that gives each autodiff functor its `Create`,
// the "prior charts" that measure the offset of a pose from a fixed origin, and input checks.
//
// Prior charts (used by the pose priors and by the marginalisation prior):
//   SE(3), origin T0 = (R0, t0), pose T = (R, t):
//     delta = [R0^T (t - t0); Log(R0^T R)]                                          (6)
//     d delta / d xi = [[R0^T R, 0], [0, Jr^-1(phi)]]  for the right perturbation T <- T Exp(xi),
//     phi = Log(R0^T R).
//   Sim(3), origin S0 = (s0, R0, t0), pose S = (s, R, t):
//     delta = [R0^T (t - t0) / s0; Log(R0^T R); log(s / s0)]                        (7)
//     d delta / d xi = [[(s / s0) R0^T R, 0, 0], [0, Jr^-1(phi), 0], [0, 0, 1]].
// Both agree to first order with the manifolds' Minus(T, T0) = Log(T0^-1 T) (pose_manifold.h):
// the two differ by Jl^-1(phi) (resp. W^-1) acting on the translation part, i.e. by
// O(|delta|^2). In particular d delta / d xi = I at T = T0, so Jacobians and information
// matrices expressed in the manifolds' tangent space at T0 apply unchanged to delta. Unlike Log of
// SE(3), delta decouples translation from rotation (as in Ceres' pose_graph_3d error term).
#pragma once

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Core>

#include "cairn/factors/sim3.h"

namespace cairn::factors {

// CRTP base of the autodiff functors: Derived::Create(args...) returns the
// ceres::AutoDiffCostFunction<Derived, kNumResiduals, kBlockSizes...> owning a new
// Derived(args...).
template <typename Derived, int kNumResiduals, int... kBlockSizes>
class AutoDiffPoseFunctor {
 public:
  template <typename... Args>
  static std::unique_ptr<ceres::CostFunction> Create(Args&&... args) {
    return std::make_unique<ceres::AutoDiffCostFunction<Derived, kNumResiduals, kBlockSizes...>>(
        new Derived(std::forward<Args>(args)...));
  }
};

// SE(3) prior chart delta(T; T0) (see above); any scalar type.
template <typename T>
Eigen::Matrix<T, 6, 1> SE3ChartOffset(const SE3d& origin, const SE3<T>& pose) {
  const SO3<T> R0_inv = origin.rotation().Inverse().template Cast<T>();
  Eigen::Matrix<T, 6, 1> delta;
  delta << R0_inv * (pose.translation() - origin.translation().template cast<T>()),
      (R0_inv * pose.rotation()).Log();
  return delta;
}

// Sim(3) prior chart delta(S; S0) (see above); any scalar type. The scales must be positive.
template <typename T>
Eigen::Matrix<T, 7, 1> Sim3ChartOffset(const Sim3d& origin, const Sim3<T>& pose) {
  using std::log;
  const SO3<T> R0_inv = origin.rotation().Inverse().template Cast<T>();
  Eigen::Matrix<T, 7, 1> delta;
  delta << (R0_inv * (pose.translation() - origin.translation().template cast<T>())) /
               T(origin.scale()),
      (R0_inv * pose.rotation()).Log(), log(pose.scale() / T(origin.scale()));
  return delta;
}

// The same charts with their tangent Jacobians d delta / d xi (right perturbation of `pose`).
// `origin_rotation_inverse` is R0^T, passed in so that callers can precompute it.
inline Eigen::Matrix<double, 6, 1> SE3ChartOffset(const SE3d& origin,
                                                  const SO3d& origin_rotation_inverse,
                                                  const SE3d& pose,
                                                  Eigen::Matrix<double, 6, 6>* d_delta_d_pose) {
  const SO3d dR = origin_rotation_inverse * pose.rotation();
  Eigen::Matrix3d d_log;
  Eigen::Matrix<double, 6, 1> delta;
  delta.head<3>() = origin_rotation_inverse * (pose.translation() - origin.translation());
  delta.tail<3>() = dR.Log(d_delta_d_pose != nullptr ? &d_log : nullptr);
  if (d_delta_d_pose != nullptr) {
    d_delta_d_pose->setZero();
    d_delta_d_pose->topLeftCorner<3, 3>() = dR.Matrix();
    d_delta_d_pose->bottomRightCorner<3, 3>() = d_log;
  }
  return delta;
}

inline Eigen::Matrix<double, 7, 1> Sim3ChartOffset(const Sim3d& origin,
                                                   const SO3d& origin_rotation_inverse,
                                                   const Sim3d& pose,
                                                   Eigen::Matrix<double, 7, 7>* d_delta_d_pose) {
  const SO3d dR = origin_rotation_inverse * pose.rotation();
  const double inv_s0 = 1.0 / origin.scale();
  Eigen::Matrix3d d_log;
  Eigen::Matrix<double, 7, 1> delta;
  delta.head<3>() =
      inv_s0 * (origin_rotation_inverse * (pose.translation() - origin.translation()));
  delta.segment<3>(3) = dR.Log(d_delta_d_pose != nullptr ? &d_log : nullptr);
  delta(6) = std::log(pose.scale() * inv_s0);
  if (d_delta_d_pose != nullptr) {
    d_delta_d_pose->setZero();
    d_delta_d_pose->topLeftCorner<3, 3>() = (pose.scale() * inv_s0) * dR.Matrix();
    d_delta_d_pose->block<3, 3>(3, 3) = d_log;
    (*d_delta_d_pose)(6, 6) = 1.0;
  }
  return delta;
}

// Input checks for measurements and priors: throw std::invalid_argument naming `field`.
inline void CheckPoseArgument(const SE3d& pose, const std::string& field) {
  if (!pose.rotation().quaternion().coeffs().allFinite() || !pose.translation().allFinite()) {
    throw std::invalid_argument(field + " has non-finite entries (or a zero quaternion)");
  }
}
inline void CheckPoseArgument(const Sim3d& pose, const std::string& field) {
  if (!pose.rotation().quaternion().coeffs().allFinite() || !pose.translation().allFinite() ||
      !std::isfinite(pose.scale())) {
    throw std::invalid_argument(field + " has non-finite entries (or a zero quaternion)");
  }
  if (!(pose.scale() > 0.0)) {
    throw std::invalid_argument(field + " has a non-positive scale " +
                                std::to_string(pose.scale()));
  }
}

}  // namespace cairn::factors
