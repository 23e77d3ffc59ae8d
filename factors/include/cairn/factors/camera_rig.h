// CameraRig: the cameras of a sensor head, each with a unique name and its extrinsics
// body_from_cam (SE(3), maps camera-frame points to the body frame; the body frame is the IMU frame
// when there is an IMU, DESIGN.md). Cameras are addressed by index, in insertion order.
//
// Stereo: for cameras a and b, cam_a_from_cam_b = body_from_cam(a)^-1 * body_from_cam(b), and the
// baseline is |translation(cam_a_from_cam_b)|, the distance between the two optical centres in
// metres.
#pragma once

#include <string>
#include <vector>

#include "cairn/factors/camera.h"
#include "cairn/factors/se3.h"

namespace cairn::factors {

class CameraRig {
 public:
  // Appends a camera and returns its index. Throws std::invalid_argument when the name is empty or
  // already used, or body_from_cam is not a finite rigid transform.
  int AddCamera(const std::string& name, const Camera& camera, const SE3d& body_from_cam);

  int num_cameras() const { return static_cast<int>(cameras_.size()); }
  // Accessors by index; throw std::out_of_range for an index outside [0, num_cameras()).
  const Camera& camera(int index) const;
  const SE3d& body_from_cam(int index) const;
  const std::string& name(int index) const;
  // Index of the camera called `name`, or -1.
  int FindCamera(const std::string& name) const;
  // Index of the camera called `name`; throws std::invalid_argument listing the known names.
  int CameraIndex(const std::string& name) const;

  // Replaces the extrinsics of camera `index` (same checks as AddCamera).
  void SetBodyFromCam(int index, const SE3d& body_from_cam);

  // cam_a_from_cam_b = body_from_cam(a)^-1 * body_from_cam(b).
  SE3d CamFromCam(int a, int b) const;
  // Distance between the optical centres of cameras a and b (metres); throws std::invalid_argument
  // when a == b.
  double StereoBaseline(int a, int b) const;

 private:
  struct Entry {
    std::string name;
    Camera camera;
    SE3d body_from_cam;
  };
  const Entry& entry(int index) const;

  std::vector<Entry> cameras_;
};

}  // namespace cairn::factors
