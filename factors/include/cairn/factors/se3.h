// SE(3): rigid transforms T = (R, t), acting as p -> R p + t.
//
// A transform named a_from_b maps b-coordinates to a-coordinates (DESIGN.md).
// Tangent xi = [rho; phi] (translation part first, then rotation; 6-vector), with
//   hat(xi) = [hat(phi) rho; 0 0],  Exp(xi) = (Exp_SO3(phi), Jl(phi) rho).
// Perturbations are on the right, T (+) d = T * Exp(d), and all Jacobians "d_out_d_in" are with
// respect to right perturbations of group-valued inputs and outputs (see so3.h).
// Memory layout (ToData/FromData, Ceres parameter blocks): [qx, qy, qz, qw, tx, ty, tz].
#pragma once

#include "cairn/factors/so3.h"

namespace cairn::factors {

template <typename T>
class SE3 {
 public:
  using Scalar = T;
  using Vector3 = Eigen::Matrix<T, 3, 1>;
  using Vector6 = Eigen::Matrix<T, 6, 1>;
  using Matrix3 = Eigen::Matrix<T, 3, 3>;
  using Matrix6 = Eigen::Matrix<T, 6, 6>;
  using Matrix36 = Eigen::Matrix<T, 3, 6>;
  using Matrix4 = Eigen::Matrix<T, 4, 4>;
  static constexpr int kDof = 6;
  static constexpr int kAmbient = 7;

  SE3() : t_(Vector3::Zero()) {}
  SE3(const SO3<T>& R, const Vector3& t) : R_(R), t_(t) {}
  SE3(const Eigen::Quaternion<T>& q, const Vector3& t) : R_(q), t_(t) {}
  // Reads [qx, qy, qz, qw, tx, ty, tz] (the quaternion is normalised).
  static SE3 FromData(const T* data) {
    return SE3(SO3<T>::FromData(data), Vector3(data[4], data[5], data[6]));
  }
  void ToData(T* data) const {
    R_.ToData(data);
    data[4] = t_.x();
    data[5] = t_.y();
    data[6] = t_.z();
  }
  // From a homogeneous 4x4 matrix whose top-left block is a rotation.
  static SE3 FromMatrix(const Matrix4& m) {
    return SE3(SO3<T>::FromMatrix(m.template topLeftCorner<3, 3>()),
               m.template topRightCorner<3, 1>());
  }

  static Matrix4 Hat(const Vector6& xi) {
    Matrix4 m = Matrix4::Zero();
    m.template topLeftCorner<3, 3>() = SO3<T>::Hat(xi.template tail<3>());
    m.template topRightCorner<3, 1>() = xi.template head<3>();
    return m;
  }
  static Vector6 Vee(const Matrix4& m) {
    Vector6 xi;
    xi << m.template topRightCorner<3, 1>(), SO3<T>::Vee(m.template topLeftCorner<3, 3>());
    return xi;
  }

  // Exp(xi); optionally d_exp_d_xi = Jr(xi) (see RightJacobian).
  static SE3 Exp(const Vector6& xi, Matrix6* d_exp_d_xi = nullptr) {
    const Vector3 phi = xi.template tail<3>();
    if (d_exp_d_xi != nullptr) *d_exp_d_xi = RightJacobian(xi);
    return SE3(SO3<T>::Exp(phi), SO3<T>::LeftJacobian(phi) * xi.template head<3>());
  }
  // Log(T) with the rotation angle in [0, pi]; optionally d_log_d_t = Jr^-1(Log(T)).
  Vector6 Log(Matrix6* d_log_d_t = nullptr) const {
    const Vector3 phi = R_.Log();
    Vector6 xi;
    xi << SO3<T>::LeftJacobianInverse(phi) * t_, phi;
    if (d_log_d_t != nullptr) *d_log_d_t = RightJacobianInverse(xi);
    return xi;
  }

  // ad(xi) = [hat(phi), hat(rho); 0, hat(phi)]: hat(ad(x) y) = hat(x) hat(y) - hat(y) hat(x), and
  // Ad(Exp(xi)) = exp(ad(xi)).
  static Matrix6 SmallAdjoint(const Vector6& xi) {
    const Matrix3 rho_hat = SO3<T>::Hat(xi.template head<3>());
    const Matrix3 phi_hat = SO3<T>::Hat(xi.template tail<3>());
    Matrix6 ad;
    ad << phi_hat, rho_hat, Matrix3::Zero(), phi_hat;
    return ad;
  }

  // Right Jacobian of SE(3): Exp(xi + d) = Exp(xi) * Exp(Jr(xi) d) + O(|d|^2),
  //   Jr(xi) = [Jr(phi), Qr(rho, phi); 0, Jr(phi)] = sum_k (-ad(xi))^k / (k + 1)!,
  // with Qr(rho, phi) = Q(-rho, -phi) and Q Barfoot's block of the left Jacobian ("State
  // Estimation for Robotics", 2017, eq. 7.86); Jl(xi) = Jr(-xi) = Ad(Exp(xi)) Jr(xi).
  static Matrix6 RightJacobian(const Vector6& xi) {
    const Vector3 phi = xi.template tail<3>();
    const Matrix3 J = SO3<T>::RightJacobian(phi);
    Matrix6 jr;
    jr << J, LeftJacobianQ(-xi.template head<3>(), -phi), Matrix3::Zero(), J;
    return jr;
  }
  static Matrix6 LeftJacobian(const Vector6& xi) { return RightJacobian(-xi); }
  // Jr(xi)^-1 = [Jr^-1(phi), -Jr^-1(phi) Qr Jr^-1(phi); 0, Jr^-1(phi)]; valid for |phi| < 2 pi.
  static Matrix6 RightJacobianInverse(const Vector6& xi) {
    const Vector3 phi = xi.template tail<3>();
    const Matrix3 J_inv = SO3<T>::RightJacobianInverse(phi);
    const Matrix3 Q = LeftJacobianQ(-xi.template head<3>(), -phi);
    Matrix6 jr_inv;
    jr_inv << J_inv, -J_inv * Q * J_inv, Matrix3::Zero(), J_inv;
    return jr_inv;
  }
  static Matrix6 LeftJacobianInverse(const Vector6& xi) { return RightJacobianInverse(-xi); }

