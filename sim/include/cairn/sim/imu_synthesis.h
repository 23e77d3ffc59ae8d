// IMU synthesis from an SE3Spline, and alignment of a real IMU log to a trajectory.
//
// Measurement model (the one of factors/imu_preintegration.h; body frame B = IMU frame):
//   gyro_k  = w_B(t_k) + b_g(t_k) + n_g,k                      [rad/s]
//   accel_k = R_WB(t_k)^T (a_W(t_k) - g) + b_a(t_k) + n_a,k    [m/s^2]
// with w_B, R_WB, a_W the spline's body angular velocity, rotation world_from_body and world
// acceleration at the sample time, and gravity g in the world frame (default (0, 0, -9.81), so
// that a body at rest with +x up measures accel = (+9.81, 0, 0)).
//
// Noise (continuous-time densities of factors::ImuNoise, Kalibr/EuRoC yaml convention). At the
// sample period dt = 1 / rate_hz:
//   white noise   n_k ~ N(0, (density / sqrt(dt))^2) per axis,
//   bias walk     b_{k+1} = b_k + random_walk * sqrt(dt) * N(0, 1) per axis,
// starting from ImuSynthesisOptions::initial_bias. Defaults are the EuRoC ADIS16448 values (gyro
// 1.6968e-4 rad/s/sqrt(Hz), accel 2.0e-3 m/s^2/sqrt(Hz), gyro walk 1.9393e-5 rad/s^2/sqrt(Hz),
// accel walk 3.0e-3 m/s^3/sqrt(Hz)).
//
// Determinism: the Gaussian samples come from SplitMix64 + Box-Muller implemented here (not
// std::normal_distribution, whose algorithm differs between standard libraries), so a seed gives
// the same bytes on every platform.
//
// Sample times are on the spline's integer-nanosecond clock (SE3Spline::start_ns()):
// t_k = start_ns + round(k * 1e9 / rate_hz), k = 0.. while t_k <= end_ns.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/imu_preintegration.h"
#include "cairn/sim/se3_spline.h"

namespace cairn::sim {

// One IMU sample with the true bias at its time (zero for a real log, which has no truth).
struct ImuSample {
  std::int64_t timestamp_ns = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   // [rad/s], body frame
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  // [m/s^2], body frame
  factors::ImuBias bias;                            // true bias included in gyro/accel
};

struct ImuSynthesisOptions {
  // Sample rate [Hz], > 0.
  double rate_hz = 200.0;
  // Add white noise and bias random walk (false: exact measurements plus the constant
  // initial_bias).
  bool add_noise = true;
  // Noise densities (EuRoC defaults).
  factors::ImuNoise noise;
  // Bias at the first sample.
  factors::ImuBias initial_bias;
  // Gravity in the world frame [m/s^2].
  Eigen::Vector3d gravity = factors::DefaultGravity();
  // Seed of the noise generator.
  std::uint64_t seed = 1;
  // Throws std::invalid_argument naming the first bad field.
  void Check() const;
};

// The noise-free measurement (gyro, accel) at a spline state, without bias.
void IdealImuMeasurement(const SplineState& state, const Eigen::Vector3d& gravity,
                         Eigen::Vector3d* gyro, Eigen::Vector3d* accel);

// Samples over [spline.start_ns(), spline.end_ns()] (see the header comment).
std::vector<ImuSample> SynthesizeImu(const SE3Spline& spline,
                                     const ImuSynthesisOptions& options = ImuSynthesisOptions());

// How a real IMU log's clock is mapped onto the trajectory's.
enum class ImuLogAlignment {
  // kAbsolute when the log overlaps at least half of the trajectory, else kStartAligned.
  kAuto,
  // Use the log's timestamps as they are (same clock as the trajectory).
  kAbsolute,
  // Shift the log so that its first sample is at the trajectory's start.
  kStartAligned,
};

struct ImuLogAlignmentResult {
  std::vector<ImuSample> samples;  // Shifted, inside [spline.start_ns(), spline.end_ns()].
  std::int64_t offset_ns = 0;      // Added to every log timestamp.
  bool start_aligned = false;      // Which mapping kAuto chose.
};

// Maps a real IMU log (increasing timestamps) onto the spline's clock and keeps the samples
// inside the spline's interval. Throws std::invalid_argument when the log is empty, its times do
// not increase strictly (naming the sample index), or no sample falls inside the interval.
ImuLogAlignmentResult AlignImuLog(const std::vector<ImuSample>& log, const SE3Spline& spline,
                                  ImuLogAlignment alignment = ImuLogAlignment::kAuto);

// Reads an ASL/EuRoC imu0/data.csv ("timestamp [ns], w_x, w_y, w_z, a_x, a_y, a_z"; '#' lines are
// comments, blank lines ignored). Throws core::ParseError "<file>:<line>: <what>" for a
// malformed line (not 7 columns, a field that is not a number) and "<file>: cannot open ..."
// when it cannot be read. Rows with a NaN or infinite value, a repeated timestamp or a timestamp
// that goes back are dropped, and gaps longer than 10 sample periods reported, as io's readers
// do (core/imu_log_screen.h); the warnings "<file>:<line>: ..." go to `warnings` when given.
std::vector<ImuSample> ReadAslImuCsv(const std::string& path,
                                     std::vector<std::string>* warnings = nullptr);

// Deterministic Gaussian generator (SplitMix64 + Box-Muller), the same on every platform.
class GaussianGenerator {
 public:
  explicit GaussianGenerator(std::uint64_t seed) : state_(seed) {}
  // Uniform in (0, 1).
  double Uniform();
  // Standard normal.
  double Normal();
  Eigen::Vector3d Normal3() { return {Normal(), Normal(), Normal()}; }

 private:
  std::uint64_t Next();
  std::uint64_t state_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace cairn::sim
