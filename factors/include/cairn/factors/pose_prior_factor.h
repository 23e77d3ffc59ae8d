// Absolute pose priors on SE(3) and Sim(3) poses.
//
// SE3Prior (6 residuals)
//   Parameter block: world_from_body = T = (R, t), [qx qy qz qw tx ty tz] (7), with SE3Manifold.
//   Prior: world_from_body_prior = T0 = (R0, t0).
//   Residual r = [R0^T (t - t0); Log(R0^T R)]   (metres in the prior's body frame; radians)
//   This is the SE(3) prior chart of pose_factor_common.h: it agrees with SE3Manifold's
//   Minus(T, T0) = Log(T0^-1 T) to first order (they differ by Jl^-1(phi) on the translation), so
//   a covariance expressed in SE3Manifold's tangent space at T0 can be used as is.
//   Tangent Jacobian (T <- T Exp(xi)): [[R0^T R, 0], [0, Jr^-1(Log(R0^T R))]].
//
// Sim3Prior (7 residuals)
//   Parameter block: world_from_body = S = (s, R, t), [qx qy qz qw tx ty tz s] (8), Sim3Manifold.
//   Prior S0 = (s0, R0, t0).
//   Residual r = [R0^T (t - t0) / s0; Log(R0^T R); log(s / s0)]   (first-order Log(S0^-1 S))
//   Tangent Jacobian: [[(s/s0) R0^T R, 0, 0], [0, Jr^-1(phi), 0], [0, 0, 1]].
//
// Analytic (...CostFunction), autodiff twin (...Factor::Create(prior)), both unwhitened, and
// whitening factories (information / covariance in the residual's order). Bad priors or weights
// throw std::invalid_argument.
#pragma once

#include <memory>

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "cairn/factors/pose_factor_common.h"
#include "cairn/factors/sim3.h"

namespace cairn::factors {

// ---- SE(3) prior
// ---------------------------------------------------------------------------------

class SE3PriorCostFunction final : public ceres::SizedCostFunction<6, 7> {
 public:
  explicit SE3PriorCostFunction(const SE3d& world_from_body_prior);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const SE3d prior_;
  const SO3d prior_rotation_inverse_;
};

struct SE3PriorFactor : AutoDiffPoseFunctor<SE3PriorFactor, 6, 7> {
  explicit SE3PriorFactor(const SE3d& world_from_body_prior)
      : prior_((CheckPoseArgument(world_from_body_prior, "world_from_body_prior"),
                world_from_body_prior)) {}

  template <typename T>
  bool operator()(const T* world_from_body, T* residuals) const {
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(residuals);
    r = SE3ChartOffset(prior_, SE3<T>::FromData(world_from_body));
    return true;
  }

  const SE3d prior_;
};

std::unique_ptr<ceres::CostFunction> SE3PriorCostWithInformation(
    const SE3d& world_from_body_prior, const Eigen::Matrix<double, 6, 6>& information);
std::unique_ptr<ceres::CostFunction> SE3PriorCostWithCovariance(
    const SE3d& world_from_body_prior, const Eigen::Matrix<double, 6, 6>& covariance);

// ---- Sim(3) prior
// --------------------------------------------------------------------------------

class Sim3PriorCostFunction final : public ceres::SizedCostFunction<7, 8> {
 public:
  explicit Sim3PriorCostFunction(const Sim3d& world_from_body_prior);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const Sim3d prior_;
  const SO3d prior_rotation_inverse_;
};

struct Sim3PriorFactor : AutoDiffPoseFunctor<Sim3PriorFactor, 7, 8> {
  explicit Sim3PriorFactor(const Sim3d& world_from_body_prior)
      : prior_((CheckPoseArgument(world_from_body_prior, "world_from_body_prior"),
                world_from_body_prior)) {}

  template <typename T>
  bool operator()(const T* world_from_body, T* residuals) const {
    if (!(world_from_body[7] > T(0))) return false;
    Eigen::Map<Eigen::Matrix<T, 7, 1>> r(residuals);
    r = Sim3ChartOffset(prior_, Sim3<T>::FromData(world_from_body));
    return true;
  }

  const Sim3d prior_;
};

std::unique_ptr<ceres::CostFunction> Sim3PriorCostWithInformation(
    const Sim3d& world_from_body_prior, const Eigen::Matrix<double, 7, 7>& information);
std::unique_ptr<ceres::CostFunction> Sim3PriorCostWithCovariance(
    const Sim3d& world_from_body_prior, const Eigen::Matrix<double, 7, 7>& covariance);

}  // namespace cairn::factors
