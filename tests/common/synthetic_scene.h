// A COLMAP-like synthetic scene generator and noise injector for bundle-adjustment tests and
// benchmarks (STYLE.md 6; after COLMAP scene/synthetic.h). Seeded and deterministic.
//
// Scene: a point cloud uniform in a box [-extent, extent]^3 around the origin, and cameras on a
// circular arc of radius `path_radius` at height `path_height` around the vertical (world z)
// axis, each looking at the origin. Camera frame: x right, y down, z forward (optical axis).
// Camera model (Snavely-style radial, principal point given explicitly):
//   P = cam_from_world * X,   p = P.xy / P.z,   r = 1 + k1 |p|^2 + k2 |p|^4,
//   uv = focal * r * p + [cx, cy]      (pixels, origin at the centre of the top-left pixel).
// Visibility: P.z >= min_depth and uv inside [0, width) x [0, height); points seen by fewer than
// `min_track_length` cameras are dropped (and the remaining ones renumbered), so that every
// point is triangulable.
//
// Noise injector: pixel noise N(0, pixel_sigma^2) per coordinate, pose perturbation
// cam_from_world <- cam_from_world * Exp([rho; phi]) with rho ~ N(0, translation_sigma^2 I),
// phi ~ N(0, rotation_sigma^2 I), point perturbation N(0, point_sigma^2 I), and a fraction of
// outlier observations replaced by uniform pixels in the image.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/se3.h"

namespace cairn::test {

struct SyntheticCamera {
  factors::SE3d cam_from_world;
  double focal = 500.0;  // pixels
  double cx = 320.0;     // pixels
  double cy = 240.0;     // pixels
  double k1 = 0.0;       // radial distortion, on the normalised plane
  double k2 = 0.0;
  int width = 640;
  int height = 480;

  // Projects point_in_world; false when it is not in front (P.z < min_depth).
  bool Project(const Eigen::Vector3d& point_in_world, double min_depth, Eigen::Vector2d* uv) const;
  bool InImage(const Eigen::Vector2d& uv) const;
};

struct SyntheticObservation {
  int camera = 0;
  int point = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  // pixels
};

struct SyntheticScene {
  std::vector<SyntheticCamera> cameras;
  std::vector<Eigen::Vector3d> points;  // point_in_world (metres)
  std::vector<SyntheticObservation> observations;
};

struct SyntheticSceneOptions {
  int num_cameras = 10;       // cameras along the arc
  int num_points = 300;       // points drawn (before dropping untracked ones)
  double extent = 2.0;        // half-size of the point box (metres)
  double path_radius = 8.0;   // arc radius (metres)
  double path_height = 1.0;   // camera height above the box centre (metres)
  double arc_degrees = 90.0;  // total arc spanned by the cameras
  double focal = 500.0;       // pixels
  double k1 = 0.0;            // radial distortion of every camera
  double k2 = 0.0;
  int width = 640;           // pixels
  int height = 480;          // pixels
  double min_depth = 0.1;    // metres
  int min_track_length = 2;  // points seen by fewer cameras are dropped
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

// Noise-free scene; observations are exact projections.
SyntheticScene GenerateSyntheticScene(const SyntheticSceneOptions& options, uint32_t seed);

struct SyntheticNoiseOptions {
  double pixel_sigma = 0.0;        // pixels, per coordinate
  double rotation_sigma = 0.0;     // radians, per axis of phi
  double translation_sigma = 0.0;  // metres, per axis of rho
  double point_sigma = 0.0;        // metres, per axis
  double outlier_ratio = 0.0;      // fraction of observations replaced by uniform pixels
  void Check() const;
};

// Perturbs `scene` in place. Returns the indices of the observations made outliers (sorted).
std::vector<int> AddSyntheticNoise(const SyntheticNoiseOptions& options, uint32_t seed,
                                   SyntheticScene* scene);

}  // namespace cairn::test
