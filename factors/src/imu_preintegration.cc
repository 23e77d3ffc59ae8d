#include "cairn/factors/imu_preintegration.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include "cairn/core/check.h"

namespace cairn::factors {
namespace {

// Consecutive Integrate() intervals must meet within this [s].
constexpr double kContinuityTolerance = 1e-6;

}  // namespace

void ImuNoise::Check() const {
  core::RequirePositive("ImuNoise", "gyro_noise_density", gyro_noise_density);
  core::RequirePositive("ImuNoise", "accel_noise_density", accel_noise_density);
  core::RequirePositive("ImuNoise", "gyro_random_walk", gyro_random_walk);
  core::RequirePositive("ImuNoise", "accel_random_walk", accel_random_walk);
}

void ImuPreintegrationOptions::Check() const {
  core::RequirePositive("ImuPreintegrationOptions", "reintegration_gyro_bias_threshold",
                        reintegration_gyro_bias_threshold);
  core::RequirePositive("ImuPreintegrationOptions", "reintegration_accel_bias_threshold",
                        reintegration_accel_bias_threshold);
}

ImuPreintegration::ImuPreintegration(const ImuNoise& noise, const ImuBias& linearization_bias,
                                     const ImuPreintegrationOptions& options)
    : noise_(noise), bias_(linearization_bias), options_(options) {
  noise_.Check();
  options_.Check();
  if (!bias_.gyro.allFinite() || !bias_.accel.allFinite()) {
    throw std::invalid_argument("ImuPreintegration: linearization_bias is not finite");
  }
}

[[noreturn]] void ImuPreintegration::Fail(const char* where, const std::string& what) const {
  std::ostringstream msg;
  msg << "ImuPreintegration::" << where << ": sample " << samples_.size() << ": " << what;
  throw std::invalid_argument(msg.str());
}

void ImuPreintegration::CheckSample(const char* where, double t0, double t1,
                                    const Eigen::Vector3d& gyro,
                                    const Eigen::Vector3d& accel) const {
  // The message stream is only built on failure (this runs once per sample).
  const auto fail_with_times = [&](const char* what, double a, double b) {
    std::ostringstream s;
    s.precision(17);
    s << what << " (" << a << ", " << b << ")";
    Fail(where, s.str());
  };
  if (!std::isfinite(t0) || !std::isfinite(t1)) fail_with_times("timestamp is not finite", t0, t1);
  if (!(t1 > t0)) fail_with_times("non-increasing timestamps", t0, t1);
  if (!samples_.empty() && std::abs(t0 - end_time()) > kContinuityTolerance) {
    fail_with_times("interval start does not continue the integration (start, integration ends at)",
                    t0, end_time());
  }
  if (!gyro.allFinite()) Fail(where, "gyro measurement is not finite");
  if (!accel.allFinite()) Fail(where, "accel measurement is not finite");
}

void ImuPreintegration::Integrate(double t0, double t1, const Eigen::Vector3d& gyro,
                                  const Eigen::Vector3d& accel) {
  CheckSample("Integrate", t0, t1, gyro, accel);
  has_last_measurement_ = false;
  if (samples_.empty()) start_time_ = t0;
  const double dt = t1 - t0;
  samples_.push_back({dt, gyro, accel});
  Propagate(dt, gyro, accel);
}

void ImuPreintegration::AddMeasurement(double timestamp, const Eigen::Vector3d& gyro,
                                       const Eigen::Vector3d& accel) {
  if (!has_last_measurement_) {
    // Opening sample: validated and remembered; nothing is integrated yet.
    std::ostringstream s;
    s.precision(17);
    if (!std::isfinite(timestamp)) {
      s << "timestamp is not finite (" << timestamp << ")";
      Fail("AddMeasurement", s.str());
    }
    if (!samples_.empty() && std::abs(timestamp - end_time()) > kContinuityTolerance) {
      s << "timestamp " << timestamp << " does not continue the integration ending at "
        << end_time();
      Fail("AddMeasurement", s.str());
    }
    if (!gyro.allFinite()) Fail("AddMeasurement", "gyro measurement is not finite");
    if (!accel.allFinite()) Fail("AddMeasurement", "accel measurement is not finite");
    has_last_measurement_ = true;
    last_timestamp_ = timestamp;
    last_gyro_ = gyro;
    last_accel_ = accel;
    return;
  }
  CheckSample("AddMeasurement", last_timestamp_, timestamp, gyro, accel);
  if (samples_.empty()) start_time_ = last_timestamp_;
  const double dt = timestamp - last_timestamp_;
  const Eigen::Vector3d mean_gyro = 0.5 * (last_gyro_ + gyro);
  const Eigen::Vector3d mean_accel = 0.5 * (last_accel_ + accel);
  samples_.push_back({dt, mean_gyro, mean_accel});
  Propagate(dt, mean_gyro, mean_accel);
  last_timestamp_ = timestamp;
  last_gyro_ = gyro;
  last_accel_ = accel;
}

void ImuPreintegration::ResetIntegration() {
  delta_t_ = 0.0;
  delta_q_.setIdentity();
  delta_R_matrix_.setIdentity();
  delta_v_.setZero();
  delta_p_.setZero();
  cov_RR_.setZero();
  cov_Rv_.setZero();
  cov_Rp_.setZero();
  cov_vv_.setZero();
  cov_vp_.setZero();
  cov_pp_.setZero();
  d_R_d_bg_.setZero();
  d_v_d_bg_.setZero();
  d_v_d_ba_.setZero();
  d_p_d_bg_.setZero();
  d_p_d_ba_.setZero();
}

void ImuPreintegration::Reset(const ImuBias& linearization_bias) {
  if (!linearization_bias.gyro.allFinite() || !linearization_bias.accel.allFinite()) {
    throw std::invalid_argument("ImuPreintegration::Reset: linearization_bias is not finite");
  }
  bias_ = linearization_bias;
  samples_.clear();
  start_time_ = 0.0;
  has_last_measurement_ = false;
  ResetIntegration();
}

void ImuPreintegration::Reintegrate(const ImuBias& new_linearization_bias) {
  if (!new_linearization_bias.gyro.allFinite() || !new_linearization_bias.accel.allFinite()) {
    throw std::invalid_argument("ImuPreintegration::Reintegrate: bias is not finite");
  }
  bias_ = new_linearization_bias;
  ResetIntegration();
  for (const Sample& s : samples_) Propagate(s.dt, s.gyro, s.accel);
}

bool ImuPreintegration::ReintegrateIfNeeded(const ImuBias& bias) {
  if ((bias.gyro - bias_.gyro).norm() <= options_.reintegration_gyro_bias_threshold &&
      (bias.accel - bias_.accel).norm() <= options_.reintegration_accel_bias_threshold) {
    return false;
  }
  Reintegrate(bias);
  return true;
}

namespace {

// Exp(phi) as a unit quaternion; series below 0.05 rad (error < 1e-17), so that the hot loop
// avoids sin, cos and sqrt for IMU-rate steps.
Eigen::Quaterniond SmallExp(const Eigen::Vector3d& phi) {
  const double u = phi.squaredNorm();
  Eigen::Quaterniond q;
  if (u < 2.5e-3) {
    q.w() = 1.0 - u * (1.0 / 8.0 - u * (1.0 / 384.0 - u * (1.0 / 46080.0)));
    q.vec() = phi * (0.5 - u * (1.0 / 48.0 - u * (1.0 / 3840.0 - u * (1.0 / 645120.0))));
  } else {
    const double theta = std::sqrt(u);
    q.w() = std::cos(0.5 * theta);
    q.vec() = phi * (std::sin(0.5 * theta) / theta);
  }
  return q;
}

// A 3x3 product written out so that it is inlined and unrolled: Eigen leaves fixed 3x3 products
// in this function as out-of-line loops, about a third of a step's time.
inline Eigen::Matrix3d Mul(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  Eigen::Matrix3d c;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) c(i, j) = a(i, 0) * b(0, j) + a(i, 1) * b(1, j) + a(i, 2) * b(2, j);
  }
  return c;
}

