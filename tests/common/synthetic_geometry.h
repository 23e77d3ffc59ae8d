// Synthetic correspondences with known answers for the geometric solvers of
// frontend/geometric_solvers.h (tests and benchmarks). Seeded and deterministic.
//
// Absolute pose: a rig of num_cameras cameras (1 = a central camera at the body origin; more =
// cameras on a horizontal ring of radius rig_radius around the body, camera c turned by
// 2 pi c / num_cameras about the body's y axis, looking outwards), a random world_from_body, and
// points_in_world seen by camera i % num_cameras in a cone of half-angle half_fov at depths in
// [min_depth, max_depth]. Bearings get angular noise pixel_sigma / focal (radians, per tangent
// axis); outliers get a random direction in the cone at least min_outlier_angle from the truth.
//
// Keyframe pair: keyframe 1's camera at the origin of the metric world, keyframe 2 at
// cam1_from_cam2 (rotation, translation and, for monocular maps, the scale s of keyframe 2's map
// relative to keyframe 1's: point_in_cam1 = cam1_from_cam2 * point_in_cam2). Points in view of
// both pinhole cameras (640 x 480, f = 500); per-match octave 0..3 with sigma = 1.2^octave;
// pixel noise pixel_sigma * sigma; point noise along the ray, N(0, (point_sigma_ratio * |p|)^2)
// (triangulation's error is mostly in depth), each keyframe's own. Outliers: keyframe 2's landmark
// (and its keypoint) replaced by another point in its view whose image in keyframe 1 is at least 30
// px from uv1.
//
// collinear = true puts every point on one line (in front of camera 0 / keyframe 1).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/camera.h"
#include "cairn/factors/se3.h"
#include "cairn/factors/sim3.h"
#include "cairn/frontend/geometric_solvers.h"

namespace cairn::test {

struct SyntheticAbsoluteOptions {
  int num_points = 100;
  int num_cameras = 1;
  double rig_radius = 0.2;          // metres
  double min_depth = 2.0;           // metres
  double max_depth = 10.0;          // metres
  double half_fov = 0.5;            // radians
  double focal = 500.0;             // pixels, for the noise
  double pixel_sigma = 0.0;         // pixels
  double outlier_ratio = 0.0;       // exact fraction (rounded) of outlier bearings
  double min_outlier_angle = 0.05;  // radians
  bool collinear = false;
};

struct SyntheticAbsoluteProblem {
  factors::SE3d world_from_body;
  std::vector<factors::SE3d> body_from_cam;
  std::vector<Eigen::Vector3d> bearings_in_cam;  // unit
  std::vector<int> camera_indices;
  std::vector<Eigen::Vector3d> points_in_world;
  std::vector<bool> is_outlier;
};

SyntheticAbsoluteProblem MakeSyntheticAbsoluteProblem(const SyntheticAbsoluteOptions& options,
                                                      uint32_t seed);

struct SyntheticKeyframePairOptions {
  int num_matches = 100;
  double scale = 1.0;              // s of cam1_from_cam2
  double pixel_sigma = 0.0;        // pixels at octave 0
  double point_sigma_ratio = 0.0;  // point noise / depth
  double outlier_ratio = 0.0;      // exact fraction (rounded)
  bool collinear = false;
};

struct SyntheticKeyframePair {
  factors::Sim3d cam1_from_cam2;
  std::vector<frontend::KeyframeMatch> matches;
  std::vector<bool> is_outlier;
};

// The pinhole camera of both keyframes: 640 x 480, fx = fy = 500, (cx, cy) = (320, 240).
factors::Camera SyntheticPinhole();

SyntheticKeyframePair MakeSyntheticKeyframePair(const SyntheticKeyframePairOptions& options,
                                                uint32_t seed);

// The rotation angle (radians) of a^-1 b.
double RotationError(const factors::SO3d& a, const factors::SO3d& b);

}  // namespace cairn::test
