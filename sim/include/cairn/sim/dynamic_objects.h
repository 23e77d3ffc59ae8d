// Moving objects placed relative to a camera's trajectory, for dynamic-scene tests
// (docs/dynamic.md, `cairn sim --walkers N`, scenarios walking_static and escort).
//
// Walkers. Walker k walks to and fro at `speed` along a straight line fixed in the world that
// crosses camera 0's view: the line lies d_k (uniform in [min_distance, max_distance]) ahead of
// the camera's centre c along its optical axis a, along the levelled camera right r, between
// +-A_k, A_k = sweep * d_k * (W/2) / fx (the half-width of the view at d_k), with the camera's
// pose at the walker's anchor time t_a:
//   position_k(t) = c(t_a) + d_k a(t_a) + A_k tri((speed t + phase_k) / A_k) r(t_a),
// tri a triangle wave of period 4 in [-1, 1], yawed to face the camera. The anchor moves on every
// reanchor_period seconds (walker k's anchor times are offset by k / count periods, so one walker
// at a time jumps): the walkers keep crossing the view while the camera travels, yet between
// jumps they move in the world independently of the camera (a walker glued to the camera would be
// the degenerate escort case). A jump lasts one sample_period. Box sizes: width and
// depth uniform in [min_size, max_size] x [0.3, 0.45] m, height 1.6 * width (a standing person's
// proportions). So 4-8 walkers cover about 10-40 % of the image (measured from the masks). The
// path is sampled every sample_period seconds into a waypoints path (world.h; SEQUENCE time,
// seconds since the trajectory's start, as the renderer uses).
//
// Escort. A box rigidly attached to camera 0 at cam_from_box (the degenerate case: an object
// moving with the camera, whose image does not move).
#pragma once

#include <cstdint>

#include "cairn/factors/camera.h"
#include "cairn/factors/se3.h"
#include "cairn/sim/se3_spline.h"
#include "cairn/sim/world.h"

namespace cairn::sim {

struct WalkersOptions {
  int count = 6;                 // >= 1
  double min_distance = 2.0;     // [m], > 0
  double max_distance = 4.0;     // [m], >= min_distance
  double speed = 1.2;            // across the view, relative to the camera [m/s], > 0
  double sweep = 0.8;            // fraction of the view's half-width walked either side, in (0, 2]
  double min_size = 0.6;         // box width [m], > 0
  double max_size = 1.0;         // [m], >= min_size
  double sample_period = 0.05;   // waypoint spacing [s], > 0
  double reanchor_period = 5.0;  // [s], > sample_period
  std::uint64_t seed = 0;
  // Throws std::invalid_argument naming the bad field ("WalkersOptions.count ...").
  void Check() const;
};

// Adds options.count walkers (see the header comment) in front of the camera whose pose is
// trajectory.Pose(t) * body_from_cam, seen through `camera` (its width and fx set the sweep).
void AddWalkers(const SE3Spline& trajectory, const factors::SE3d& body_from_cam,
                const factors::Camera& camera, const WalkersOptions& options, World* world);

// Adds a textured box of `size` [m] fixed at cam_from_box in camera 0's frame (z forward).
void AddEscort(const SE3Spline& trajectory, const factors::SE3d& body_from_cam,
               const factors::SE3d& cam_from_box, const Eigen::Vector3d& size, std::uint64_t seed,
               World* world, double sample_period = 0.05);

// A trajectory standing still at `world_from_body` for `duration` seconds (> 0) from t = 0.
SE3Spline StaticTrajectory(const factors::SE3d& world_from_body, double duration);

}  // namespace cairn::sim
