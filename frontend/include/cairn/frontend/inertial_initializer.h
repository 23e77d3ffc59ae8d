// IMU initialisation: gravity direction, biases, velocities and (monocular) scale, from a
// standstill (InitializeStatic) or from the first seconds of visual motion (InitializeInertial).
//
// Frames and units. B is the body (IMU) frame; factors/imu_preintegration.h has the measurement
// model, gyro = w_B + b_g + n_g [rad/s], accel = R_WB^T (a_W - g_W) + b_a + n_a [m/s^2]. G is a
// gravity-aligned frame: z up, gravity g_G = (0, 0, -g) with g = gravity_magnitude [m/s^2].
// Times are seconds, angles radians unless a name ends in _deg.
//
// ---- Static initialisation (OpenVINS-style standstill detection) ----
// Over the newest `window` seconds of samples, with per-axis standard deviations sigma_a, sigma_w
// (population std over the samples) and means a_mean, w_mean: the body is at rest when
// max_axis(sigma_a) <= max_accel_std, max_axis(sigma_w) <= max_gyro_std and |a_mean| is within
// gravity_magnitude_tolerance of gravity_magnitude. At rest the
// accelerometer measures R_GB^T (0, 0, g) + b_a, so the body's "up" is u = a_mean / |a_mean|, and
//   world_from_body = the smallest rotation taking u to (0, 0, 1)   (Eigen FromTwoVectors)
// i.e. the body frame levelled without changing its heading ("yaw 0"; undefined only when the
// body is upside down, u = (0, 0, -1), where an arbitrary axis is used);
//   bias.gyro = w_mean,  bias.accel = 0.
// The accelerometer bias is left at zero: its components perpendicular to u are indistinguishable
// from a tilt of the body (a horizontal bias b_perp tilts the estimate by |b_perp| / g rad) and the
// component along u is confounded with the local gravity magnitude.
//
// ---- Dynamic initialisation: inertial-only MAP (Campos, Montiel, Tardos, "Inertial-Only
// Optimization for Visual-Inertial Initialization", ICRA 2020; ORB-SLAM3, TRO 2021) ----
// Input: N keyframes with visual poses world_from_body_k = (R_k, pbar_k) in an arbitrary visual
// world W (metric for stereo/RGB-D; up to scale for mono: metric p_k = s pbar_k) and the
// preintegration of the IMU between consecutive keyframes. Unknowns:
//   world_from_gravity R_WG (2 dof: gravity in W is g_W = R_WG (0, 0, -g); yaw about G's z is
//   unobservable and left as the closed-form start chose it), scale s = exp(log_s) (fixed at 1
//   when !estimate_scale), velocities v_k in W [m/s, metric], one bias b = (b_g, b_a).
// Poses are FIXED. Per interval i -> j = i + 1 (delta_t = t_j - t_i), with the bias-corrected
// preintegration DeltaR(b), DeltaV(b), DeltaP(b) (first order in b - b_bar, see
// factors::ImuPreintegration::Corrected), the 9 residuals are those of factors::ImuFactor
// without the bias random-walk rows (inertial_only_factor.h):
//   r_R = Log(DeltaR(b)^T R_i^T R_j)
//   r_v = R_i^T (v_j - v_i - g_W delta_t) - DeltaV(b)
//   r_p = R_i^T (s (pbar_j - pbar_i) - v_i delta_t - 1/2 g_W delta_t^2) - DeltaP(b)
// whitened by the preintegration covariance, plus the bias priors
//   (b_g - prior_bias.gyro) / gyro_bias_prior_sigma,  (b_a - prior_bias.accel) /
//   accel_bias_prior_sigma.
// Steps:
//  1. Gyro bias from the rotations alone: Gauss-Newton on sum |Log(DeltaR(b_g)^T R_i^T R_j)|^2
//     (each weighted by the inverse rotation covariance) plus the gyro bias prior, with d_R_d_bg
//     (3 iterations, starting at prior_bias.gyro); the preintegrations are re-integrated when
//     b_g leaves their thresholds.
//  2. Linear alignment (Mur-Artal & Tardos, RA-L 2017; VINS-Mono LinearAlignment), b_a =
//     prior_bias.accel: the velocity and position equations above are linear in
//     x = [v_0..v_{N-1}, g_W, s]; solved by weighted least squares (rank-revealing QR, weights the
//     sqrt information of [dv, dp]), then refined twice with |g_W| = g imposed (g_W on its sphere,
//     a 2-dof tangent step as in VINS-Mono RefineGravity). Refused when the system is rank
//     deficient (constant velocity in mono) or s <= 0. R_WG starts as the smallest rotation
//     taking (0, 0, -1) to g_W / |g_W|.
//  3. MAP refinement of all unknowns with Ceres (Levenberg-Marquardt, dense QR);
//     R_WG is updated as R_WG0 Exp((dx, dy, 0)). When the bias leaves the preintegrations'
//     reintegration thresholds (factors::ImuPreintegrationOptions), copies are re-integrated at
//     the new bias and the refinement repeated (3 refinements at most).
//  4. Observability: with H = J^T J at the optimum (J the whitened Jacobian of every residual
//     over every unknown), the marginal covariance of (dx, dy, log_s) is the corresponding block
//     of H^-1; scale_relative_std = sqrt(var(log_s)) (since ds / s = d log_s) and
//     gravity_std_deg = the largest standard deviation of the tilt (dx, dy), in degrees. The
//     result is refused (success = false, reason; the estimates are still filled in) when H is
//     singular (constant velocity in mono: (s, v_k) -> (c s, c v_k) leaves every residual
//     unchanged; usually caught at step 2 already), when
//     scale_relative_std > max_scale_relative_std, or when gravity_std_deg > max_gravity_std_deg.
//     Waiting for more motion and retrying is the caller's job.
// Observability of the accelerometer bias: over a few seconds it is weak (a constant b_a is
// confounded with a gravity tilt unless the body rotates, and with the scale in mono), so the
// prior accel_bias_prior_sigma bounds it; on the tests' motion (3 s, rates up to ~0.6 rad/s) it
// comes within ~0.01 m/s^2 at EuRoC noise. The gyro bias is well observed from the rotations.
// Nothing throws on bad data (too few keyframes, short duration, unordered or non-finite times or
// poses, a null or empty preintegration, or one whose times do not match the keyframes'): success
// is false and `reason` says why. Bad options throw std::invalid_argument naming the field.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/imu_preintegration.h"
#include "cairn/factors/se3.h"
#include "cairn/factors/so3.h"
#include "cairn/frontend/imu_buffer.h"

