// Sim(3): similarity transforms S = (s, R, t), acting as p -> s R p + t (s > 0).
//
// Tangent xi = [rho; phi; sigma] (7-vector) with s = exp(sigma) and
//   hat(xi) = [hat(phi) + sigma I, rho; 0, 0],
//   Exp(xi) = (exp(sigma), Exp_SO3(phi), W(phi, sigma) rho),
//   W = integral_0^1 exp(sigma u) Exp_SO3(phi u) du = a I + b hat(phi) + c hat(phi)^2.
// Perturbations are on the right, S (+) d = S * Exp(d), as for SE(3) (see so3.h).
// Memory layout (ToData/FromData, Ceres parameter blocks): [qx, qy, qz, qw, tx, ty, tz, s].
// Used for monocular loop closure, where the scale of the map drifts (Strasdat et al., RSS 2010).
#pragma once

#include <Eigen/LU>

#include "cairn/factors/se3.h"

namespace cairn::factors {

namespace internal {

// Power series of the moments integral_0^1 u^n exp(sigma u) du = sum_k sigma^k / (k! (n + k + 1))
// for |sigma| < 1; 20 terms leave a tail below 1 / (20! 21) < 1e-19.
inline constexpr int kMomentSeriesTerms = 20;
struct MomentSeries {
  double coeffs[kMomentSeriesTerms];
};
constexpr MomentSeries MakeMomentSeries(int n) {
  MomentSeries series{};
  double factorial = 1.0;
  for (int k = 0; k < kMomentSeriesTerms; ++k) {
    series.coeffs[k] = 1.0 / (factorial * (n + k + 1));
    factorial *= k + 1;
  }
  return series;
}
inline constexpr MomentSeries kMomentSeries0 = MakeMomentSeries(0);
inline constexpr MomentSeries kMomentSeries6 = MakeMomentSeries(6);

}  // namespace internal

template <typename T>
class Sim3 {
 public:
  using Scalar = T;
  using Vector3 = Eigen::Matrix<T, 3, 1>;
  using Vector7 = Eigen::Matrix<T, 7, 1>;
  using Matrix3 = Eigen::Matrix<T, 3, 3>;
  using Matrix7 = Eigen::Matrix<T, 7, 7>;
  using Matrix37 = Eigen::Matrix<T, 3, 7>;
  using Matrix4 = Eigen::Matrix<T, 4, 4>;
  static constexpr int kDof = 7;
  static constexpr int kAmbient = 8;

  Sim3() : t_(Vector3::Zero()), s_(T(1)) {}
  Sim3(const SO3<T>& R, const Vector3& t, const T& s) : R_(R), t_(t), s_(s) {}
  explicit Sim3(const SE3<T>& T_rigid)
      : R_(T_rigid.rotation()), t_(T_rigid.translation()), s_(T(1)) {}
  // Reads [qx, qy, qz, qw, tx, ty, tz, s].
  static Sim3 FromData(const T* data) {
    return Sim3(SO3<T>::FromData(data), Vector3(data[4], data[5], data[6]), data[7]);
  }
  void ToData(T* data) const {
    R_.ToData(data);
    data[4] = t_.x();
    data[5] = t_.y();
    data[6] = t_.z();
    data[7] = s_;
  }

  static Matrix4 Hat(const Vector7& xi) {
    Matrix4 m = Matrix4::Zero();
    m.template topLeftCorner<3, 3>() =
        SO3<T>::Hat(xi.template segment<3>(3)) + xi(6) * Matrix3::Identity();
    m.template topRightCorner<3, 1>() = xi.template head<3>();
    return m;
  }
  static Vector7 Vee(const Matrix4& m) {
    const Matrix3 A = m.template topLeftCorner<3, 3>();
    Vector7 xi;
    xi << m.template topRightCorner<3, 1>(), SO3<T>::Vee(A), A.trace() / T(3);
    return xi;
  }

  // Exp(xi); optionally d_exp_d_xi = Jr(xi) (see RightJacobian; a series, ~2 us).
  static Sim3 Exp(const Vector7& xi, Matrix7* d_exp_d_xi = nullptr) {
    using std::exp;
    const Vector3 phi = xi.template segment<3>(3);
    const T& sigma = xi(6);
    if (d_exp_d_xi != nullptr) *d_exp_d_xi = RightJacobian(xi);
    return Sim3(SO3<T>::Exp(phi), W(phi, sigma) * xi.template head<3>(), exp(sigma));
  }
  // Log(S) with the rotation angle in [0, pi]; optionally d_log_d_s = Jr(Log(S))^-1.
  Vector7 Log(Matrix7* d_log_d_s = nullptr) const {
    using std::log;
    const Vector3 phi = R_.Log();
    const T sigma = log(s_);
    Vector7 xi;
    xi << W(phi, sigma).lu().solve(t_), phi, sigma;
    if (d_log_d_s != nullptr) *d_log_d_s = RightJacobianInverse(xi);
    return xi;
  }