  // Q(rho, phi), the top-right block of the left Jacobian Jl(xi) = [Jl(phi), Q; 0, Jl(phi)]:
  //   Q = rho^/2 + b (phi^ rho^ + rho^ phi^ + phi^ rho^ phi^)
  //       + c (phi^ phi^ rho^ + rho^ phi^ phi^ - 3 phi^ rho^ phi^)
  //       + d (phi^ rho^ phi^ phi^ + phi^ phi^ rho^ phi^),
  //   b = (t - sin t)/t^3, c = (t^2 + 2 cos t - 2)/(2 t^4), d = (2 t - 3 sin t + t cos t)/(2 t^5),
  // with their Taylor series below t = 0.2 (the closed forms of c and d cancel badly there).
  static Matrix3 LeftJacobianQ(const Vector3& rho, const Vector3& phi) {
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T t2 = phi.squaredNorm();
    T b, c, d;
    if (t2 < T(0.04)) {
      // b = sum (-1)^k t^2k / (2k+3)!, c = sum (-1)^k t^2k / (2k+4)!,
      // d = sum (-1)^k (k+1) t^2k / (2k+5)!, to t^8 (error < 1e-17 at t = 0.2).
      b = T(1.0 / 6) + t2 * (T(-1.0 / 120) + t2 * (T(1.0 / 5040) + t2 * (T(-1.0 / 362880) +
                                                                         t2 * T(1.0 / 39916800))));
      c = T(1.0 / 24) +
          t2 * (T(-1.0 / 720) +
                t2 * (T(1.0 / 40320) + t2 * (T(-1.0 / 3628800) + t2 * T(1.0 / 479001600))));
      d = T(1.0 / 120) +
          t2 * (T(-2.0 / 5040) +
                t2 * (T(3.0 / 362880) + t2 * (T(-4.0 / 39916800) + t2 * T(5.0 / 6227020800.0))));
    } else {
      const T t = sqrt(t2);
      const T st = sin(t);
      const T ct = cos(t);
      b = (t - st) / (t2 * t);
      c = (t2 + T(2) * ct - T(2)) / (T(2) * t2 * t2);
      d = (T(2) * t - T(3) * st + t * ct) / (T(2) * t2 * t2 * t);
    }
    const Matrix3 R = SO3<T>::Hat(rho);
    const Matrix3 P = SO3<T>::Hat(phi);
    const Matrix3 PR = P * R;
    const Matrix3 RP = R * P;
    const Matrix3 PRP = PR * P;
    return T(0.5) * R + b * (PR + RP + PRP) + c * (P * PR + RP * P - T(3) * PRP) +
           d * (PRP * P + P * PRP);
  }

  SE3 Inverse() const {
    const SO3<T> R_inv = R_.Inverse();
    return SE3(R_inv, -(R_inv * t_));
  }
  // d(T^-1)/dT = -Ad(T).
  SE3 Inverse(Matrix6* d_inv_d_t) const {
    if (d_inv_d_t != nullptr) *d_inv_d_t = -Adjoint();
    return Inverse();
  }

  SE3 operator*(const SE3& b) const { return SE3(R_ * b.R_, R_ * b.t_ + t_); }
  // a * b with d_ab_d_a = Ad(b^-1) and d_ab_d_b = I.
  SE3 Compose(const SE3& b, Matrix6* d_ab_d_a, Matrix6* d_ab_d_b) const {
    if (d_ab_d_a != nullptr) *d_ab_d_a = b.Inverse().Adjoint();
    if (d_ab_d_b != nullptr) d_ab_d_b->setIdentity();
    return *this * b;
  }

  Vector3 operator*(const Vector3& p) const { return R_ * p + t_; }
  // T p with d_tp_d_t = [R, -R hat(p)] and d_tp_d_p = R.
  Vector3 Act(const Vector3& p, Matrix36* d_tp_d_t, Matrix3* d_tp_d_p) const {
    const Matrix3 R = R_.Matrix();
    if (d_tp_d_t != nullptr) {
      d_tp_d_t->template leftCols<3>() = R;
      d_tp_d_t->template rightCols<3>() = -R * SO3<T>::Hat(p);
    }
    if (d_tp_d_p != nullptr) *d_tp_d_p = R;
    return R * p + t_;
  }

  // Ad(T) = [R, hat(t) R; 0, R], so that T Exp(xi) T^-1 = Exp(Ad(T) xi).
  Matrix6 Adjoint() const {
    const Matrix3 R = R_.Matrix();
    Matrix6 ad;
    ad << R, SO3<T>::Hat(t_) * R, Matrix3::Zero(), R;
    return ad;
  }

  Matrix4 Matrix() const {
    Matrix4 m = Matrix4::Identity();
    m.template topLeftCorner<3, 3>() = R_.Matrix();
    m.template topRightCorner<3, 1>() = t_;
    return m;
  }

  const SO3<T>& rotation() const { return R_; }
  const Vector3& translation() const { return t_; }
  Vector3& translation() { return t_; }

  template <typename U>
  SE3<U> Cast() const {
    return SE3<U>(R_.template Cast<U>(), t_.template cast<U>());
  }

 private:
  SO3<T> R_;
  Vector3 t_;
};

using SE3d = SE3<double>;

}  // namespace cairn::factors
