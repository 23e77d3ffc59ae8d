// SE3Spline: a C2 continuous-time trajectory world_from_body(t), as a split SO(3) x R^3 uniform
// cumulative cubic B-spline, with analytic body angular velocity/acceleration and world linear
// velocity/acceleration; fitting to timestamped poses; a built-in procedural trajectory.
//
// References: S. Lovegrove, A. Patron-Perez, G. Sibley, "Spline Fusion: A continuous-time
// representation for visual-inertial fusion with application to rolling shutter cameras", BMVC
// 2013 (cumulative B-splines on Lie groups); C. Sommer, V. Usenko, D. Schubert, N. Demmel,
// D. Cremers, "Efficient Derivative Computation for Cumulative B-Splines on Lie Groups", CVPR 2020
// (the recursions for the time derivatives used below); H. Ovren, P.-E. Forssen, "Trajectory
// representation and landmark projection for continuous-time structure from motion", IJRR 2019
// (split vs. SE(3) splines).
//
// Why split SO(3) x R^3 and not an SE(3) spline: an IMU measures the WORLD-frame acceleration of
// the body origin (rotated into the body). With the split spline the position is an ordinary cubic
// B-spline in R^3: its velocity and acceleration are exact polynomials, independent of the
// rotation, and the fit of the positions is a linear least-squares problem. An SE(3) spline
// couples translation to rotation (screw motion between control points), so a vehicle that turns
// while flying straight would be given a curved, rotation-dependent path and spurious specific
// force. Both are C2; the split form is the one recommended for visual-inertial simulation by
// Ovren & Forssen and used by Basalt's "So3Spline + RdSpline".
//
// Definition. Uniform knots with spacing dt (seconds). Control points k = 0..N-1 carry a rotation
// R_k (world_from_body) and a position p_k (body origin in the world, metres). Segment i
// (i = 0..N-4) covers t in [t0 + i dt, t0 + (i + 1) dt], u = (t - t0 - i dt) / dt in [0, 1], and
// uses control points i..i+3:
//   p(u) = p_i + sum_{j=1..3} Bc_j(u) (p_{i+j} - p_{i+j-1}),
//   R(u) = R_i * prod_{j=1..3} Exp(Bc_j(u) d_j),   d_j = Log(R_{i+j-1}^-1 R_{i+j}),
// with the cumulative cubic basis Bc(u) = Mc [1, u, u^2, u^3]^T,
//   Mc = 1/6 [6 0 0 0; 5 3 -3 1; 1 3 3 -2; 0 0 0 1]  (rows j = 0..3; Bc_0 = 1).
// The curve is C2 in t (value, velocity and acceleration continuous across knots), lies near but
// not on the control points, and is defined on [start_time(), end_time()] =
// [t0, t0 + (N - 3) dt]. Control point k is "centred" at ControlPointTime(k) = t0 + (k - 1) dt.
//
// Derivatives (Sommer et al. 2020, eqs. 8-10; body frame, right perturbation, R^T dR/dt = hat(w)).
// With A_j = Exp(Bc_j d_j), w^(0) = 0, dw^(0) = 0 and for j = 1..3
//   w^(j)  = A_j^T w^(j-1) + Bc'_j d_j,
//   dw^(j) = A_j^T dw^(j-1) + Bc''_j d_j + Bc'_j w^(j) x d_j,
// angular_velocity = w^(3) / dt [rad/s], angular_acceleration = dw^(3) / dt^2 [rad/s^2], both in
// the BODY frame; velocity = dp/du / dt [m/s] and acceleration = d2p/du2 / dt^2 [m/s^2] in the
// WORLD frame. Evaluation costs three Exp and is exact (no finite differences).
//
// Fitting (SE3Spline::Fit). Given poses (t_m, R_m, p_m) the knot spacing is shrunk so that it
// divides the time span, and the control points minimise
//   sum_m |p(t_m) - p_m|^2 + w^2 sum_k |p_{k-1} - 2 p_k + p_{k+1}|^2          (linear, sparse
//                                                                              Cholesky),
//   sum_m |Log(R(t_m)^-1 R_m)|^2 + w^2 sum_k |Log(R_{k-1}^-1 R_k) - Log(R_k^-1 R_{k+1})|^2
//                                                                              (Ceres, autodiff),
// with w = SplineFitOptions::smoothing_weight (keeps control points that no pose sees, e.g. in a
// gap, well defined). The rotation control points are initialised by slerp of the input at the
// control-point times (linearly extrapolated on SO(3) beyond the ends). Quaternion signs: inputs
// may flip sign from one pose to the next (q and -q are the same rotation); the resampling makes
// each quaternion continuous with its predecessor before interpolating, and every residual goes
// through Log, which is sign-invariant. Stored control-point quaternions are sign-continuous.
//
// Times are double seconds. For epoch-sized times (1.4e9 s, double resolution ~0.24 us) use the
// integer-nanosecond clock start_ns()/TimeFromNs(), which keeps offsets from the start exact.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/se3.h"
#include "cairn/factors/so3.h"

