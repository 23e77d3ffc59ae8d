#include "cairn/factors/camera_rig.h"

#include <cmath>
#include <stdexcept>

namespace cairn::factors {
namespace {

// Throws unless T is a finite rigid transform (unit quaternion, finite translation).
void CheckTransform(const std::string& name, const SE3d& body_from_cam) {
  const Eigen::Quaterniond& q = body_from_cam.rotation().quaternion();
  const Eigen::Vector3d& t = body_from_cam.translation();
  if (!q.coeffs().allFinite() || std::abs(q.norm() - 1.0) > 1e-9) {
    throw std::invalid_argument("camera rig: body_from_cam of camera '" + name +
                                "' has an invalid rotation (quaternion not finite or not unit)");
  }
  if (!t.allFinite()) {
    throw std::invalid_argument("camera rig: body_from_cam of camera '" + name +
                                "' has a non-finite translation");
  }
}

}  // namespace

int CameraRig::AddCamera(const std::string& name, const Camera& camera, const SE3d& body_from_cam) {
  if (name.empty()) throw std::invalid_argument("camera rig: camera name must not be empty");
  if (FindCamera(name) >= 0) {
    throw std::invalid_argument("camera rig: camera name '" + name + "' is already used");
  }
  CheckTransform(name, body_from_cam);
  cameras_.push_back(Entry{name, camera, body_from_cam});
  return num_cameras() - 1;
}

const CameraRig::Entry& CameraRig::entry(int index) const {
  if (index < 0 || index >= num_cameras()) {
    throw std::out_of_range("camera rig: camera index " + std::to_string(index) +
                            " out of range [0, " + std::to_string(num_cameras()) + ")");
  }
  return cameras_[index];
}

const Camera& CameraRig::camera(int index) const { return entry(index).camera; }
const SE3d& CameraRig::body_from_cam(int index) const { return entry(index).body_from_cam; }
const std::string& CameraRig::name(int index) const { return entry(index).name; }

int CameraRig::FindCamera(const std::string& name) const {
  for (int i = 0; i < num_cameras(); ++i) {
    if (cameras_[i].name == name) return i;
  }
  return -1;
}

int CameraRig::CameraIndex(const std::string& name) const {
  const int index = FindCamera(name);
  if (index >= 0) return index;
  std::string known;
  for (const Entry& e : cameras_) known += (known.empty() ? "" : ", ") + e.name;
  throw std::invalid_argument("camera rig: no camera named '" + name +
                              "'; cameras: " + (known.empty() ? std::string("(none)") : known));
}

void CameraRig::SetBodyFromCam(int index, const SE3d& body_from_cam) {
  CheckTransform(entry(index).name, body_from_cam);
  cameras_[index].body_from_cam = body_from_cam;
}

SE3d CameraRig::CamFromCam(int a, int b) const {
  return body_from_cam(a).Inverse() * body_from_cam(b);
}

double CameraRig::StereoBaseline(int a, int b) const {
  if (a == b) {
    throw std::invalid_argument("camera rig: stereo baseline needs two different cameras, got " +
                                std::to_string(a) + " twice");
  }
  return (body_from_cam(a).translation() - body_from_cam(b).translation()).norm();
}

}  // namespace cairn::factors
