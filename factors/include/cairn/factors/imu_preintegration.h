// On-manifold IMU preintegration.
//
// Reference: C. Forster, L. Carlone, F. Dellaert, D. Scaramuzza, "On-Manifold Preintegration for
// Real-Time Visual-Inertial Odometry", IEEE Transactions on Robotics 33(1), 2017 (TRO 2017).
//
// Frames and units. The body frame B is the IMU frame. Measurements are the body-frame angular
// rate gyro = w_B + b_g + n_g [rad/s] and specific force accel = R_WB^T (a_W - g) + b_a + n_a
// [m/s^2], with gravity g in the world frame (e.g. (0, 0, -9.81)). Times are double seconds.
// Between times t_i and t_j = t_i + delta_t the preintegrated measurements are, with the bias
// held at the linearisation point b_bar,
//   DeltaR = R_i^T R_j,
//   DeltaV = R_i^T (v_j - v_i - g delta_t),
//   DeltaP = R_i^T (p_j - p_i - v_i delta_t - 1/2 g delta_t^2),
// where (R, p) = world_from_body and v is the body velocity in the world frame.
//
// Discretisation. Each interval [t0, t1] (dt = t1 - t0) carries one measurement (gyro, accel),
// held constant over it. With w = gyro - b_g, a = accel - b_a, phi = w dt, M = Exp(phi / 2) and the
// mid-interval rotation R_mid = DeltaR_k M, one step is
//   DeltaP += DeltaV dt + 1/2 R_mid a dt^2,   DeltaV += R_mid a dt,   DeltaR = DeltaR_k Exp(phi).
// Using R_mid instead of DeltaR_k (Forster's Euler step) makes the step exact to O(dt^3) for a
// constant measurement (global error O(dt^2)); at 200 Hz and 1 rad/s the Euler step would leave
// a bias of ~ dt |w| |a| / 2 ~ 2.5 cm/s per second in DeltaV, more than the accelerometer noise.
// AddMeasurement() feeds a stream of samples: each interval between two consecutive samples uses
// the mean of the two samples ("midpoint on samples").
//
// Noise. ImuNoise holds continuous-time densities as in Kalibr/EuRoC yaml files. The discrete
// noise of an interval has covariance density^2 / dt. The error state is
//   DeltaR_meas = DeltaR Exp(dphi),  DeltaV_meas = DeltaV + dv,  DeltaP_meas = DeltaP + dp,
// ordered [dphi, dv, dp] (9). Per step, x' = A x + B_g n_g + B_a n_a with
//   A   = [Exp(phi)^T 0 0;  C 1 0;  C dt/2  dt 1],   C = -DeltaR_k hat(M a) dt,
//   B_g = [Jr(phi) dt; 0; 0],   B_a = [0; R_mid dt; R_mid dt^2 / 2],
// and Covariance' = A Covariance A^T + B_g B_g^T gyro_density^2 / dt + B_a B_a^T
// accel_density^2/dt. (The gyro noise also reaches dv, dp through M; that term is O(dt^2) smaller
// and is neglected in the covariance, but kept in the bias Jacobians.) Internally the covariance
// is propagated for the start-frame rotation error dtheta = DeltaR dphi, where A becomes
// [I 0 0; C' I 0; C' dt/2, dt I, I] with C' = -dt hat(DeltaR_k M a) and every product with it is
// a cross product; Covariance() maps it back to [dphi, dv, dp].
//
// Bias Jacobians (as in Forster et al., adapted to the step above). With delta_bg = b_g - b_bar_g
// and delta_ba = b_a - b_bar_a the bias-corrected measurements are, to first order,
//   DeltaR(b) = DeltaR Exp(d_R_d_bg delta_bg),
//   DeltaV(b) = DeltaV + d_v_d_bg delta_bg + d_v_d_ba delta_ba,
//   DeltaP(b) = DeltaP + d_p_d_bg delta_bg + d_p_d_ba delta_ba.
// When the bias estimate moves farther than the options' thresholds from b_bar, Reintegrate()
// re-runs the integration from the stored samples at the new linearisation point.
//
// Cost: one interval is ~1000 flops on fixed-size Eigen types (no sin/cos/sqrt below 0.1 rad per
// step); the only allocation is the growth of the stored sample vector, which Reserve() and
// Reset() (keeps the capacity) avoid in a long-lived object.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/se3.h"
#include "cairn/factors/so3.h"