namespace cairn::frontend {

// ---- static initialisation ----

struct StaticInitializerOptions {
  double window = 1.0;              // [s] of samples examined (the newest `window` seconds), > 0
  double max_accel_std = 0.05;      // [m/s^2] per-axis accel std over the window to call it rest
  double max_gyro_std = 0.01;       // [rad/s] per-axis gyro std over the window
  double gravity_magnitude = 9.81;  // [m/s^2]
  // Not at rest when |mean accel| differs from gravity_magnitude by more than this [m/s^2].
  double gravity_magnitude_tolerance = 0.5;
  int min_samples = 10;  // samples in the window, >= 2

  // Throws std::invalid_argument "StaticInitializerOptions.<field> ..." for a bad field.
  void Check() const;
};

struct StaticInitialization {
  bool at_rest = false;
  std::string reason;             // why not: too few samples, bad samples, moving (which std)
  factors::SO3d world_from_body;  // gravity-aligned (world z up, gravity (0,0,-g)), yaw 0
  factors::ImuBias bias;          // gyro = mean gyro; accel = 0 (see the header comment)
  double accel_std = 0.0;         // [m/s^2] largest per-axis std over the window (measured)
  double gyro_std = 0.0;          // [rad/s] largest per-axis std over the window (measured)
  int num_samples = 0;            // samples in the window
};

// `samples` in increasing time order (the newest last). Throws only for bad options.
StaticInitialization InitializeStatic(const std::vector<ImuMeasurement>& samples,
                                      const StaticInitializerOptions& options);

// ---- dynamic initialisation ----

struct InertialInitKeyframe {
  double timestamp = 0.0;  // [s]
  // Visual estimate: world frame arbitrary; metric (stereo) or up to scale (mono).
  factors::SE3d world_from_body;
  // Preintegration from the previous keyframe to this one (null for the first keyframe, ignored
  // there); its start and end times must match the keyframes' within kInertialInitTimeTolerance.
  std::shared_ptr<const factors::ImuPreintegration> preintegration;
};

// Largest mismatch [s] between a preintegration's start/end time and its keyframes' timestamps.
inline constexpr double kInertialInitTimeTolerance = 1e-3;

struct InertialInitializerOptions {
  bool estimate_scale = true;           // mono: true; stereo/RGB-D: false (scale fixed at 1)
  double gravity_magnitude = 9.81;      // [m/s^2]
  double gyro_bias_prior_sigma = 0.1;   // [rad/s], prior around prior_bias.gyro
  double accel_bias_prior_sigma = 0.1;  // [m/s^2], prior around prior_bias.accel (weak)
  factors::ImuBias prior_bias;          // e.g. from static init
  int min_keyframes = 8;                // >= 4 (the linear alignment needs 6 (N - 1) >= 3 N + 4)
  double min_duration = 1.5;            // [s] first to last keyframe, >= 0
  // Observability: refuse when the scale's relative std (from H^-1) exceeds this (mono only) ...
  double max_scale_relative_std = 0.02;
  // ... or the gravity direction's std exceeds this [deg].
  double max_gravity_std_deg = 1.0;
  int max_iterations = 50;  // Levenberg-Marquardt iterations per refinement, >= 1
  // Noise of the visual keyframe poses (>= 0): added, for both ends of an interval, to the
  // covariance of r_p [m, map units in mono] and r_R [rad]. The preintegration alone is far more
  // precise over a short interval (sigma_p ~ 2e-5 m over 50 ms at EuRoC noise) than a visual
  // position (~ 5 mm), so without it the shortest intervals dominate and pose noise biases the
  // gravity direction and accelerometer bias (3.4 deg and 0.45 m/s^2 on a rendered stereo
  // sequence, 0.5 deg and 0.1 m/s^2 with it).
  double pose_position_sigma = 0.005;
  double pose_rotation_sigma = 0.002;

