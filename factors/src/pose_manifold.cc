#include "cairn/factors/pose_manifold.h"

#include <cmath>

#include "cairn/factors/sim3.h"

namespace cairn::factors {
namespace {

// d(q * [phi/2; 1]) / d phi at phi = 0, as a 4x3 block in [x, y, z, w] order: 0.5 [w I + hat(v);
// -v^T].
Eigen::Matrix<double, 4, 3> QuaternionPlusJacobian(const double* q) {
  const Eigen::Vector3d v(q[0], q[1], q[2]);
  const double w = q[3];
  Eigen::Matrix<double, 4, 3> P;
  P.topRows<3>() = 0.5 * (w * Eigen::Matrix3d::Identity() + SO3d::Hat(v));
  P.bottomRows<1>() = -0.5 * v.transpose();
  return P;
}

// Its left inverse for a unit quaternion: 2 [w I - hat(v), -v].
Eigen::Matrix<double, 3, 4> QuaternionLift(const double* q) {
  const Eigen::Vector3d v(q[0], q[1], q[2]);
  const double w = q[3];
  Eigen::Matrix<double, 3, 4> L;
  L.leftCols<3>() = 2.0 * (w * Eigen::Matrix3d::Identity() - SO3d::Hat(v));
  L.rightCols<1>() = -2.0 * v;
  return L;
}

// Log of a unit quaternion that keeps its sign (angle in [0, 2 pi)), so that Exp(Log(q)) = q in
// ambient coordinates and Plus(x, Minus(y, x)) = y holds for either sign of y. At q = -1 (y the
// same rotation as x stored with the opposite sign, 2 pi away in the double cover) it returns the
// short way, zero, instead of an undefined axis: the rotation is right, the stored sign is not.
Eigen::Vector3d SignPreservingLog(const Eigen::Quaterniond& q) {
  const double n = q.vec().norm();
  if (n < 1e-8) return q.vec() * (2.0 / q.w()) * (1.0 - n * n / (3.0 * q.w() * q.w()));
  return q.vec() * (2.0 * std::atan2(n, q.w()) / n);
}

}  // namespace

bool SE3Manifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Eigen::Map<const Eigen::Matrix<double, 6, 1>> d(delta);
  (SE3d::FromData(x) * SE3d::Exp(d)).ToData(x_plus_delta);
  return true;
}

bool SE3Manifold::PlusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.block<4, 3>(0, 3) = QuaternionPlusJacobian(x);
  J.block<3, 3>(4, 0) = SE3d::FromData(x).rotation().Matrix();
  return true;
}

bool SE3Manifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  Eigen::Map<Eigen::Matrix<double, 6, 1>> d(y_minus_x);
  const SE3d rel = SE3d::FromData(x).Inverse() * SE3d::FromData(y);
  const Eigen::Vector3d phi = SignPreservingLog(rel.rotation().quaternion());
  d << SO3d::LeftJacobianInverse(phi) * rel.translation(), phi;
  return true;
}

bool SE3Manifold::MinusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<SE3Lift> J(jacobian);
  J = SE3LiftJacobian(x);
  return true;
}

bool Sim3Manifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Eigen::Map<const Eigen::Matrix<double, 7, 1>> d(delta);
  (Sim3d::FromData(x) * Sim3d::Exp(d)).ToData(x_plus_delta);
  return true;
}

bool Sim3Manifold::PlusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 8, 7, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  const Sim3d S = Sim3d::FromData(x);
  J.block<4, 3>(0, 3) = QuaternionPlusJacobian(x);
  J.block<3, 3>(4, 0) = S.scale() * S.rotation().Matrix();
  J(7, 6) = S.scale();
  return true;
}

bool Sim3Manifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  Eigen::Map<Eigen::Matrix<double, 7, 1>> d(y_minus_x);
  const Sim3d rel = Sim3d::FromData(x).Inverse() * Sim3d::FromData(y);
  const Eigen::Vector3d phi = SignPreservingLog(rel.rotation().quaternion());
  const double sigma = std::log(rel.scale());
  d << Sim3d::W(phi, sigma).lu().solve(rel.translation()), phi, sigma;
  return true;
}

bool Sim3Manifold::MinusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Sim3Lift> J(jacobian);
  J = Sim3LiftJacobian(x);
  return true;
}

SE3Lift SE3LiftJacobian(const double* x) {
  SE3Lift L = SE3Lift::Zero();
  const Eigen::Quaterniond q(x[3], x[0], x[1], x[2]);
  L.block<3, 3>(0, 4) = q.toRotationMatrix().transpose();
  L.block<3, 4>(3, 0) = QuaternionLift(x);
  return L;
}

Sim3Lift Sim3LiftJacobian(const double* x) {
  Sim3Lift L = Sim3Lift::Zero();
  const Eigen::Quaterniond q(x[3], x[0], x[1], x[2]);
  const double s_inv = 1.0 / x[7];
  L.block<3, 3>(0, 4) = s_inv * q.toRotationMatrix().transpose();
  L.block<3, 4>(3, 0) = QuaternionLift(x);
  L(6, 7) = s_inv;
  return L;
}

}  // namespace cairn::factors
