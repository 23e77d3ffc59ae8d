// Camera (run-time model dispatch, Create checks, image bounds) and CameraRig.
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cairn/factors/camera.h"
#include "cairn/factors/camera_rig.h"

namespace cairn::factors {
namespace {

using ::testing::HasSubstr;

const std::vector<double> kEurocRadtan = {458.654,     457.296,    367.215,    248.375,
                                          -0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
const std::vector<double> kTumViEquidistant = {
    190.978, 190.973, 254.932, 256.897, 0.0034823894, 0.000715034, -0.0020532361, 0.000202936};

// The message of the std::invalid_argument thrown by f, or "(no exception)".
template <typename F>
std::string InvalidArgumentMessage(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(Camera, ModelNames) {
  for (const CameraModelType type : kCameraModelTypes) {
    EXPECT_EQ(CameraModelTypeFromString(CameraModelTypeToString(type)), type);
  }
  EXPECT_EQ(CameraModelTypeToString(CameraModelType::kPinhole), "pinhole");
  EXPECT_EQ(CameraModelTypeToString(CameraModelType::kRadialTangential), "radtan");
  EXPECT_EQ(CameraModelTypeToString(CameraModelType::kEquidistant), "equidistant");
  EXPECT_EQ(CameraModelTypeToString(CameraModelType::kRadialTangentialK3), "radtan5");
  EXPECT_EQ(CameraModelTypeToString(CameraModelType::kRational), "rational");
  EXPECT_EQ(InvalidArgumentMessage([] { CameraModelTypeFromString("fisheye"); }),
            "unknown camera model 'fisheye'; known models: pinhole, radtan, equidistant, radtan5, "
            "rational");
  EXPECT_EQ(CameraModelNumParams(CameraModelType::kPinhole), 4);
  EXPECT_EQ(CameraModelNumParams(CameraModelType::kRadialTangential), 8);
  EXPECT_EQ(CameraModelNumParams(CameraModelType::kEquidistant), 8);
  EXPECT_EQ(CameraModelNumParams(CameraModelType::kRadialTangentialK3), 9);
  EXPECT_EQ(CameraModelNumParams(CameraModelType::kRational), 12);
  EXPECT_THAT(InvalidArgumentMessage([] { CameraModelNumParams(static_cast<CameraModelType>(7)); }),
              HasSubstr("unknown CameraModelType value 7"));
}

TEST(Camera, VisitCameraModelPassesTheModelStruct) {
  for (const CameraModelType type : kCameraModelTypes) {
    EXPECT_EQ(VisitCameraModel(type, [](auto model) { return decltype(model)::kType; }), type);
  }
}

TEST(Camera, CreateRejectsBadInput) {
  EXPECT_EQ(InvalidArgumentMessage(
                [] { Camera::Create(CameraModelType::kRadialTangential, 0, 480, kEurocRadtan); }),
            "camera width must be positive, got 0");
  EXPECT_EQ(InvalidArgumentMessage(
                [] { Camera::Create(CameraModelType::kRadialTangential, 752, -1, kEurocRadtan); }),
            "camera height must be positive, got -1");
  EXPECT_EQ(InvalidArgumentMessage([] {
              Camera::Create(CameraModelType::kRadialTangential, 752, 480, {1.0, 1.0, 1.0, 1.0});
            }),
            "camera params: the radtan model expects 8 parameters (fx, fy, cx, cy, k1, k2, p1, "
            "p2), got 4");
  // A 4-coefficient calibration is not silently taken for radtan5 or rational.
  EXPECT_EQ(InvalidArgumentMessage([] {
              Camera::Create(CameraModelType::kRadialTangentialK3, 752, 480, kEurocRadtan);
            }),
            "camera params: the radtan5 model expects 9 parameters (fx, fy, cx, cy, k1, k2, p1, "
            "p2, k3), got 8");
  EXPECT_EQ(InvalidArgumentMessage(
                [] { Camera::Create(CameraModelType::kRational, 752, 480, kEurocRadtan); }),
            "camera params: the rational model expects 12 parameters (fx, fy, cx, cy, k1, k2, p1, "
            "p2, k3, k4, k5, k6), got 8");
  std::vector<double> bad_k6(12, 0.0);
  bad_k6[0] = bad_k6[1] = 500.0;
  bad_k6[11] = HUGE_VAL;
  EXPECT_EQ(
      InvalidArgumentMessage([&] { Camera::Create(CameraModelType::kRational, 752, 480, bad_k6); }),
      "camera params (rational): k6 must be finite, got inf");
  EXPECT_EQ(InvalidArgumentMessage([] {
              Camera::Create(CameraModelType::kPinhole, 752, 480, {-3.0, 457.0, 367.0, 248.0});
            }),
            "camera params (pinhole): fx must be positive and finite, got -3");
  std::vector<double> bad = kTumViEquidistant;
  bad[6] = std::nan("");
  EXPECT_EQ(
      InvalidArgumentMessage([&] { Camera::Create(CameraModelType::kEquidistant, 512, 512, bad); }),
      "camera params (equidistant): k3 must be finite, got nan");
  Camera camera = Camera::Create(CameraModelType::kEquidistant, 512, 512, kTumViEquidistant);
  EXPECT_THAT(InvalidArgumentMessage([&] { camera.SetParams({1.0}); }),
              HasSubstr("expects 8 parameters"));
  EXPECT_EQ(camera.params(), kTumViEquidistant);  // unchanged after the failed SetParams
}

TEST(Camera, ProjectDispatchesToTheModel) {
  const Camera camera = Camera::Create(CameraModelType::kRadialTangential, 752, 480, kEurocRadtan);
  EXPECT_EQ(camera.width(), 752);
  EXPECT_EQ(camera.height(), 480);
  EXPECT_EQ(camera.num_params(), 8);
  const Eigen::Vector3d point(0.3, -0.2, 1.7);
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> J_point;
  Eigen::MatrixXd J_params;
  ASSERT_TRUE(camera.Project(point, &uv, &J_point, &J_params));
  Eigen::Vector2d uv_model;
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J_point_model;
  Eigen::Matrix<double, 2, 8, Eigen::RowMajor> J_params_model;
  ASSERT_TRUE(RadialTangentialModel::ProjectWithJacobian(kEurocRadtan.data(), point.data(),
                                                         uv_model.data(), J_point_model.data(),
                                                         J_params_model.data()));
  EXPECT_TRUE(uv == uv_model);
  EXPECT_TRUE((J_point == Eigen::Matrix<double, 2, 3>(J_point_model)));
  ASSERT_EQ(J_params.rows(), 2);
  ASSERT_EQ(J_params.cols(), 8);
  EXPECT_TRUE(J_params == Eigen::MatrixXd(J_params_model));
  // Without Jacobians: same uv.
  Eigen::Vector2d uv_only;
  ASSERT_TRUE(camera.Project(point, &uv_only));
  EXPECT_TRUE(uv_only == uv);
  // Round trip through the Camera.
  Eigen::Vector3d bearing;
  ASSERT_TRUE(camera.Unproject(uv, &bearing));
  EXPECT_LE((bearing - point.normalized()).norm(), 1e-10);
  // Outside the domain.
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.3, -0.2, -1.0), &uv));
}

TEST(Camera, IsInImage) {
  const Camera camera =
      Camera::Create(CameraModelType::kPinhole, 640, 480, {500.0, 500.0, 319.5, 239.5});
  EXPECT_TRUE(camera.IsInImage({0.0, 0.0}));
  EXPECT_TRUE(camera.IsInImage({-0.5, -0.5}));
  EXPECT_FALSE(camera.IsInImage({-0.51, 10.0}));
  EXPECT_TRUE(camera.IsInImage({639.49, 479.49}));
  EXPECT_FALSE(camera.IsInImage({639.5, 10.0}));
  EXPECT_FALSE(camera.IsInImage({10.0, 479.5}));
  EXPECT_FALSE(camera.IsInImage({std::nan(""), 10.0}));
  EXPECT_TRUE(camera.IsInImage({9.5, 9.5}, 10.0));
  EXPECT_FALSE(camera.IsInImage({9.4, 100.0}, 10.0));
  EXPECT_FALSE(camera.IsInImage({629.5, 100.0}, 10.0));
  // A point projecting outside the image is still a valid projection.
  Eigen::Vector2d uv;
  ASSERT_TRUE(camera.Project(Eigen::Vector3d(2.0, 0.0, 1.0), &uv));
  EXPECT_FALSE(camera.IsInImage(uv));
}

// ---- CameraRig
// -----------------------------------------------------------------------------------

// EuRoC cam0 / cam1 extrinsics (T_BS of the sensor.yaml files), body = IMU.
SE3d EurocBodyFromCam0() {
  Eigen::Matrix4d m;
  m << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008,
      0.0149672133247, 0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797,
      0.999660727178, 0.00981073058949, 0.0, 0.0, 0.0, 1.0;
  return SE3d::FromMatrix(m);
}
SE3d EurocBodyFromCam1() {
  Eigen::Matrix4d m;
  m << 0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556, 0.999598781151,
      0.0130119051815, 0.0251588363115, 0.0453689425024, -0.0253898008918, 0.0179005838253,
      0.999517347078, 0.00786212447038, 0.0, 0.0, 0.0, 1.0;
  return SE3d::FromMatrix(m);
}

TEST(CameraRig, EurocStereo) {
  const Camera camera = Camera::Create(CameraModelType::kRadialTangential, 752, 480, kEurocRadtan);
  CameraRig rig;
  EXPECT_EQ(rig.AddCamera("cam0", camera, EurocBodyFromCam0()), 0);
  EXPECT_EQ(rig.AddCamera("cam1", camera, EurocBodyFromCam1()), 1);
  EXPECT_EQ(rig.num_cameras(), 2);
  EXPECT_EQ(rig.name(1), "cam1");
  EXPECT_EQ(rig.FindCamera("cam1"), 1);
  EXPECT_EQ(rig.FindCamera("cam2"), -1);
  EXPECT_EQ(rig.CameraIndex("cam0"), 0);
  EXPECT_EQ(rig.camera(0).model_type(), CameraModelType::kRadialTangential);
  // The EuRoC stereo baseline is about 11 cm: |t0 - t1| by hand = 0.110078.
  const Eigen::Vector3d t0(-0.0216401454975, -0.064676986768, 0.00981073058949);
  const Eigen::Vector3d t1(-0.0198435579556, 0.0453689425024, 0.00786212447038);
  EXPECT_NEAR(rig.StereoBaseline(0, 1), (t0 - t1).norm(), 1e-12);
  EXPECT_NEAR(rig.StereoBaseline(0, 1), 0.110078, 1e-5);
  EXPECT_NEAR(rig.StereoBaseline(1, 0), rig.StereoBaseline(0, 1), 1e-15);
  // cam0_from_cam1 maps cam1's centre to its position in cam0, whose norm is the baseline and which
  // lies almost along +x (cam1 is to the right).
  const SE3d cam0_from_cam1 = rig.CamFromCam(0, 1);
  EXPECT_NEAR(cam0_from_cam1.translation().norm(), rig.StereoBaseline(0, 1), 1e-12);
  EXPECT_GT(cam0_from_cam1.translation().x(), 0.109);
  const Eigen::Vector3d point_in_cam1(0.2, -0.1, 3.0);
  const Eigen::Vector3d via_body =
      rig.body_from_cam(0).Inverse() * (rig.body_from_cam(1) * point_in_cam1);
  EXPECT_LE((cam0_from_cam1 * point_in_cam1 - via_body).norm(), 1e-12);
}

TEST(CameraRig, RejectsBadInput) {
  const Camera camera = Camera::Create(CameraModelType::kEquidistant, 512, 512, kTumViEquidistant);
  CameraRig rig;
  rig.AddCamera("cam0", camera, SE3d());
  EXPECT_EQ(InvalidArgumentMessage([&] { rig.AddCamera("cam0", camera, SE3d()); }),
            "camera rig: camera name 'cam0' is already used");
  EXPECT_EQ(InvalidArgumentMessage([&] { rig.AddCamera("", camera, SE3d()); }),
            "camera rig: camera name must not be empty");
  const SE3d nan_translation(SO3d(), Eigen::Vector3d(0.0, std::nan(""), 0.0));
  EXPECT_EQ(InvalidArgumentMessage([&] { rig.AddCamera("cam1", camera, nan_translation); }),
            "camera rig: body_from_cam of camera 'cam1' has a non-finite translation");
  const SE3d zero_rotation(Eigen::Quaterniond(0.0, 0.0, 0.0, 0.0), Eigen::Vector3d::Zero());
  EXPECT_THAT(InvalidArgumentMessage([&] { rig.AddCamera("cam1", camera, zero_rotation); }),
              HasSubstr("invalid rotation"));
  EXPECT_THAT(InvalidArgumentMessage([&] { rig.SetBodyFromCam(0, nan_translation); }),
              HasSubstr("camera 'cam0' has a non-finite translation"));
  EXPECT_EQ(rig.num_cameras(), 1);  // nothing was added by the failed calls
  EXPECT_EQ(InvalidArgumentMessage([&] { rig.CameraIndex("left"); }),
            "camera rig: no camera named 'left'; cameras: cam0");
  EXPECT_THROW(rig.camera(1), std::out_of_range);
  EXPECT_THROW(rig.body_from_cam(-1), std::out_of_range);
  EXPECT_THAT(InvalidArgumentMessage([&] { rig.StereoBaseline(0, 0); }),
              HasSubstr("two different cameras"));
  // SetBodyFromCam replaces the extrinsics.
  const SE3d moved(SO3d(), Eigen::Vector3d(0.1, 0.0, 0.0));
  rig.AddCamera("cam1", camera, SE3d());
  rig.SetBodyFromCam(1, moved);
  EXPECT_NEAR(rig.StereoBaseline(0, 1), 0.1, 1e-15);
}

}  // namespace
}  // namespace cairn::factors
