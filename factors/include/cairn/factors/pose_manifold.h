// Ceres manifolds for SE(3) and Sim(3) pose parameter blocks.
//
// SE3Manifold:  ambient x = [qx, qy, qz, qw, tx, ty, tz] (7), tangent d = [rho; phi] (6).
// Sim3Manifold: ambient x = [qx, qy, qz, qw, tx, ty, tz, s] (8), tangent d = [rho; phi; sigma] (7).
// Quaternion order is Eigen's memory order (x, y, z, w). Both use the group's right perturbation
//   Plus(x, d) = x * Exp(d),  Minus(y, x) = Log(x^-1 * y),
// so a tangent Jacobian of a residual w.r.t. d is the derivative w.r.t. a body-frame perturbation.
//
// Analytic cost functions compute the tangent Jacobian J_d (m x dof) and hand Ceres the ambient
// Jacobian J_x = J_d * L(x), where L(x) = MinusJacobian(x) is the lift with L(x) * P(x) = I for
// P(x) = PlusJacobian(x). Ceres multiplies J_x by P(x), recovering J_d exactly.
#pragma once

#include <ceres/manifold.h>

#include <Eigen/Core>

namespace cairn::factors {

class SE3Manifold final : public ceres::Manifold {
 public:
  static constexpr int kAmbient = 7;
  static constexpr int kTangent = 6;
  int AmbientSize() const override { return kAmbient; }
  int TangentSize() const override { return kTangent; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

class Sim3Manifold final : public ceres::Manifold {
 public:
  static constexpr int kAmbient = 8;
  static constexpr int kTangent = 7;
  int AmbientSize() const override { return kAmbient; }
  int TangentSize() const override { return kTangent; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// Row-major lift matrices L(x) (see above): 6x7 for SE(3), 7x8 for Sim(3).
using SE3Lift = Eigen::Matrix<double, 6, 7, Eigen::RowMajor>;
using Sim3Lift = Eigen::Matrix<double, 7, 8, Eigen::RowMajor>;
SE3Lift SE3LiftJacobian(const double* x);
Sim3Lift Sim3LiftJacobian(const double* x);

// Writes J_d * L(x) into the row-major ambient Jacobian `jacobian` (rows x kAmbient), given the
// row-major tangent Jacobian of a pose parameter block. Used by every analytic cost function.
template <int kRows>
void LiftSE3Jacobian(const Eigen::Matrix<double, kRows, 6>& d_res_d_tangent, const double* x,
                     double* jacobian) {
  Eigen::Map<Eigen::Matrix<double, kRows, 7, Eigen::RowMajor>> J(jacobian);
  J.noalias() = d_res_d_tangent * SE3LiftJacobian(x);
}
template <int kRows>
void LiftSim3Jacobian(const Eigen::Matrix<double, kRows, 7>& d_res_d_tangent, const double* x,
                      double* jacobian) {
  Eigen::Map<Eigen::Matrix<double, kRows, 8, Eigen::RowMajor>> J(jacobian);
  J.noalias() = d_res_d_tangent * Sim3LiftJacobian(x);
}

}  // namespace cairn::factors
