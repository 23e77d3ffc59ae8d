// Visual-inertial operation of the System (modes mono-inertial, stereo-inertial, rgbd-inertial;
// docs/visual_inertial.md).
//
// Frames and units: the body frame B is the IMU frame (EuRoC/TUM-VI: the rig's body_from_cam are
// T_BS); samples are body-frame angular rate [rad/s] and specific force [m/s^2]. The world frame W
// is the visual one (the first keyframe at TrackerOptions::initial_world_from_body); gravity is
// ESTIMATED in W by the IMU initialisation (W is not rotated to be gravity-aligned), so the
// smoother's IMU factors use g_W = world_from_gravity * (0, 0, -gravity_magnitude).
//
// Stages: every sample goes into an ImuBuffer (frontend/imu_buffer.h) in the caller's thread.
// Each keyframe gets the preintegration from the previous keyframe's time to its own (at the
// current bias estimate), its velocity and bias predicted from the newest keyframe's state; IMU
// factors are off in the smoother until the IMU is initialised:
//  - static: at the first keyframe, if the last static_init.window seconds of IMU are at rest
//    (frontend::InitializeStatic): gravity from the mean accelerometer, gyro bias from the mean
//    gyro, zero velocity;
//  - dynamic: otherwise, once the map spans dynamic_init.min_duration seconds with
//    dynamic_init.min_keyframes keyframes: the inertial-only MAP estimate of gravity direction,
//    velocities, biases (and, in mono, scale; frontend::InitializeInertial) from the keyframe
//    poses; retried at every later keyframe while the motion does not make it observable;
//  - refinements: the same estimate again refine_after seconds after the initialisation.
// Once initialised: the smoother optimises IMU factors between consecutive keyframes; the tracker's
// motion prior is the IMU propagation from the newest keyframe's state; a frame whose vision
// fails is INERTIAL_ONLY for up to tracker.max_inertial_only_seconds. A keyframe interval longer
// than max_preintegration_seconds, or across an IMU gap longer than buffer.max_gap, gets no IMU
// factor (the chain restarts from its visual estimate).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/imu_preintegration.h"
#include "cairn/frontend/imu_buffer.h"
#include "cairn/frontend/inertial_initializer.h"

namespace cairn::system {

inline frontend::StaticInitializerOptions LooseStandstill() {
  frontend::StaticInitializerOptions o;
  o.max_accel_std = 2.0;
  o.max_gyro_std = 0.2;
  return o;
}

struct InertialOptions {
  bool enabled = false;  // the *-inertial modes
  // Noise densities; `cairn run` takes them from the dataset's IMU calibration.
  factors::ImuNoise noise;
  double gravity_magnitude = factors::kDefaultGravityMagnitude;  // [m/s^2]
  frontend::ImuBufferOptions buffer;
  double max_preintegration_seconds = 5.0;  // [s], > 0
  // The tracker makes a keyframe at least this often, whatever the tracking (its
  // forced_keyframe_interval; ORB-SLAM3 uses 0.5 s), so preintegration intervals stay short; the
  // default equals the eager rule's max_keyframe_interval. [s], in (0, max_preintegration_seconds].
  double keyframe_interval = 1.0;
  bool static_initialization = true;  // try the standstill initialiser first
  // The standstill test: the IMU's (accel / gyro std over static_init.window; loose by default,
  // for a multicopter's rotor vibration: EuRoC V1_01 at rest has an accel std of 1.1 m/s^2 and a
  // gyro std of 0.08 rad/s) AND the keyframes' visual motion over the window (at most
  // static_max_translation [m] and static_max_rotation_deg from the first keyframe).
  frontend::StaticInitializerOptions static_init = LooseStandstill();
  double static_max_translation = 0.02;
  double static_max_rotation_deg = 1.0;
  frontend::InertialInitializerOptions dynamic_init;
  // Refinements after the initialisation (ORB-SLAM3 refines at 5 s and 15 s): at the first
  // keyframe this many seconds after it, the inertial-only MAP estimate is run again over every
  // linked keyframe (their poses now smoothed with IMU factors), starting from the current bias;
  // gravity, velocities and biases are replaced when it succeeds. Increasing, > 0.
  std::vector<double> refine_after = {5.0, 15.0};
  // With smoother.leave_policy fix: every window solve refines the gravity direction
  // (SmootherOptions::estimate_gravity, prior smoother.gravity_tilt_prior_sigma).
  bool refine_gravity_in_window = true;
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

// What the IMU stage has done so far.
struct InertialStatus {
  bool initialized = false;
  std::string method;           // "static" or "dynamic" once initialised
  double initialized_at = 0.0;  // timestamp of the keyframe at which it initialised [s]
  int attempts = 0;             // dynamic attempts (refused ones included)
  int refinements = 0;          // refinements applied (refine_after)
  std::string last_refusal;     // why the last dynamic attempt was refused
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();  // in the world frame [m/s^2]
  double scale = 1.0;                                 // applied at initialisation (mono)
  factors::ImuBias bias;                              // of the newest keyframe
  // Samples refused by the buffer (ImuSampleStatus other than accepted), and keyframe intervals
  // without an IMU factor (gap, too long, or not covered by the stream).
  int rejected_samples = 0;
  int unlinked_keyframes = 0;
  std::string last_rejection;  // "<status> at t=<timestamp>"
};

}  // namespace cairn::system
