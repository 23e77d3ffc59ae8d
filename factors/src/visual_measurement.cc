#include "cairn/factors/visual_measurement.h"

#include <cmath>
#include <stdexcept>

#include "cairn/factors/camera.h"
#include "cairn/factors/camera_rig.h"

namespace cairn::factors {
namespace {

bool Positive(double x) { return x > 0.0 && std::isfinite(x); }

void Fail(const std::string& what, const std::string& problem) {
  throw std::invalid_argument(what + ": " + problem);
}

}  // namespace

void VisualMeasurement::CheckValues(const std::string& what) const {
  if (camera_index < 0) Fail(what, "camera_index < 0");
  if (!uv.allFinite()) Fail(what, "uv is not finite");
  if (!Positive(sigma)) Fail(what, "sigma must be finite and > 0");
  if (uv_right.has_value()) {
    if (!uv_right->allFinite()) Fail(what, "uv_right is not finite");
    if (right_camera_index < 0 || right_camera_index == camera_index) {
      Fail(what, "stereo right_camera_index must be >= 0 and differ from camera_index");
    }
  }
  if (depth.has_value()) {
    if (!Positive(*depth)) Fail(what, "depth must be finite and > 0");
    if (!Positive(depth_sigma)) Fail(what, "depth_sigma must be finite and > 0");
  }
}

void VisualMeasurement::CheckCameras(const CameraRig& rig, const std::string& what) const {
  CheckValues(what);
  if (camera_index >= rig.num_cameras()) {
    Fail(what, "camera_index not in the rig (" + std::to_string(rig.num_cameras()) + " cameras)");
  }
  if (uv_right.has_value()) {
    if (right_camera_index >= rig.num_cameras()) {
      Fail(what, "right_camera_index not a second camera of the rig");
    }
    if (rig.camera(right_camera_index).model_type() != rig.camera(camera_index).model_type()) {
      Fail(what, "stereo cameras must share a camera model");
    }
  }
}

}  // namespace cairn::factors
