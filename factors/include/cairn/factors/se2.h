// SE(2): planar poses, their Ceres manifold and the 2D pose-graph residuals.
//
// A pose world_from_body is stored as the Ceres block [x, y, theta] (3): translation in metres,
// heading in radians, kept wrapped to [-pi, pi). R(theta) = [[c, -s], [s, c]].
//
// SE2Manifold: ambient x = [x, y, theta] (3), tangent d = [d_x, d_y, d_theta] (3), a body-frame
// perturbation with the translation and the angle decoupled (as factors/se3.h's residuals are):
//   Plus(x, d)  = [t + R(theta) d_t; Wrap(theta + d_theta)],
//   Minus(y, x) = [R(theta_x)^T (t_y - t_x); Wrap(theta_y - theta_x)].
//   PlusJacobian (at d = 0) = [[R, 0], [0, 1]],  MinusJacobian (at y = x) = [[R^T, 0], [0, 1]].
//
// RelativeSE2 (3 residuals): g2o's EdgeSE2 error. Blocks world_from_i = (R_i, t_i, theta_i) and
// world_from_j, measurement i_from_j = Z = (R_z, t_z, theta_z):
//   r = [R_z^T (R_i^T (t_j - t_i) - t_z); Wrap(theta_j - theta_i - theta_z)]
//     = the tangent coordinates of Z^-1 T_i^-1 T_j (metres in the measured frame j; radians).
//   Ambient Jacobians (d = t_j - t_i, R_i' = dR_i/dtheta_i):
//     dr_t/dt_i = -R_z^T R_i^T,  dr_t/dtheta_i = R_z^T R_i'^T d,  dr_t/dt_j = R_z^T R_i^T,
//     dr_theta/dtheta_i = -1,    dr_theta/dtheta_j = 1 (Wrap has slope 1 away from its jump).
//   A g2o EDGE_SE2 information matrix applies to r unchanged (same order and units).
//
// ChordalSE2 (4 residuals): SE-Sync's chordal edge term, unweighted:
//   r = [t_j - t_i - R_i t_z; cos theta_j - cos(theta_i + theta_z); sin theta_j - sin(theta_i +
//        theta_z)],
//   so that tau |r_t|^2 + 2 kappa |r_R|^2 = tau |t_j - t_i - R_i t_z|^2 + kappa |R_j - R_i R_z|_F^2
//   (for 2x2 rotations |R_a - R_b|_F^2 = 2 |(cos a, sin a) - (cos b, sin b)|^2). Whiten with
//   diag(sqrt tau, sqrt tau, sqrt 2 kappa, sqrt 2 kappa) (ChordalSE2CostWithWeights).
//   Ambient Jacobians: dr_t/dt_i = -I, dr_t/dtheta_i = -R_i' t_z, dr_t/dt_j = I,
//     dr_R/dtheta_i = [sin(theta_i + theta_z); -cos(theta_i + theta_z)],
//     dr_R/dtheta_j = [-sin theta_j; cos theta_j].
//
// For each residual: an analytic ceres::SizedCostFunction (...CostFunction) and its autodiff twin
// (...Factor::Create(measurement)). A non-finite measurement throws std::invalid_argument; a
// non-finite state makes Evaluate return false.
#pragma once

#include <cmath>
#include <memory>
#include <string>

#include <ceres/jet.h>
#include <ceres/manifold.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "cairn/factors/pose_factor_common.h"

namespace cairn::factors {

// a wrapped to [-pi, pi); exact (returns a itself) when a is already in that range. Any scalar
// (the Jet's derivative passes through unchanged).
template <typename T>
T WrapAngle(const T& a) {
  using std::floor;
  const double two_pi = 2.0 * M_PI;
  const T turns = floor((a + T(M_PI)) / T(two_pi));
  return a - T(two_pi) * turns;
}

template <typename T>
Eigen::Matrix<T, 2, 2> Rotation2(const T& theta) {
  using std::cos;
  using std::sin;
  Eigen::Matrix<T, 2, 2> R;
  R << cos(theta), -sin(theta), sin(theta), cos(theta);
  return R;
}

// A planar rigid transform a_from_b: p_a = R(angle) p_b + translation.
struct SE2d {
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();  // metres
  double angle = 0.0;                                     // radians, in [-pi, pi)

