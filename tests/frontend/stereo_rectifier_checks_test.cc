// StereoRectifier's checks: the error for cameras of different sizes names both cameras and their
// sizes (issue 14 item 9: it named nothing).
#include "cairn/frontend/stereo.h"

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace cairn::frontend {
namespace {

factors::Camera Pinhole(int width, int height) {
  return factors::Camera::Create(factors::CameraModelType::kPinhole, width, height,
                                 {400.0, 400.0, width / 2.0, height / 2.0});
}

TEST(StereoRectifierTest, CamerasOfDifferentSizesAreNamed) {
  factors::CameraRig rig;
  rig.AddCamera("left", Pinhole(752, 480), factors::SE3d());
  rig.AddCamera("right", Pinhole(640, 480),
                factors::SE3d(factors::SO3d(), Eigen::Vector3d(0.11, 0.0, 0.0)));
  try {
    StereoRectifier rectifier(rig);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "StereoRectifier: the stereo images differ in size: camera 'left' is 752x480, "
                 "camera 'right' is 640x480 (check the resolution in their calibration files)");
  }
  factors::CameraRig same;
  same.AddCamera("left", Pinhole(640, 480), factors::SE3d());
  same.AddCamera("right", Pinhole(640, 480),
                 factors::SE3d(factors::SO3d(), Eigen::Vector3d(0.11, 0.0, 0.0)));
  const StereoRectifier rectifier(same);
  EXPECT_NEAR(rectifier.baseline(), 0.11, 1e-12);
}

}  // namespace
}  // namespace cairn::frontend