// hat(w) X: the cross product of w with each column of X.
inline Eigen::Matrix3d CrossCols(const Eigen::Vector3d& w, const Eigen::Matrix3d& X) {
  Eigen::Matrix3d Y;
  for (int c = 0; c < 3; ++c) {
    Y(0, c) = w(1) * X(2, c) - w(2) * X(1, c);
    Y(1, c) = w(2) * X(0, c) - w(0) * X(2, c);
    Y(2, c) = w(0) * X(1, c) - w(1) * X(0, c);
  }
  return Y;
}

}  // namespace

// flatten: inline every Eigen kernel of the step (GCC leaves the 3x3 products out of line).
#if defined(__GNUC__)
__attribute__((flatten))
#endif
void ImuPreintegration::Propagate(double dt, const Eigen::Vector3d& gyro,
                                  const Eigen::Vector3d& accel) {
  using Vector3 = Eigen::Vector3d;
  const double dt2 = dt * dt;
  const double half_dt = 0.5 * dt;
  const Vector3 a = accel - bias_.accel;
  const Vector3 phi = (gyro - bias_.gyro) * dt;

  // Half-step rotation M = Exp(phi / 2) and the full step Exp(phi) = M M.
  const Eigen::Quaterniond half_q = SmallExp(0.5 * phi);
  const Eigen::Quaterniond step_q = half_q * half_q;
  const Matrix3 M = half_q.toRotationMatrix();
  const Matrix3 step_matrix = step_q.toRotationMatrix();
  const Matrix3& R = delta_R_matrix_;  // DeltaR_k
  const Matrix3 R_mid = Mul(R, M);
  const Vector3 a_mid = M * a;        // M a
  const Vector3 a_world = R * a_mid;  // R_mid a
  // DeltaR_k hat(M a) = hat(DeltaR_k M a) DeltaR_k: column-wise cross products with a_world.
  Matrix3 R_hat_Ma;
  for (int c = 0; c < 3; ++c) R_hat_Ma.col(c) = a_world.cross(R.col(c));
  const Matrix3 C = -dt * R_hat_Ma;  // d(DeltaV_{k+1}) / d(dphi_k)

  // Jr(phi) = I - ca K + cb K^2 and Jl(phi / 2) = I + ha K / 2 + hb K^2 / 4, K = hat(phi).
  double ca, cb, ha, hb;
  SO3d::JacobianCoefficients(phi, &ca, &cb);
  SO3d::JacobianCoefficients(0.5 * phi, &ha, &hb);
  const Matrix3 K = SO3d::Hat(phi);
  const Matrix3 K2 = phi * phi.transpose() - phi.squaredNorm() * Matrix3::Identity();  // K^2
  const Matrix3 Jr = Matrix3::Identity() - ca * K + cb * K2;
  // d(R_mid a) / d(b_g) = R_mid hat(a) Jr(phi/2) dt/2 = R_hat_Ma Jl(phi/2) dt/2 = G dt/2.
  const Matrix3 G = R_hat_Ma + Mul(R_hat_Ma, (0.5 * ha) * K + (0.25 * hb) * K2);

  // Bias Jacobians (use the step-k values on the right-hand side).
  const Matrix3 C_dRdbg = Mul(C, d_R_d_bg_);
  d_p_d_ba_ += dt * d_v_d_ba_ - (0.5 * dt2) * R_mid;
  d_p_d_bg_ += dt * d_v_d_bg_ + half_dt * C_dRdbg + (0.25 * dt2 * dt) * G;
  d_v_d_ba_ -= dt * R_mid;
  d_v_d_bg_ += C_dRdbg + (0.5 * dt2) * G;
  const Matrix3 Et = step_matrix.transpose();  // Exp(phi)^T
  d_R_d_bg_ = Mul(Et, d_R_d_bg_) - dt * Jr;

  // Covariance. It is propagated for the rotation error expressed in the start frame,
  // dtheta = DeltaR dphi (the other blocks unchanged), where the step matrix is
  //   A' = [I 0 0; C' I 0; C' dt/2, dt I, I],  C' = C DeltaR_k^T = hat(c),  c = -dt DeltaR_k M a,
  // so that every product with it is a set of cross products; Covariance() maps back to dphi.
  // The gyro noise enters as DeltaR_{k+1} Jr dt n_g, with covariance
  //   gyro_var (DeltaR_{k+1} Jr Jr^T DeltaR_{k+1}^T) = gyro_var (I + jj hat(DeltaR_{k+1} phi)^2).
  const Vector3 c_vec = -dt * a_world;
  const Matrix3 X = CrossCols(c_vec, cov_RR_);  // C' RR
  const Matrix3 Vr = X + cov_Rv_.transpose();   // rows of A' Sigma for dv
  const Matrix3 CRv = CrossCols(c_vec, cov_Rv_);
  const Matrix3 CRp = CrossCols(c_vec, cov_Rp_);
  const Matrix3 Vv = CRv + cov_vv_;
  const Matrix3 Vp = CRp + cov_vp_;
  const Matrix3 Pr = half_dt * X + dt * cov_Rv_.transpose() + cov_Rp_.transpose();  // for dp
  const Matrix3 Pv = half_dt * CRv + dt * cov_vv_ + cov_vp_.transpose();
  const Matrix3 Pp = half_dt * CRp + dt * cov_vp_ + cov_pp_;
  // Right products by C'^T: M C'^T = (C' M^T)^T.
  const Matrix3 Xt = X.transpose();                                // RR C'^T (RR symmetric)
  const Matrix3 W = CrossCols(c_vec, Vr.transpose()).transpose();  // Vr C'^T
  const Matrix3 Q = CrossCols(c_vec, Pr.transpose()).transpose();  // Pr C'^T
  const double gyro_var = noise_.gyro_noise_density * noise_.gyro_noise_density * dt;
  const double accel_var = noise_.accel_noise_density * noise_.accel_noise_density * dt;
  // Jr Jr^T = I + (2 cb - ca^2 - cb^2 |phi|^2) K^2 (K^T = -K, K^4 = -|phi|^2 K^2).
  const double jj = 2.0 * cb - ca * ca - cb * cb * phi.squaredNorm();
  cov_pp_ = half_dt * Q + dt * Pv + Pp;
  cov_vp_ = half_dt * W + dt * Vv + Vp;
  cov_vv_ = W + Vv;
  cov_Rp_ = half_dt * Xt + dt * cov_Rv_ + cov_Rp_;
  cov_Rv_ = Xt + cov_Rv_;
  // B_a B_a^T accel_density^2 / dt: R_mid R_mid^T = I. cov_RR_ gets only the gyro noise (below).
  cov_vv_.diagonal().array() += accel_var;
  cov_vp_.diagonal().array() += half_dt * accel_var;
  cov_pp_.diagonal().array() += 0.25 * dt2 * accel_var;

  // Deltas; the quaternion is re-normalised to first order (it stays within 1e-16 of unit).
  delta_p_ += dt * delta_v_ + (0.5 * dt2) * a_world;
  delta_v_ += dt * a_world;
  delta_q_ = delta_q_ * step_q;
  delta_q_.coeffs() *= 0.5 * (3.0 - delta_q_.squaredNorm());
  delta_R_matrix_ = delta_q_.toRotationMatrix();
  delta_t_ += dt;
  const Vector3 phi_start = delta_R_matrix_ * phi;  // hat(phi_start)^2 = DeltaR K^2 DeltaR^T
  cov_RR_ += (gyro_var * jj) * (phi_start * phi_start.transpose());
  cov_RR_.diagonal().array() += gyro_var * (1.0 - jj * phi_start.squaredNorm());
}