  // Throws std::invalid_argument "InertialInitializerOptions.<field> ..." for a bad field.
  void Check() const;
};

struct InertialInitialization {
  bool success = false;
  std::string reason;  // why not (empty on success)
  // Rotation of the gravity-aligned frame G (z up, gravity (0, 0, -g)) into the visual world W:
  // gravity in W = world_from_gravity * (0, 0, -g).
  factors::SO3d world_from_gravity;
  double scale = 1.0;                       // metric = scale * visual (1 when !estimate_scale)
  std::vector<Eigen::Vector3d> velocities;  // per keyframe, metric, in the visual world frame W
  factors::ImuBias bias;                    // one bias for the whole window
  // From the inverse Hessian at the optimum (0 for the scale when !estimate_scale).
  double scale_relative_std = 0.0, gravity_std_deg = 0.0;
  int iterations = 0;       // Levenberg-Marquardt iterations, all refinements together
  int reintegrations = 0;   // refinements repeated after re-integrating at a new bias
  double final_cost = 0.0;  // 1/2 sum of squared whitened residuals at the optimum

  // One line: success or the reason, scale, gravity, biases, stds, iterations, cost.
  std::string ToString() const;
};

// The inertial-only MAP estimate (see the header comment). Throws only for bad options.
InertialInitialization InitializeInertial(const std::vector<InertialInitKeyframe>& keyframes,
                                          const InertialInitializerOptions& options);

}  // namespace cairn::frontend
