#include "cairn/factors/visual_measurement.h"

#include <limits>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cairn/factors/camera.h"
#include "cairn/factors/camera_rig.h"

namespace cairn::factors {
namespace {

using ::testing::HasSubstr;

CameraRig StereoRigWithFisheye() {
  CameraRig rig;
  const Camera pinhole = Camera::Create(CameraModelType::kPinhole, 640, 480, {450, 450, 320, 240});
  const Camera fisheye = Camera::Create(CameraModelType::kEquidistant, 640, 480,
                                        {300, 300, 320, 240, 0.0, 0.0, 0.0, 0.0});
  rig.AddCamera("left", pinhole, SE3d());
  rig.AddCamera("right", pinhole, SE3d(SO3d(), Eigen::Vector3d(0.1, 0, 0)));
  rig.AddCamera("side", fisheye, SE3d(SO3d(), Eigen::Vector3d(0, 0.1, 0)));
  return rig;
}

std::string ErrorOf(const VisualMeasurement& m, const CameraRig* rig = nullptr) {
  try {
    if (rig != nullptr) {
      m.CheckCameras(*rig, "obs 7");
    } else {
      m.CheckValues("obs 7");
    }
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(VisualMeasurement, DefaultIsAValidMonocularMeasurement) {
  const VisualMeasurement m;
  EXPECT_FALSE(m.IsStereo());
  EXPECT_FALSE(m.HasDepth());
  EXPECT_EQ(m.right_camera_index, -1);
  EXPECT_EQ(ErrorOf(m), "");
}

TEST(VisualMeasurement, StereoNeedsASecondCameraIndex) {
  VisualMeasurement m;
  m.uv_right = Eigen::Vector2d(300, 200);  // no right camera index set
  EXPECT_THAT(ErrorOf(m), HasSubstr("obs 7: stereo right_camera_index must be >= 0"));
  m.SetStereo(Eigen::Vector2d(300, 200), 0);  // the left camera itself
  EXPECT_THAT(ErrorOf(m), HasSubstr("differ from camera_index"));
  m.SetStereo(Eigen::Vector2d(300, 200), 1);
  EXPECT_TRUE(m.IsStereo());
  EXPECT_EQ(ErrorOf(m), "");
}

TEST(VisualMeasurement, RejectsValuesNoCameraProduces) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  VisualMeasurement m;
  m.camera_index = -1;
  EXPECT_THAT(ErrorOf(m), HasSubstr("camera_index < 0"));
  m = VisualMeasurement();
  m.uv.x() = nan;
  EXPECT_THAT(ErrorOf(m), HasSubstr("uv is not finite"));
  m = VisualMeasurement();
  m.sigma = 0.0;
  EXPECT_THAT(ErrorOf(m), HasSubstr("sigma must be finite and > 0"));
  m = VisualMeasurement();
  m.depth = -0.5;
  EXPECT_THAT(ErrorOf(m), HasSubstr("depth must be finite and > 0"));
  m.depth = 2.0;
  m.depth_sigma = nan;
  EXPECT_THAT(ErrorOf(m), HasSubstr("depth_sigma must be finite and > 0"));
  m.depth_sigma = 0.02;
  EXPECT_EQ(ErrorOf(m), "");
}

TEST(VisualMeasurement, CameraIndicesMustNameRigCameras) {
  const CameraRig rig = StereoRigWithFisheye();
  VisualMeasurement m;
  m.camera_index = 3;
  EXPECT_THAT(ErrorOf(m, &rig), HasSubstr("camera_index not in the rig (3 cameras)"));
  m.camera_index = 0;
  m.SetStereo(Eigen::Vector2d(1, 2), 5);
  EXPECT_THAT(ErrorOf(m, &rig), HasSubstr("not a second camera of the rig"));
  m.SetStereo(Eigen::Vector2d(1, 2), 2);  // pinhole left, equidistant "right"
  EXPECT_THAT(ErrorOf(m, &rig), HasSubstr("share a camera model"));
  m.SetStereo(Eigen::Vector2d(1, 2), 1);
  EXPECT_EQ(ErrorOf(m, &rig), "");
}

}  // namespace
}  // namespace cairn::factors
