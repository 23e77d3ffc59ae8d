// Monocular two-view initialisation (after ORB-SLAM's Initializer, with OpenGV's five-point
// solver): from matched pixels of two views of one camera, the relative pose and the
// triangulated points, scale normalised to a median depth of 1 in the first view.
//
// Models, both estimated with RANSAC on the same matches:
//  - essential: OpenGV CentralRelativePoseSacProblem (NISTER five-point, D. Nister, "An efficient
//    solution to the five-point relative pose problem", PAMI 2004) on the unit bearings
//    (Camera::Unproject), threshold 1 - cos(atan(sqrt(3.841) sigma / f)); fixed RANSAC seed;
//  - homography: cv::findHomography (RANSAC, sqrt(5.991) sigma pixels) on the undistorted pixels
//    of a virtual pinhole (the camera's fx, fy, cx, cy), decomposed by cv::decomposeHomographyMat
//    (Malis and Vargas 2007) into up to four (R, t, n) candidates.
// Model selection (ORB-SLAM, Mur-Artal et al. T-RO 2015, Sec. IV): scores
//   S_M = sum over matches and both directions of (Gamma - d^2 / sigma^2) where d^2 / sigma^2 <
//   T_M, with T_H = 5.991 (transfer error), T_F = 3.841 (epipolar distance), Gamma = 5.991;
// the homography is chosen when R_H = S_H / (S_H + S_F) > homography_ratio. Every candidate
// pose is scored by triangulating the inliers (triangulation.h) and counting points with positive
// depth in both views and reprojection error below sqrt(5.991) sigma; the best candidate must have
// >= min_triangulated points, a median parallax >= min_parallax_degrees and clearly more good
// points than the second best (0.7 ratio).
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/camera.h"
#include "cairn/factors/se3.h"

namespace cairn::frontend {

struct MapInitializerOptions {
  double sigma = 1.0;                 // pixels, > 0
  int ransac_iterations = 200;        // >= 1
  double homography_ratio = 0.45;     // in (0, 1)
  int min_triangulated = 50;          // >= 5
  double min_parallax_degrees = 1.0;  // > 0
  void Check() const;
};

struct TwoViewResult {
  bool success = false;
  bool homography = false;       // the chosen model
  factors::SE3d cam1_from_cam2;  // scale: median depth 1 in view 1
  // Per match: the point in camera 1 (scaled), or nullopt when not triangulated.
  std::vector<std::optional<Eigen::Vector3d>> points_in_cam1;
  int num_triangulated = 0;
  double score_homography = 0.0;
  double score_fundamental = 0.0;
  double median_parallax_degrees = 0.0;
};

// uv1[i] <-> uv2[i] in pixels of `camera` (same size). Throws std::invalid_argument when the
// sizes differ.
TwoViewResult InitializeTwoView(const factors::Camera& camera,
                                const std::vector<Eigen::Vector2d>& uv1,
                                const std::vector<Eigen::Vector2d>& uv2,
                                const MapInitializerOptions& options = MapInitializerOptions());

}  // namespace cairn::frontend
