// VisualMeasurement: what one camera measures of one 3D point at one instant, the single type
// behind the back-end's Map observations (backend::Observation) and the front-end's 2D-3D
// correspondences (frontend::PoseObservation).
//
// Pixels have their origin at the centre of the top-left pixel (camera.h). A measurement is
//  - monocular: uv in camera camera_index, 2 rows;
//  - stereo: uv plus uv_right, the same point in camera right_camera_index at the same time
//    (another camera of the rig with the same model), 4 rows;
//  - RGB-D: uv plus depth, the point's z in camera camera_index's frame (m), 3 rows.
// sigma is the pixel noise (both axes, both images, pixels); depth_sigma the depth noise (m).
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>

namespace cairn::factors {

class CameraRig;

struct VisualMeasurement {
  int camera_index = 0;                          // rig camera of uv
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  // pixels
  std::optional<Eigen::Vector2d> uv_right;       // stereo only: pixels in right_camera_index
  int right_camera_index = -1;                   // set together with uv_right (SetStereo)
  std::optional<double> depth;                   // RGB-D only: m along camera z, > 0
  double depth_sigma = 0.01;                     // m, > 0
  double sigma = 1.0;                            // pixels, > 0

  bool IsStereo() const { return uv_right.has_value(); }
  bool HasDepth() const { return depth.has_value(); }
  void SetStereo(const Eigen::Vector2d& uv_in_right, int right_camera) {
    uv_right = uv_in_right;
    right_camera_index = right_camera;
  }

  // Throws std::invalid_argument "<what>: <problem>" for a value no camera could produce: a
  // negative camera index, non-finite pixels, sigma <= 0, a stereo pixel without a second camera
  // index (or with camera_index itself), depth or depth_sigma <= 0.
  void CheckValues(const std::string& what) const;
  // CheckValues, and the camera indices name cameras of `rig` (stereo: two with one model).
  void CheckCameras(const CameraRig& rig, const std::string& what) const;
};

}  // namespace cairn::factors