  // Right Jacobian of Sim(3): Exp(xi + d) = Exp(xi) * Exp(Jr(xi) d) + O(|d|^2), summed as the
  // series Jr(xi) = sum_k (-ad(xi))^k / (k + 1)! until the terms drop below 1e-17 of the sum
  // (entire, so it converges for every xi; ~20-40 products of 7x7 matrices). Jl(xi) = Jr(-xi).
  static Matrix7 RightJacobian(const Vector7& xi) {
    using std::abs;
    using std::max;
    const Matrix7 minus_ad = -SmallAdjoint(xi);
    Matrix7 term = Matrix7::Identity();
    Matrix7 sum = Matrix7::Identity();
    for (int k = 1; k < 100; ++k) {
      term = (term * minus_ad) / T(k + 1);
      sum += term;
      T term_max(0), sum_max(1);
      for (int i = 0; i < 49; ++i) {
        term_max = max(term_max, abs(term(i)));
        sum_max = max(sum_max, abs(sum(i)));
      }
      if (term_max < T(1e-17) * sum_max) break;
    }
    return sum;
  }
  static Matrix7 LeftJacobian(const Vector7& xi) { return RightJacobian(-xi); }
  // By LU; Jr is singular only at |phi| = 2 pi k, k != 0 (ad(xi) then has eigenvalues 2 pi k i).
  static Matrix7 RightJacobianInverse(const Vector7& xi) { return RightJacobian(xi).inverse(); }
  static Matrix7 LeftJacobianInverse(const Vector7& xi) { return RightJacobianInverse(-xi); }

  // ad(xi) = [hat(phi) + sigma I, hat(rho), -rho; 0, hat(phi), 0; 0, 0, 0]:
  // hat(ad(x) y) = hat(x) hat(y) - hat(y) hat(x), and Ad(Exp(xi)) = exp(ad(xi)).
  static Matrix7 SmallAdjoint(const Vector7& xi) {
    const Vector3 rho = xi.template head<3>();
    const Matrix3 phi_hat = SO3<T>::Hat(xi.template segment<3>(3));
    Matrix7 ad = Matrix7::Zero();
    ad.template block<3, 3>(0, 0) = phi_hat + xi(6) * Matrix3::Identity();
    ad.template block<3, 3>(0, 3) = SO3<T>::Hat(rho);
    ad.template block<3, 1>(0, 6) = -rho;
    ad.template block<3, 3>(3, 3) = phi_hat;
    return ad;
  }

  Sim3 Inverse() const {
    const SO3<T> R_inv = R_.Inverse();
    const T s_inv = T(1) / s_;
    return Sim3(R_inv, -(s_inv * (R_inv * t_)), s_inv);
  }
  Sim3 Inverse(Matrix7* d_inv_d_s) const {
    if (d_inv_d_s != nullptr) *d_inv_d_s = -Adjoint();
    return Inverse();
  }

  Sim3 operator*(const Sim3& b) const { return Sim3(R_ * b.R_, s_ * (R_ * b.t_) + t_, s_ * b.s_); }
  // a * b with d_ab_d_a = Ad(b^-1) and d_ab_d_b = I.
  Sim3 Compose(const Sim3& b, Matrix7* d_ab_d_a, Matrix7* d_ab_d_b) const {
    if (d_ab_d_a != nullptr) *d_ab_d_a = b.Inverse().Adjoint();
    if (d_ab_d_b != nullptr) d_ab_d_b->setIdentity();
    return *this * b;
  }

  Vector3 operator*(const Vector3& p) const { return s_ * (R_ * p) + t_; }
  // S p with d_sp_d_s = s R [I, -hat(p), p] and d_sp_d_p = s R.
  Vector3 Act(const Vector3& p, Matrix37* d_sp_d_s, Matrix3* d_sp_d_p) const {
    const Matrix3 sR = s_ * R_.Matrix();
    if (d_sp_d_s != nullptr) {
      d_sp_d_s->template leftCols<3>() = sR;
      d_sp_d_s->template middleCols<3>(3) = -sR * SO3<T>::Hat(p);
      d_sp_d_s->template rightCols<1>() = sR * p;
    }
    if (d_sp_d_p != nullptr) *d_sp_d_p = sR;
    return sR * p + t_;
  }

