// A synthetic stereo keyframe stream: a rectified stereo rig (752 x 480 pinhole, f = 460 px,
// baseline 0.11 m: EuRoC-like) moving along a smooth 3D path through a world of points, with the
// observations a feature tracker would deliver and the ground truth.
//
// Frames: the body frame is the LEFT camera frame (x right, y down, z forward); the right camera
// is at body_from_right = (I, [baseline, 0, 0]). The path: position
//   p(s) = [s, 3 sin(s / 15), 0.6 sin(s / 7)]  (world frame, z up; s the arc parameter, metres),
// looking along the tangent (camera z), camera x level with the world horizon, plus a small
// periodic roll / pitch wobble. Keyframes every keyframe_spacing metres, kKeyframePeriod seconds
// apart (keyframe k at t = k kKeyframePeriod, s = keyframe_spacing t / kKeyframePeriod).
//
// Points: at each keyframe the points already tracked that are still visible (in both images...
// or at least the left one, depth in [min_depth, max_depth]) are observed again, up to
// target_observations; new points are then spawned at random pixels and depths (uniform in inverse
// depth) until the keyframe has target_observations observations. Tracks therefore run for as
// long as points stay in view (typically 10-60 keyframes). Every observation has independent
// Gaussian pixel noise (pixel_sigma) in both images; it is stereo when the point projects into the
// right image too.
//
// New landmarks come with an initial estimate as a tracker would have it: triangulated from the
// NOISY stereo pair in the observing keyframe's body frame (point_in_body_initial); the consumer
// maps it to the world with its own pose estimate. A fraction of observations can be replaced by
// outliers (a random pixel in both images; is_outlier set), never the first one of a landmark.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/camera_rig.h"
#include "cairn/factors/se3.h"

namespace cairn::test {

struct StereoStreamOptions {
  int num_keyframes = 300;
  int width = 752;
  int height = 480;
  double focal = 460.0;           // px (fx = fy)
  double baseline = 0.11;         // m
  double pixel_sigma = 0.7;       // px, both axes, both images
  int target_observations = 150;  // observations per keyframe
  double keyframe_spacing = 0.3;  // m of path between keyframes
  double min_depth = 1.5;         // m, spawn and visibility range
  double max_depth = 20.0;
  double outlier_fraction = 0.0;  // of the re-observations
  double border = 10.0;           // px kept free at the image edges
  std::uint32_t seed = 1;
};

struct StreamObservation {
  std::int64_t landmark_id = -1;
  int camera_index = 0;  // left
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  std::optional<Eigen::Vector2d> uv_right;  // camera 1
  bool is_outlier = false;
};

struct StreamLandmark {
  std::int64_t id = -1;
  Eigen::Vector3d point_in_body_initial = Eigen::Vector3d::Zero();  // noisy stereo triangulation
};

struct StreamKeyframe {
  std::int64_t id = 0;
  double timestamp = 0.0;
  factors::SE3d world_from_body_true;
  std::vector<StreamObservation> observations;
  std::vector<StreamLandmark> new_landmarks;  // first observed here
};

struct SyntheticStereoStream {
  static constexpr double kKeyframePeriod = 0.1;  // s between keyframes

  // Throws std::invalid_argument naming a bad option.
  static SyntheticStereoStream Generate(const StereoStreamOptions& options);

  // The true world_from_body at any time t (s) of the path (keyframe k: t = k kKeyframePeriod).
  factors::SE3d TruePose(double t) const;

  StereoStreamOptions options;
  factors::CameraRig rig;  // camera 0 "left", camera 1 "right", pinhole
  std::vector<StreamKeyframe> keyframes;
  std::vector<Eigen::Vector3d> points_in_world;  // ground truth, indexed by landmark id
};

}  // namespace cairn::test
