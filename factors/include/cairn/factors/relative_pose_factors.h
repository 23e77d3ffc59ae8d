// Relative-pose residuals: SE(3) for pose graphs and odometry, Sim(3) for monocular loop closure.
//
// RelativeSE3 (6 residuals)
//   Parameter blocks: world_from_i = T_i and world_from_j = T_j, each [qx qy qz qw tx ty tz] (7),
//   to be used with SE3Manifold. Measurement: i_from_j = Z, the pose of frame j in frame i.
//   Error   E = Z^-1 T_i^-1 T_j = (R_E, t_E)   (identity when the measurement is met exactly)
//   Residual r = [t_E; Log(R_E)]               (metres in frame j of the measurement; radians)
//   The decoupled form of Ceres' examples/slam/pose_graph_3d error term, with Log(R_E) in place of
//   2 vec(q_E) so that the rotation residual is the angle itself (the two agree to first order).
//   Tangent Jacobians (right perturbations T <- T Exp(xi), xi = [rho; phi]):
//     d r / d xi_j = M = [[R_E, 0], [0, Jr^-1(phi_E)]]        (E Exp(xi) = (R_E Exp(phi), t_E +
//                                                               R_E rho) to first order)
//     d r / d xi_i = -M Ad(T_j^-1 T_i),  because (T_i Exp(xi))^-1 T_j = Exp(-xi) T_i^-1 T_j
//                    = T_i^-1 T_j Exp(-Ad(T_j^-1 T_i) xi), hence E' = E Exp(-Ad(T_j^-1 T_i) xi).
//
// RelativeSim3 (7 residuals)
//   Parameter blocks: S_wi and S_wj (world_from_i, world_from_j as similarities), each
//   [qx qy qz qw tx ty tz s] (8), to be used with Sim3Manifold. Measurement S_ij (i_from_j).
//   Error   E = S_ij^-1 S_i^-1 S_j = (s_E, R_E, t_E)
//   Residual r = [t_E; Log(R_E); log s_E]
//   Tangent Jacobians (xi = [rho; phi; sigma]):
//     d r / d xi_j = M = [[s_E R_E, 0, 0], [0, Jr^-1(phi_E), 0], [0, 0, 1]]
//     d r / d xi_i = -M Ad(S_j^-1 S_i)   (same argument as for SE(3)).
//
// For each: an analytic ceres::SizedCostFunction (...CostFunction), its autodiff twin (...Factor,
// Factor::Create(measurement)), both unwhitened, and factories that whiten the analytic one with
// SqrtInformationWeighted given the measurement's information or covariance (in the residual's
// order [translation; rotation(; log scale)]). Bad measurements or weights throw
// std::invalid_argument; a non-finite state makes Evaluate return false.
#pragma once

#include <memory>

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "cairn/factors/pose_factor_common.h"
#include "cairn/factors/sim3.h"

namespace cairn::factors {

// ---- Relative SE(3)
// ------------------------------------------------------------------------------

class RelativeSE3CostFunction final : public ceres::SizedCostFunction<6, 7, 7> {
 public:
  explicit RelativeSE3CostFunction(const SE3d& i_from_j);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const SE3d j_from_i_measured_;  // Z^-1
};

struct RelativeSE3Factor : AutoDiffPoseFunctor<RelativeSE3Factor, 6, 7, 7> {
  explicit RelativeSE3Factor(const SE3d& i_from_j)
      : j_from_i_measured_((CheckPoseArgument(i_from_j, "i_from_j"), i_from_j.Inverse())) {}

  template <typename T>
  bool operator()(const T* world_from_i, const T* world_from_j, T* residuals) const {
    const SE3<T> E = j_from_i_measured_.Cast<T>() *
                     (SE3<T>::FromData(world_from_i).Inverse() * SE3<T>::FromData(world_from_j));
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(residuals);
    r << E.translation(), E.rotation().Log();
    return true;
  }

  const SE3d j_from_i_measured_;
};

// Whitened analytic cost: information / covariance are 6x6 over [t_E; Log(R_E)].
std::unique_ptr<ceres::CostFunction> RelativeSE3CostWithInformation(
    const SE3d& i_from_j, const Eigen::Matrix<double, 6, 6>& information);
std::unique_ptr<ceres::CostFunction> RelativeSE3CostWithCovariance(
    const SE3d& i_from_j, const Eigen::Matrix<double, 6, 6>& covariance);

// ---- Relative Sim(3)
// -----------------------------------------------------------------------------

class RelativeSim3CostFunction final : public ceres::SizedCostFunction<7, 8, 8> {
 public:
  explicit RelativeSim3CostFunction(const Sim3d& i_from_j);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const Sim3d j_from_i_measured_;  // S_ij^-1
};

struct RelativeSim3Factor : AutoDiffPoseFunctor<RelativeSim3Factor, 7, 8, 8> {
  explicit RelativeSim3Factor(const Sim3d& i_from_j)
      : j_from_i_measured_((CheckPoseArgument(i_from_j, "i_from_j"), i_from_j.Inverse())) {}

  template <typename T>
  bool operator()(const T* world_from_i, const T* world_from_j, T* residuals) const {
    using std::log;
    if (!(world_from_i[7] > T(0)) || !(world_from_j[7] > T(0))) return false;
    const Sim3<T> E = j_from_i_measured_.Cast<T>() *
                      (Sim3<T>::FromData(world_from_i).Inverse() * Sim3<T>::FromData(world_from_j));
    Eigen::Map<Eigen::Matrix<T, 7, 1>> r(residuals);
    r << E.translation(), E.rotation().Log(), log(E.scale());
    return true;
  }

  const Sim3d j_from_i_measured_;
};

// Whitened analytic cost: information / covariance are 7x7 over [t_E; Log(R_E); log s_E].
std::unique_ptr<ceres::CostFunction> RelativeSim3CostWithInformation(
    const Sim3d& i_from_j, const Eigen::Matrix<double, 7, 7>& information);
std::unique_ptr<ceres::CostFunction> RelativeSim3CostWithCovariance(
    const Sim3d& i_from_j, const Eigen::Matrix<double, 7, 7>& covariance);

}  // namespace cairn::factors