  // Ad(S) = [s R, hat(t) R, -t; 0, R, 0; 0, 0, 1].
  Matrix7 Adjoint() const {
    const Matrix3 R = R_.Matrix();
    Matrix7 ad = Matrix7::Zero();
    ad.template block<3, 3>(0, 0) = s_ * R;
    ad.template block<3, 3>(0, 3) = SO3<T>::Hat(t_) * R;
    ad.template block<3, 1>(0, 6) = -t_;
    ad.template block<3, 3>(3, 3) = R;
    ad(6, 6) = T(1);
    return ad;
  }

  Matrix4 Matrix() const {
    Matrix4 m = Matrix4::Identity();
    m.template topLeftCorner<3, 3>() = s_ * R_.Matrix();
    m.template topRightCorner<3, 1>() = t_;
    return m;
  }

  const SO3<T>& rotation() const { return R_; }
  const Vector3& translation() const { return t_; }
  const T& scale() const { return s_; }
  // The rigid part (R, t); the scale is dropped.
  SE3<T> Rigid() const { return SE3<T>(R_, t_); }

  template <typename U>
  Sim3<U> Cast() const {
    return Sim3<U>(R_.template Cast<U>(), t_.template cast<U>(), U(s_));
  }

  // W(phi, sigma) = integral_0^1 exp(sigma u) Exp(phi u) du, with the limits of the closed form
  // for small angle and/or small sigma.
  static Matrix3 W(const Vector3& phi, const T& sigma) {
    using std::abs;
    using std::cos;
    using std::exp;
    using std::sin;
    using std::sqrt;
    const T theta_sq = phi.squaredNorm();
    const T es = exp(sigma);
    const bool small_angle = theta_sq < T(kSmallAngle * kSmallAngle);
    // i[n] = integral_0^1 u^n exp(sigma u) du for n <= last (only i[0] above kSmallAngle).
    constexpr int kMoments = 7;
    const int last = small_angle ? kMoments - 1 : 0;
    T i[kMoments];
    if (abs(sigma) < T(1)) {
      // i[last] by its power series sum_k sigma^k / (k! (last + k + 1)) (Horner), then the
      // downward recursion i_{n-1} = (e^sigma - sigma i_n) / n, which damps errors by |sigma| / n.
      const double* coeffs =
          last == 0 ? internal::kMomentSeries0.coeffs : internal::kMomentSeries6.coeffs;
      T sum(coeffs[internal::kMomentSeriesTerms - 1]);
      for (int k = internal::kMomentSeriesTerms - 2; k >= 0; --k) sum = sum * sigma + T(coeffs[k]);
      i[last] = sum;
      for (int n = last; n > 0; --n) i[n - 1] = (es - sigma * i[n]) / T(n);
    } else {
      // The upward recursion i_n = (e^sigma - n i_{n-1}) / sigma: it amplifies errors by at most
      // n! / |sigma|^n <= 720 here, and i[n] only enters W multiplied by t^2 or t^4 <= 1e-4.
      i[0] = (es - T(1)) / sigma;
      for (int n = 1; n <= last; ++n) i[n] = (es - T(n) * i[n - 1]) / sigma;
    }
    const T a = i[0];
    // b = integral exp(sigma u) sin(t u) / t du, c = integral exp(sigma u) (1 - cos(t u)) / t^2 du.
    T b, c;
    if (small_angle) {
      // sin(t u)/t and (1 - cos(t u))/t^2 to O(t^4) (relative error < 1e-16 at t = kSmallAngle).
      b = i[1] - theta_sq * i[3] / T(6) + theta_sq * theta_sq * i[5] / T(120);
      c = i[2] / T(2) - theta_sq * i[4] / T(24) + theta_sq * theta_sq * i[6] / T(720);
    } else {
      // Closed forms; just above kSmallAngle with |sigma| << 1 they cancel to ~1e-14 relative.
      const T theta = sqrt(theta_sq);
      const T st = sin(theta);
      const T ct = cos(theta);
      const T denom = sigma * sigma + theta_sq;
      const T int_sin = (es * (sigma * st - theta * ct) + theta) / denom;
      const T int_cos = (es * (sigma * ct + theta * st) - sigma) / denom;
      b = int_sin / theta;
      c = (a - int_cos) / theta_sq;
    }
    const Matrix3 K = SO3<T>::Hat(phi);
    return a * Matrix3::Identity() + b * K + c * K * K;
  }

 private:
  SO3<T> R_;
  Vector3 t_;
  T s_;
};

using Sim3d = Sim3<double>;

}  // namespace cairn::factors