namespace cairn::factors {

// Magnitude of the default gravity [m/s^2]; the default world frame has z up.
inline constexpr double kDefaultGravityMagnitude = 9.81;
inline Eigen::Vector3d DefaultGravity() { return {0.0, 0.0, -kDefaultGravityMagnitude}; }

// Continuous-time IMU noise densities (Kalibr / EuRoC sensor.yaml names and units). The defaults
// are those of the EuRoC ADIS16448 (euroc mav0/imu0/sensor.yaml).
struct ImuNoise {
  // White noise of the gyroscope [rad/s/sqrt(Hz)] (gyroscope_noise_density).
  double gyro_noise_density = 1.6968e-4;
  // White noise of the accelerometer [m/s^2/sqrt(Hz)] (accelerometer_noise_density).
  double accel_noise_density = 2.0e-3;
  // Gyroscope bias random walk [rad/s^2/sqrt(Hz)] (gyroscope_random_walk).
  double gyro_random_walk = 1.9393e-5;
  // Accelerometer bias random walk [m/s^3/sqrt(Hz)] (accelerometer_random_walk).
  double accel_random_walk = 3.0e-3;

  // Throws std::invalid_argument naming the first field that is not finite and positive.
  void Check() const;
};

// IMU biases, in the body (IMU) frame.
struct ImuBias {
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   // [rad/s]
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  // [m/s^2]

  // [gyro; accel]: the layout of the bias parameter block of ImuFactor.
  Eigen::Matrix<double, 6, 1> ToVector() const {
    Eigen::Matrix<double, 6, 1> v;
    v << gyro, accel;
    return v;
  }
  static ImuBias FromData(const double* gyro_accel) {
    ImuBias b;
    b.gyro = Eigen::Vector3d(gyro_accel[0], gyro_accel[1], gyro_accel[2]);
    b.accel = Eigen::Vector3d(gyro_accel[3], gyro_accel[4], gyro_accel[5]);
    return b;
  }
};

// Navigation state of the body: pose world_from_body and velocity in the world frame [m/s].
struct NavState {
  SE3d world_from_body;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
};

// Preintegrated measurements (DeltaR, DeltaV, DeltaP), e.g. bias-corrected.
struct ImuDelta {
  SO3d delta_R;
  Eigen::Vector3d delta_v = Eigen::Vector3d::Zero();
  Eigen::Vector3d delta_p = Eigen::Vector3d::Zero();
};

struct ImuPreintegrationOptions {
  // ReintegrateIfNeeded() re-integrates when |b_g - b_bar_g| exceeds this [rad/s] ...
  double reintegration_gyro_bias_threshold = 0.01;
  // ... or when |b_a - b_bar_a| exceeds this [m/s^2].
  double reintegration_accel_bias_threshold = 0.1;

  // Throws std::invalid_argument naming the first field that is not finite and positive.
  void Check() const;
};

class ImuPreintegration {
 public:
  using Matrix3 = Eigen::Matrix3d;
  using Matrix9 = Eigen::Matrix<double, 9, 9>;

  // One integrated interval: duration [s] and the measurement held over it.
  struct Sample {
    double dt;
    Eigen::Vector3d gyro;
    Eigen::Vector3d accel;
  };

  // Checks `noise` and `options` (std::invalid_argument naming the field) and the bias (finite).
  explicit ImuPreintegration(const ImuNoise& noise = ImuNoise(),
                             const ImuBias& linearization_bias = ImuBias(),
                             const ImuPreintegrationOptions& options = ImuPreintegrationOptions());

  // Integrates the measurement (gyro [rad/s], accel [m/s^2]) held constant over [t0, t1]. The
  // first call fixes the start time; later calls must continue at the previous t1 (within 1 us).
  // Throws std::invalid_argument (naming the sample index) when t1 <= t0, the interval does not
  // continue the previous one, or a value is not finite; the state is then unchanged.
  void Integrate(double t0, double t1, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel);

  // Sample stream: the first call opens the stream at `timestamp`; every later call integrates
  // [previous timestamp, timestamp] with the mean of the two samples. After Integrate() calls the
  // first sample must be at end_time(). Same errors as Integrate() (timestamps must increase).
  void AddMeasurement(double timestamp, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel);