namespace cairn::sim {

// A timestamped pose world_from_body (input of SE3Spline::Fit).
struct TimedPose {
  double time = 0.0;  // Seconds.
  factors::SE3d world_from_body;
};

// Kinematic state of the body at one time.
struct SplineState {
  factors::SE3d world_from_body;
  // Body-frame angular velocity w, R^T dR/dt = hat(w) [rad/s].
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();
  // Its time derivative (body frame) [rad/s^2].
  Eigen::Vector3d angular_acceleration = Eigen::Vector3d::Zero();
  // World-frame velocity of the body origin [m/s].
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  // World-frame acceleration of the body origin [m/s^2] (no gravity in it).
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
};

struct SplineFitOptions {
  // Requested knot spacing [s]; the fit uses the largest spacing <= this that divides the span.
  double knot_spacing = 0.05;
  // Weight w of the second-difference regulariser of the control points (see the header
  // comment); dimensionless relative to the data residuals (metres, radians). >= 0.
  double smoothing_weight = 1e-2;
  // Refine the rotation control points with Ceres after the slerp initialisation.
  bool refine_rotations = true;
  // Ceres iterations of the rotation refinement.
  int max_iterations = 50;
  // Throws std::invalid_argument naming the first bad field.
  void Check() const;
};

struct SplineFitSummary {
  int num_poses = 0;            // Poses fitted.
  int num_control_points = 0;   // Control points of the result.
  double knot_spacing = 0.0;    // The spacing used [s].
  double position_rmse = 0.0;   // RMS of |p(t_m) - p_m| [m].
  double position_max = 0.0;    // max of |p(t_m) - p_m| [m].
  double rotation_rmse = 0.0;   // RMS of |Log(R(t_m)^-1 R_m)| [rad].
  double rotation_max = 0.0;    // max of |Log(R(t_m)^-1 R_m)| [rad].
  int rotation_iterations = 0;  // Ceres iterations (0 without refinement).
  bool rotation_converged = true;
  std::string ToString() const;  // One line.
};

class SE3Spline {
 public:
  // Control points k = 0..N-1 (N >= 4, same count for both) at uniform spacing knot_spacing > 0;
  // start_time is the start of the defined interval (ControlPointTime(1)). Throws
  // std::invalid_argument naming the bad argument (sizes, non-finite values, spacing).
  SE3Spline(double start_time, double knot_spacing, std::vector<factors::SO3d> rotations,
            std::vector<Eigen::Vector3d> positions);

  // Least-squares fit to `poses` (>= 2, strictly increasing finite times; see the header
  // comment). The spline is defined exactly on [poses.front().time, poses.back().time]. Throws
  // std::invalid_argument naming the bad pose index or option.
  static SE3Spline Fit(const std::vector<TimedPose>& poses,
                       const SplineFitOptions& options = SplineFitOptions(),
                       SplineFitSummary* summary = nullptr);

  double start_time() const { return start_time_; }
  double end_time() const { return start_time_ + num_segments() * knot_spacing_; }
  double duration() const { return num_segments() * knot_spacing_; }
  double knot_spacing() const { return knot_spacing_; }
  int num_control_points() const { return static_cast<int>(rotations_.size()); }
  int num_segments() const { return num_control_points() - 3; }
  double ControlPointTime(int k) const { return start_time_ + (k - 1) * knot_spacing_; }
  const std::vector<factors::SO3d>& rotation_control_points() const { return rotations_; }
  const std::vector<Eigen::Vector3d>& position_control_points() const { return positions_; }

  // Integer-nanosecond clock: start_ns() = round(start_time() * 1e9) and
  // TimeFromNs(ns) = start_time() + (ns - start_ns()) * 1e-9.
  std::int64_t start_ns() const;
  std::int64_t end_ns() const;
  double TimeFromNs(std::int64_t ns) const;

  // The state at t in [start_time(), end_time()] (clamped within a tolerance of 1 ns plus the
  // rounding of |t|, ~0.3 us at epoch-sized times); throws std::out_of_range outside.
  SplineState Evaluate(double t) const;
  // Only the pose (cheaper).
  factors::SE3d Pose(double t) const;

 private:
  // Segment index and u in [0, 1] of time t (throws std::out_of_range).
  void Locate(double t, int* segment, double* u) const;

  double start_time_;
  double knot_spacing_;
  std::vector<factors::SO3d> rotations_;
  std::vector<Eigen::Vector3d> positions_;
};

// A smooth EuRoC-like hand-held/MAV motion through a room: the body origin follows a Lissajous
// path around the room centre (horizontal amplitudes amplitude_fraction * room size, speeds of
// ~0.5-1 m/s), at about head height, while the viewing direction (body +z, the EuRoC cameras'
// optical axes) sweeps round the room so that the cameras look at the walls and the furniture,
// with gentle pitch and roll (rates up to ~0.5 rad/s). Body frame as in EuRoC: +x up (the
// accelerometer reads about +9.81 on x at rest), +z forward, +y to the right.
struct ProceduralTrajectoryOptions {
  double duration = 40.0;     // [s], > 0.
  double start_time = 0.0;    // [s].
  double knot_spacing = 0.1;  // Control-point spacing [s], > 0.
  // Axis-aligned room the path stays inside (world frame, z up) [m]; the default is the room of
  // DefaultWorld (world.h).
  Eigen::Vector3d room_min = Eigen::Vector3d(-4.5, -3.5, 0.0);
  Eigen::Vector3d room_max = Eigen::Vector3d(3.5, 4.5, 4.0);
  // Horizontal path amplitude as a fraction of the room size (the path stays within
  // centre +- amplitude_fraction * size), in (0, 0.5). The default keeps the path within
  // +-1.44 m of the centre of an 8 x 8 m room, inside DefaultWorld's flight volume (clear of the
  // furniture, above its low crates).
  double amplitude_fraction = 0.18;
  // Mean height of the body above room_min.z [m] (clamped into the room).
  double height = 1.4;
  // Phase offset of the path and the heading [rad] (different values give different paths).
  double phase = 0.0;
  // Throws std::invalid_argument naming the first bad field.
  void Check() const;
};

SE3Spline MakeProceduralTrajectory(
    const ProceduralTrajectoryOptions& options = ProceduralTrajectoryOptions());

}  // namespace cairn::sim