ImuPreintegration::Matrix9 ImuPreintegration::Covariance() const {
  // The blocks hold the start-frame rotation error dtheta = DeltaR dphi (see Propagate).
  const Matrix3 Rt = delta_R_matrix_.transpose();
  const Matrix3 cov_phi_phi = Rt * cov_RR_ * delta_R_matrix_;
  const Matrix3 cov_phi_v = Rt * cov_Rv_;
  const Matrix3 cov_phi_p = Rt * cov_Rp_;
  Matrix9 cov;
  cov.block<3, 3>(0, 0) = 0.5 * (cov_phi_phi + cov_phi_phi.transpose());
  cov.block<3, 3>(0, 3) = cov_phi_v;
  cov.block<3, 3>(0, 6) = cov_phi_p;
  cov.block<3, 3>(3, 0) = cov_phi_v.transpose();
  cov.block<3, 3>(3, 3) = 0.5 * (cov_vv_ + cov_vv_.transpose());
  cov.block<3, 3>(3, 6) = cov_vp_;
  cov.block<3, 3>(6, 0) = cov_phi_p.transpose();
  cov.block<3, 3>(6, 3) = cov_vp_.transpose();
  cov.block<3, 3>(6, 6) = 0.5 * (cov_pp_ + cov_pp_.transpose());
  return cov;
}