  // Starts a new, empty integration at `linearization_bias` (same noise and options), keeping the
  // sample buffer's capacity so that a long-lived object integrates without allocating.
  void Reset(const ImuBias& linearization_bias);
  // Reserves room for `num_samples` stored samples.
  void Reserve(int num_samples) { samples_.reserve(num_samples); }

  // Re-integrates every stored sample at the new linearisation point (resets deltas, covariance
  // and Jacobians, keeps the samples and start time).
  void Reintegrate(const ImuBias& new_linearization_bias);
  // Reintegrate(bias) when `bias` is farther from the linearisation point than the options'
  // thresholds; returns whether it did.
  bool ReintegrateIfNeeded(const ImuBias& bias);

  // Bias-corrected measurements (first order in bias - linearization_bias(), see above).
  ImuDelta Corrected(const ImuBias& bias) const;

  // State at end_time() predicted from `state_i` at start_time(): R_j = R_i DeltaR,
  // v_j = v_i + g dt + R_i DeltaV, p_j = p_i + v_i dt + g dt^2 / 2 + R_i DeltaP, with the deltas
  // at the linearisation point or corrected for `bias`.
  NavState Predict(const NavState& state_i, const Eigen::Vector3d& gravity) const;
  NavState Predict(const NavState& state_i, const ImuBias& bias,
                   const Eigen::Vector3d& gravity) const;

  double delta_t() const { return delta_t_; }
  double start_time() const { return start_time_; }
  double end_time() const { return start_time_ + delta_t_; }
  int num_samples() const { return static_cast<int>(samples_.size()); }
  const std::vector<Sample>& samples() const { return samples_; }
  const ImuNoise& noise() const { return noise_; }
  const ImuBias& linearization_bias() const { return bias_; }
  const ImuPreintegrationOptions& options() const { return options_; }

  SO3d DeltaR() const { return SO3d(delta_q_); }
  const Eigen::Vector3d& DeltaV() const { return delta_v_; }
  const Eigen::Vector3d& DeltaP() const { return delta_p_; }
  // Covariance of [dphi, dv, dp] (9x9, symmetric).
  Matrix9 Covariance() const;

  const Matrix3& d_R_d_bg() const { return d_R_d_bg_; }
  const Matrix3& d_v_d_bg() const { return d_v_d_bg_; }
  const Matrix3& d_v_d_ba() const { return d_v_d_ba_; }
  const Matrix3& d_p_d_bg() const { return d_p_d_bg_; }
  const Matrix3& d_p_d_ba() const { return d_p_d_ba_; }

 private:
  void ResetIntegration();
  // Throws std::invalid_argument "ImuPreintegration::<where>: sample <index>: <what>".
  [[noreturn]] void Fail(const char* where, const std::string& what) const;
  // Validates an interval [t0, t1] and its measurement.
  void CheckSample(const char* where, double t0, double t1, const Eigen::Vector3d& gyro,
                   const Eigen::Vector3d& accel) const;
  // One step of the recursion (no checks, no storage).
  void Propagate(double dt, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel);

  ImuNoise noise_;
  ImuBias bias_;
  ImuPreintegrationOptions options_;
  std::vector<Sample> samples_;

  double start_time_ = 0.0;
  double delta_t_ = 0.0;
  bool has_last_measurement_ = false;  // AddMeasurement() stream state
  double last_timestamp_ = 0.0;
  Eigen::Vector3d last_gyro_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_accel_ = Eigen::Vector3d::Zero();

  Eigen::Quaterniond delta_q_ = Eigen::Quaterniond::Identity();  // DeltaR
  Matrix3 delta_R_matrix_ = Matrix3::Identity();
  Eigen::Vector3d delta_v_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d delta_p_ = Eigen::Vector3d::Zero();
  // Upper blocks of the covariance of [dphi, dv, dp].
  Matrix3 cov_RR_ = Matrix3::Zero(), cov_Rv_ = Matrix3::Zero(), cov_Rp_ = Matrix3::Zero();
  Matrix3 cov_vv_ = Matrix3::Zero(), cov_vp_ = Matrix3::Zero(), cov_pp_ = Matrix3::Zero();
  Matrix3 d_R_d_bg_ = Matrix3::Zero();
  Matrix3 d_v_d_bg_ = Matrix3::Zero(), d_v_d_ba_ = Matrix3::Zero();
  Matrix3 d_p_d_bg_ = Matrix3::Zero(), d_p_d_ba_ = Matrix3::Zero();
};

}  // namespace cairn::factors