  SE2d() = default;
  SE2d(double x, double y, double theta) : translation(x, y), angle(WrapAngle(theta)) {}
  static SE2d FromData(const double* xytheta) { return {xytheta[0], xytheta[1], xytheta[2]}; }
  void ToData(double* xytheta) const {
    xytheta[0] = translation.x();
    xytheta[1] = translation.y();
    xytheta[2] = angle;
  }
  Eigen::Matrix2d Rotation() const { return Rotation2(angle); }
  SE2d operator*(const SE2d& b) const {
    const Eigen::Vector2d t = translation + Rotation() * b.translation;
    return {t.x(), t.y(), angle + b.angle};
  }
  SE2d Inverse() const {
    const Eigen::Vector2d t = -(Rotation().transpose() * translation);
    return {t.x(), t.y(), -angle};
  }
};

class SE2Manifold final : public ceres::Manifold {
 public:
  static constexpr int kAmbient = 3;
  static constexpr int kTangent = 3;
  int AmbientSize() const override { return kAmbient; }
  int TangentSize() const override { return kTangent; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// Throws std::invalid_argument naming `field` when `pose` is not finite.
void CheckPoseArgument(const SE2d& pose, const std::string& field);

// ---- Relative SE(2)

class RelativeSE2CostFunction final : public ceres::SizedCostFunction<3, 3, 3> {
 public:
  explicit RelativeSE2CostFunction(const SE2d& i_from_j);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const SE2d i_from_j_;
};

struct RelativeSE2Factor : AutoDiffPoseFunctor<RelativeSE2Factor, 3, 3, 3> {
  explicit RelativeSE2Factor(const SE2d& i_from_j)
      : i_from_j_((CheckPoseArgument(i_from_j, "i_from_j"), i_from_j)) {}

  template <typename T>
  bool operator()(const T* world_from_i, const T* world_from_j, T* residuals) const {
    const Eigen::Matrix<T, 2, 1> d(world_from_j[0] - world_from_i[0],
                                   world_from_j[1] - world_from_i[1]);
    const Eigen::Matrix<T, 2, 2> Rz_t = Rotation2(T(i_from_j_.angle)).transpose();
    const Eigen::Matrix<T, 2, 1> r_t =
        Rz_t * (Rotation2(world_from_i[2]).transpose() * d - i_from_j_.translation.cast<T>());
    residuals[0] = r_t(0);
    residuals[1] = r_t(1);
    residuals[2] = WrapAngle(world_from_j[2] - world_from_i[2] - T(i_from_j_.angle));
    return true;
  }

  const SE2d i_from_j_;
};

// Whitened analytic cost; `information` is 3x3 on [r_t; r_theta] (g2o's EDGE_SE2 matrix).
std::unique_ptr<ceres::CostFunction> RelativeSE2CostWithInformation(
    const SE2d& i_from_j, const Eigen::Matrix3d& information);

// ---- Chordal SE(2) (SE-Sync)

class ChordalSE2CostFunction final : public ceres::SizedCostFunction<4, 3, 3> {
 public:
  explicit ChordalSE2CostFunction(const SE2d& i_from_j);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const SE2d i_from_j_;
};

struct ChordalSE2Factor : AutoDiffPoseFunctor<ChordalSE2Factor, 4, 3, 3> {
  explicit ChordalSE2Factor(const SE2d& i_from_j)
      : i_from_j_((CheckPoseArgument(i_from_j, "i_from_j"), i_from_j)) {}

  template <typename T>
  bool operator()(const T* world_from_i, const T* world_from_j, T* residuals) const {
    using std::cos;
    using std::sin;
    const Eigen::Matrix<T, 2, 1> r_t = Eigen::Matrix<T, 2, 1>(world_from_j[0] - world_from_i[0],
                                                              world_from_j[1] - world_from_i[1]) -
                                       Rotation2(world_from_i[2]) * i_from_j_.translation.cast<T>();
    const T a = world_from_i[2] + T(i_from_j_.angle);
    residuals[0] = r_t(0);
    residuals[1] = r_t(1);
    residuals[2] = cos(world_from_j[2]) - cos(a);
    residuals[3] = sin(world_from_j[2]) - sin(a);
    return true;
  }

  const SE2d i_from_j_;
};

// Analytic chordal cost whitened by SE-Sync's isotropic weights (tau on translation, kappa on
// rotation; both > 0, std::invalid_argument otherwise): |r_w|^2 is the edge's SE-Sync term.
std::unique_ptr<ceres::CostFunction> ChordalSE2CostWithWeights(const SE2d& i_from_j, double tau,
                                                               double kappa);

}  // namespace cairn::factors
