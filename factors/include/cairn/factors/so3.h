// SO(3): rotations as unit quaternions, with exp/log and the Jacobians the residuals need.
//
// Conventions (used by every Lie group and manifold in Cairn):
//  - Storage: Eigen::Quaternion, memory order [x, y, z, w] (Eigen's coefficient order).
//  - Tangent vectors phi in R^3 (axis * angle, radians). Exp(phi) = exp(hat(phi)).
//  - Perturbations are on the RIGHT: R (+) delta = R * Exp(delta). All Jacobians of group
//    operations below, "d_out_d_in", are derivatives with respect to such right perturbations of
//    the group-valued inputs and outputs:  out(in * Exp(d)) = out(in) * Exp(J * d) + O(|d|^2).
//  - Right Jacobian Jr(phi):  Exp(phi + d) = Exp(phi) * Exp(Jr(phi) d) + O(|d|^2).
//    Left Jacobian  Jl(phi) = Jr(-phi):  Exp(phi + d) = Exp(Jl(phi) d) * Exp(phi).
//
// Every function is templated on the scalar so that autodiff (ceres::Jet) twins of the analytic
// residuals can use the same code. Small-angle branches use Taylor series so that value and
// derivative stay exact near zero; the logarithm goes through atan2 so that it is accurate up to
// and including angle pi.
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace cairn::factors {

// Below this angle (radians) the Jacobian coefficients switch to their Taylor series.
inline constexpr double kSmallAngle = 1e-2;

template <typename T>
class SO3 {
 public:
  using Scalar = T;
  using Vector3 = Eigen::Matrix<T, 3, 1>;
  using Matrix3 = Eigen::Matrix<T, 3, 3>;
  using Quaternion = Eigen::Quaternion<T>;
  static constexpr int kDof = 3;
  static constexpr int kAmbient = 4;

  SO3() : q_(Quaternion::Identity()) {}
  // The quaternion is normalised; it must not be zero.
  explicit SO3(const Quaternion& q) : q_(q.normalized()) {}
  // Projects R onto SO(3) through Eigen's quaternion conversion (R must be a rotation).
  static SO3 FromMatrix(const Matrix3& R) { return SO3(Quaternion(R)); }
  // Reads [x, y, z, w] from memory (normalised).
  static SO3 FromData(const T* xyzw) { return SO3(Quaternion(xyzw[3], xyzw[0], xyzw[1], xyzw[2])); }
  void ToData(T* xyzw) const {
    xyzw[0] = q_.x();
    xyzw[1] = q_.y();
    xyzw[2] = q_.z();
    xyzw[3] = q_.w();
  }

  static Matrix3 Hat(const Vector3& v) {
    Matrix3 m;
    m << T(0), -v.z(), v.y(), v.z(), T(0), -v.x(), -v.y(), v.x(), T(0);
    return m;
  }
  static Vector3 Vee(const Matrix3& m) { return Vector3(m(2, 1), m(0, 2), m(1, 0)); }

  // Exp(phi); optionally d_exp_d_phi = Jr(phi).
  static SO3 Exp(const Vector3& phi, Matrix3* d_exp_d_phi = nullptr) {
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T theta_sq = phi.squaredNorm();
    Quaternion q;
    if (theta_sq < T(1e-8)) {
      // cos(t/2) and sin(t/2)/t to O(t^4): exact in double below t = 1e-4.
      q.w() = T(1) - theta_sq / T(8);
      q.vec() = phi * (T(0.5) - theta_sq / T(48));
    } else {
      const T theta = sqrt(theta_sq);
      const T half = theta / T(2);
      q.w() = cos(half);
      q.vec() = phi * (sin(half) / theta);
    }
    if (d_exp_d_phi != nullptr) *d_exp_d_phi = RightJacobian(phi);
    SO3 r;
    r.q_ = q.normalized();
    return r;
  }

  // Log(R) in the ball |phi| <= pi; optionally d_log_d_r = Jr^-1(phi).
  Vector3 Log(Matrix3* d_log_d_r = nullptr) const {
    using std::atan2;
    using std::sqrt;
    // q and -q are the same rotation: use w >= 0 so that the angle is in [0, pi].
    const T sign = q_.w() < T(0) ? T(-1) : T(1);
    const T w = sign * q_.w();
    const Vector3 v = sign * q_.vec();
    const T n_sq = v.squaredNorm();
    Vector3 phi;
    if (n_sq < T(1e-16)) {
      // 2 atan(n / w) / n = (2 / w) (1 - n^2 / (3 w^2)) + O(n^4).
      phi = v * (T(2) / w) * (T(1) - n_sq / (T(3) * w * w));
    } else {
      const T n = sqrt(n_sq);
      phi = v * (T(2) * atan2(n, w) / n);
    }
    if (d_log_d_r != nullptr) *d_log_d_r = RightJacobianInverse(phi);
    return phi;
  }

  SO3 Inverse() const {
    SO3 r;
    r.q_ = q_.conjugate();
    return r;
  }
  // d(R^-1)/dR = -R (the adjoint).
  SO3 Inverse(Matrix3* d_inv_d_r) const {
    if (d_inv_d_r != nullptr) *d_inv_d_r = -Matrix();
    return Inverse();
  }

  SO3 operator*(const SO3& b) const {
    SO3 r;
    r.q_ = (q_ * b.q_).normalized();
    return r;
  }
  // a * b with d_ab_d_a = R_b^T and d_ab_d_b = I.
  SO3 Compose(const SO3& b, Matrix3* d_ab_d_a, Matrix3* d_ab_d_b) const {
    if (d_ab_d_a != nullptr) *d_ab_d_a = b.Matrix().transpose();
    if (d_ab_d_b != nullptr) d_ab_d_b->setIdentity();
    return *this * b;
  }

  Vector3 operator*(const Vector3& p) const { return q_ * p; }
  // R p with d_rp_d_r = -R hat(p) and d_rp_d_p = R.
  Vector3 Act(const Vector3& p, Matrix3* d_rp_d_r, Matrix3* d_rp_d_p) const {
    const Matrix3 R = Matrix();
    if (d_rp_d_r != nullptr) *d_rp_d_r = -R * Hat(p);
    if (d_rp_d_p != nullptr) *d_rp_d_p = R;
    return R * p;
  }

  Matrix3 Matrix() const { return q_.toRotationMatrix(); }
  // Ad_R = R: R Exp(phi) R^-1 = Exp(R phi).
  Matrix3 Adjoint() const { return Matrix(); }

  const Quaternion& quaternion() const { return q_; }

  template <typename U>
  SO3<U> Cast() const {
    return SO3<U>(q_.template cast<U>());
  }

  // Jr(phi) = I - (1 - cos t)/t^2 hat(phi) + (t - sin t)/t^3 hat(phi)^2.
  static Matrix3 RightJacobian(const Vector3& phi) {
    T a, b;
    JacobianCoefficients(phi, &a, &b);
    const Matrix3 K = Hat(phi);
    return Matrix3::Identity() - a * K + b * K * K;
  }
  // Jl(phi) = Jr(-phi).
  static Matrix3 LeftJacobian(const Vector3& phi) { return RightJacobian(-phi); }
  // Jr^-1(phi) = I + hat(phi)/2 + (1/t^2 - cot(t/2)/(2t)) hat(phi)^2; valid for t < 2 pi.
  static Matrix3 RightJacobianInverse(const Vector3& phi) {
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T theta_sq = phi.squaredNorm();
    T c;
    if (theta_sq < T(kSmallAngle * kSmallAngle)) {
      c = T(1) / T(12) + theta_sq / T(720) + theta_sq * theta_sq / T(30240);
    } else {
      const T theta = sqrt(theta_sq);
      const T half = theta / T(2);
      c = T(1) / theta_sq - cos(half) / (T(2) * theta * sin(half));
    }
    const Matrix3 K = Hat(phi);
    return Matrix3::Identity() + T(0.5) * K + c * K * K;
  }
  static Matrix3 LeftJacobianInverse(const Vector3& phi) { return RightJacobianInverse(-phi); }

  // a = (1 - cos t)/t^2, b = (t - sin t)/t^3, with Taylor series below kSmallAngle.
  static void JacobianCoefficients(const Vector3& phi, T* a, T* b) {
    using std::sin;
    using std::sqrt;
    const T theta_sq = phi.squaredNorm();
    if (theta_sq < T(kSmallAngle * kSmallAngle)) {
      *a = T(0.5) - theta_sq / T(24) + theta_sq * theta_sq / T(720);
      *b = T(1) / T(6) - theta_sq / T(120) + theta_sq * theta_sq / T(5040);
    } else {
      const T theta = sqrt(theta_sq);
      const T s = sin(theta / T(2));
      *a = T(2) * s * s / theta_sq;
      *b = (theta - sin(theta)) / (theta_sq * theta);
    }
  }

 private:
  Quaternion q_;
};

using SO3d = SO3<double>;

}  // namespace cairn::factors