ImuDelta ImuPreintegration::Corrected(const ImuBias& bias) const {
  const Eigen::Vector3d dbg = bias.gyro - bias_.gyro;
  const Eigen::Vector3d dba = bias.accel - bias_.accel;
  ImuDelta d;
  d.delta_R = DeltaR() * SO3d::Exp(d_R_d_bg_ * dbg);
  d.delta_v = delta_v_ + d_v_d_bg_ * dbg + d_v_d_ba_ * dba;
  d.delta_p = delta_p_ + d_p_d_bg_ * dbg + d_p_d_ba_ * dba;
  return d;
}

namespace {

NavState PredictFrom(const NavState& state_i, const ImuDelta& d, double dt,
                     const Eigen::Vector3d& gravity) {
  const SO3d& R_i = state_i.world_from_body.rotation();
  const Eigen::Vector3d& p_i = state_i.world_from_body.translation();
  const Eigen::Vector3d& v_i = state_i.velocity;
  NavState s;
  s.world_from_body =
      SE3d(R_i * d.delta_R, p_i + v_i * dt + 0.5 * dt * dt * gravity + R_i * d.delta_p);
  s.velocity = v_i + gravity * dt + R_i * d.delta_v;
  return s;
}

}  // namespace

NavState ImuPreintegration::Predict(const NavState& state_i, const Eigen::Vector3d& gravity) const {
  return PredictFrom(state_i, ImuDelta{DeltaR(), delta_v_, delta_p_}, delta_t_, gravity);
}

NavState ImuPreintegration::Predict(const NavState& state_i, const ImuBias& bias,
                                    const Eigen::Vector3d& gravity) const {
  return PredictFrom(state_i, Corrected(bias), delta_t_, gravity);
}

}  // namespace cairn::factors
