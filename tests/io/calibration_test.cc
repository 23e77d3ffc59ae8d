#include "cairn/io/calibration.h"

#include <cmath>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/test_data.h"
#include "io/io_test_util.h"

namespace cairn::io {
namespace {

using factors::CameraModelType;
using test::ExpectError;
using test::LineOf;
using test::ReadText;
using test::TempDir;
using test::WriteText;
using ::testing::HasSubstr;

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

TEST(CalibrationTest, ReadsEurocSensorYaml) {
  CAIRN_REQUIRE_DATA(root, "euroc_v1_01_easy_micro");
  const CameraCalibration cam0 = ReadEurocCameraYaml(root + "/mav0/cam0/sensor.yaml", "cam0");
  EXPECT_EQ(cam0.name, "cam0");
  EXPECT_EQ(cam0.camera.model_type(), CameraModelType::kRadialTangential);
  EXPECT_EQ(cam0.camera.width(), 752);
  EXPECT_EQ(cam0.camera.height(), 480);
  EXPECT_EQ(cam0.camera.params(),
            (std::vector<double>{458.654, 457.296, 367.215, 248.375, -0.28340811, 0.07395907,
                                 0.00019359, 1.76187114e-05}));
  EXPECT_EQ(cam0.rate_hz, 20.0);
  Eigen::Matrix4d T_BS;
  T_BS << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008,
      0.0149672133247, 0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797,
      0.999660727178, 0.00981073058949, 0.0, 0.0, 0.0, 1.0;
  EXPECT_LT((cam0.body_from_cam.Matrix() - T_BS).cwiseAbs().maxCoeff(), 1e-9);

  const CameraCalibration cam1 = ReadEurocCameraYaml(root + "/mav0/cam1/sensor.yaml", "cam1");
  EXPECT_EQ(cam1.camera.params()[0], 457.587);
  EXPECT_EQ(cam1.camera.params()[7], -3.55590700e-05);
  // EuRoC stereo baseline: about 11 cm.
  factors::CameraRig rig;
  rig.AddCamera("cam0", cam0.camera, cam0.body_from_cam);
  rig.AddCamera("cam1", cam1.camera, cam1.body_from_cam);
  EXPECT_NEAR(rig.StereoBaseline(0, 1), 0.110078, 1e-5);

  const ImuCalibration imu = ReadImuYaml(root + "/mav0/imu0/sensor.yaml");
  EXPECT_EQ(imu.noise.gyro_noise_density, 1.6968e-04);
  EXPECT_EQ(imu.noise.gyro_random_walk, 1.9393e-05);
  EXPECT_EQ(imu.noise.accel_noise_density, 2.0e-3);
  EXPECT_EQ(imu.noise.accel_random_walk, 3.0e-3);
  EXPECT_EQ(imu.rate_hz, 200.0);
  EXPECT_TRUE(imu.body_from_imu.Matrix().isIdentity(0.0));
}

TEST(CalibrationTest, EurocSensorYamlErrorsNameFileAndLine) {
  CAIRN_REQUIRE_DATA(root, "euroc_v1_01_easy_micro");
  TempDir dir;
  const std::string original = ReadText(root + "/mav0/cam0/sensor.yaml");
  const std::string path = dir / "sensor.yaml";

  WriteText(path, Replace(original, "camera_model: pinhole", "camera_model: omni"));
  ExpectError([&] { ReadEurocCameraYaml(path); },
              path + ":" + std::to_string(LineOf(path, "camera_model:")) +
                  ": camera_model: unknown camera model 'omni' (known: pinhole)");

  WriteText(path,
            Replace(original, "distortion_model: radial-tangential", "distortion_model: fov"));
  ExpectError([&] { ReadEurocCameraYaml(path); },
              path + ":" + std::to_string(LineOf(path, "distortion_model:")) +
                  ": distortion_model: unknown camera model 'fov' (known distortion models: "
                  "radial-tangential, rational_polynomial, equidistant, none)");

  WriteText(path, Replace(original, "intrinsics: [458.654, 457.296, 367.215, 248.375]",
                          "intrinsics: [458.654, 457.296, 367.215]"));
  ExpectError([&] { ReadEurocCameraYaml(path); },
              path + ":" + std::to_string(LineOf(path, "intrinsics:")) +
                  ": intrinsics: expected 4 numbers [fu, fv, cu, cv], found 3");

  WriteText(path, Replace(original, "resolution: [752, 480]", "resolution: [752, x]"));
  ExpectError([&] { ReadEurocCameraYaml(path); },
              path + ":" + std::to_string(LineOf(path, "resolution:")) +
                  ": resolution[1]: expected an integer, found 'x'");

  WriteText(path, Replace(original, "0.0148655429818, -0.999880929698",
                          "0.5148655429818, -0.999880929698"));
  try {
    ReadEurocCameraYaml(path);
    ADD_FAILURE() << "no exception";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ":" + std::to_string(LineOf(path, "cols: 4")) +
                                    ": T_BS: the 3x3 block is not a rotation"));
  }

  // A negative focal length is reported at the intrinsics line (issue 14 item 9: it was the
  // map's first line).
  WriteText(path, Replace(original, "intrinsics: [458.654", "intrinsics: [-458.654"));
  try {
    ReadEurocCameraYaml(path);
    ADD_FAILURE() << "no exception";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ":" + std::to_string(LineOf(path, "intrinsics:")) +
                                    ": intrinsics: "));
    EXPECT_THAT(e.what(), HasSubstr("fx"));
  }

  // A principal point outside the image (issue 14 item 3).
  WriteText(path, Replace(original, "367.215, 248.375]", "967.215, 248.375]"));
  ExpectError([&] { ReadEurocCameraYaml(path); },
              path + ":" + std::to_string(LineOf(path, "intrinsics:")) +
                  ": intrinsics: the principal point (cx, cy) = (967.215, 248.375) is outside "
                  "the 752x480 image");
  WriteText(path, Replace(original, "367.215, 248.375]", "367.215, -2]"));
  EXPECT_THROW(ReadEurocCameraYaml(path), ParseError);

  // Absurd distortion: k1 = 50 stretches the corners 3.7 times; k1 = -2 folds back inside the
  // image (not invertible). Both at the coefficients' line.
  const std::string coefficients = "[-0.28340811, 0.07395907,";
  const std::string at = ":" + std::to_string(LineOf(path, "distortion_coefficients:")) +
                         ": distortion_coefficients: ";
  WriteText(path, Replace(original, coefficients, "[50, 0.07395907,"));
  try {
    ReadEurocCameraYaml(path);
    ADD_FAILURE() << "no exception";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + at + "implausible distortion"));
  }
  WriteText(path, Replace(original, coefficients, "[-2, 0.07395907,"));
  try {
    ReadEurocCameraYaml(path);
    ADD_FAILURE() << "no exception";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + at +
                                    "the radial distortion (k1 = -2, k2 = "
                                    "0.0739591) is not invertible over the image"));
  }
  // The real coefficients pass, and so does a pure pinhole.
  WriteText(path, original);
  EXPECT_NO_THROW(ReadEurocCameraYaml(path));
  ExpectError([&] { ReadEurocCameraYaml(dir / "none.yaml"); },
              (dir / "none.yaml") + ": cannot open for reading (No such file or directory)");
}

TEST(CalibrationTest, ReadRigCalibrationDetectsTheSource) {
  CAIRN_REQUIRE_DATA(root, "euroc_v1_01_easy_micro");
  const RigCalibration folder = ReadRigCalibration(root);
  ASSERT_EQ(folder.rig.num_cameras(), 2);
  EXPECT_EQ(folder.rig.camera(1).params()[0], 457.587);
  EXPECT_EQ(folder.camera_rates_hz, (std::vector<double>{20.0, 20.0}));
  ASSERT_TRUE(folder.imu.has_value());
  EXPECT_EQ(folder.imu->noise.accel_noise_density, 2.0e-3);
  EXPECT_EQ(ReadRigCalibration(root + "/mav0").rig.num_cameras(), 2);
  const RigCalibration single = ReadRigCalibration(root + "/mav0/cam0/sensor.yaml");
  ASSERT_EQ(single.rig.num_cameras(), 1);
  EXPECT_EQ(single.rig.camera(0).params()[0], 458.654);
  EXPECT_FALSE(single.imu.has_value());
  TempDir dir;
  WriteRigYaml(dir / "rig.yaml", folder);
  const RigCalibration rig = ReadRigCalibration(dir / "rig.yaml");
  EXPECT_EQ(rig.rig.camera(0).params(), folder.rig.camera(0).params());
  ASSERT_TRUE(rig.imu.has_value());
  ExpectError([&] { ReadRigCalibration(root + "/mav0/imu0/sensor.yaml"); },
              root +
                  "/mav0/imu0/sensor.yaml: not a rig calibration: expected 'cameras' (Cairn rig "
                  "YAML), 'cam0' (Kalibr camchain) or 'intrinsics' (EuRoC sensor.yaml)");
  ExpectError(
      [&] { ReadRigCalibration(dir.path().string()); },
      (dir / "cam0/sensor.yaml") + ": cannot open for reading (not a EuRoC/ASL sequence folder)");
}

TEST(CalibrationTest, EurocWritersRoundTrip) {
  TempDir dir;
  CameraCalibration cam;
  cam.name = "cam0";
  cam.camera =
      factors::Camera::Create(CameraModelType::kEquidistant, 512, 512,
                              {190.97, 190.97, 254.93, 256.89, 0.0034, 0.0007, -0.002, 0.0002});
  cam.body_from_cam = factors::SE3d(factors::SO3d::Exp(Eigen::Vector3d(0.1, -0.2, 1.5)),
                                    Eigen::Vector3d(0.01, -0.06, 0.003));
  cam.rate_hz = 20.0;
  WriteEurocCameraYaml(dir / "cam0.yaml", cam, "simulated");
  EXPECT_THAT(ReadText(dir / "cam0.yaml"), HasSubstr("%YAML:1.0\n"));
  const CameraCalibration back = ReadEurocCameraYaml(dir / "cam0.yaml", "cam0");
  EXPECT_EQ(back.camera.model_type(), CameraModelType::kEquidistant);
  EXPECT_EQ(back.camera.params(), cam.camera.params());
  EXPECT_EQ(back.camera.width(), 512);
  EXPECT_EQ(back.rate_hz, 20.0);
  EXPECT_LT((back.body_from_cam.Matrix() - cam.body_from_cam.Matrix()).cwiseAbs().maxCoeff(),
            1e-15);

  // Pinhole: written as radial-tangential with zero coefficients.
  cam.camera = factors::Camera::Create(CameraModelType::kPinhole, 640, 480, {500, 501, 320, 240});
  WriteEurocCameraYaml(dir / "pinhole.yaml", cam);
  const CameraCalibration pinhole = ReadEurocCameraYaml(dir / "pinhole.yaml");
  EXPECT_EQ(pinhole.camera.model_type(), CameraModelType::kRadialTangential);
  EXPECT_EQ(pinhole.camera.params(), (std::vector<double>{500, 501, 320, 240, 0, 0, 0, 0}));

  ImuCalibration imu;
  imu.noise.gyro_noise_density = 1.1e-4;
  imu.noise.accel_random_walk = 4.5e-3;
  imu.rate_hz = 200.0;
  WriteEurocImuYaml(dir / "imu.yaml", imu);
  const ImuCalibration imu_back = ReadImuYaml(dir / "imu.yaml");
  EXPECT_EQ(imu_back.noise.gyro_noise_density, 1.1e-4);
  EXPECT_EQ(imu_back.noise.accel_random_walk, 4.5e-3);
  EXPECT_EQ(imu_back.noise.gyro_random_walk, imu.noise.gyro_random_walk);
  EXPECT_EQ(imu_back.rate_hz, 200.0);
}

// OpenCV's 5- and 8-coefficient models in sensor.yaml files (radial-tangential with k3, ROS's
// rational_polynomial), written back and read again; other counts are errors naming the line.
TEST(CalibrationTest, FiveAndEightCoefficientModels) {
  TempDir dir;
  const std::string head =
      "%YAML:1.0\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, "
      "0, 1]\nrate_hz: 30\nresolution: [640, 480]\ncamera_model: pinhole\n"
      "intrinsics: [517.3, 516.5, 318.6, 255.3]\n";
  const std::string path = dir / "sensor.yaml";
  WriteText(path, head +
                      "distortion_model: radial-tangential\n"
                      "distortion_coefficients: [0.2624, -0.9531, -0.0054, 0.0026, 1.1633]\n");
  const CameraCalibration k3 = ReadEurocCameraYaml(path);
  EXPECT_EQ(k3.camera.model_type(), CameraModelType::kRadialTangentialK3);
  EXPECT_EQ(k3.camera.params(), (std::vector<double>{517.3, 516.5, 318.6, 255.3, 0.2624, -0.9531,
                                                     -0.0054, 0.0026, 1.1633}));
  WriteText(path,
            head +
                "distortion_model: rational_polynomial\n"
                "distortion_coefficients: [0.1, 0.002, 4e-4, -3e-4, 1e-4, 0.6, 0.01, 5e-4]\n");
  const CameraCalibration rational = ReadEurocCameraYaml(path);
  EXPECT_EQ(rational.camera.model_type(), CameraModelType::kRational);
  EXPECT_EQ(rational.camera.params(), (std::vector<double>{517.3, 516.5, 318.6, 255.3, 0.1, 0.002,
                                                           4e-4, -3e-4, 1e-4, 0.6, 0.01, 5e-4}));
  // Writers: the same model and parameters come back.
  for (const CameraCalibration& cam : {k3, rational}) {
    SCOPED_TRACE(factors::CameraModelTypeToString(cam.camera.model_type()));
    WriteEurocCameraYaml(dir / "written.yaml", cam);
    const CameraCalibration back = ReadEurocCameraYaml(dir / "written.yaml");
    EXPECT_EQ(back.camera.model_type(), cam.camera.model_type());
    EXPECT_EQ(back.camera.params(), cam.camera.params());
    RigCalibration rig;
    rig.rig.AddCamera("cam0", cam.camera, factors::SE3d());
    WriteRigYaml(dir / "rig.yaml", rig);
    EXPECT_EQ(ReadRigYaml(dir / "rig.yaml").rig.camera(0).params(), cam.camera.params());
    EXPECT_THAT(ReadText(dir / "rig.yaml"),
                HasSubstr("model: " + factors::CameraModelTypeToString(cam.camera.model_type())));
  }
  WriteText(path, head +
                      "distortion_model: radial-tangential\n"
                      "distortion_coefficients: [0.1, 0.002, 4e-4, -3e-4, 1e-4, 0.6]\n");
  ExpectError([&] { ReadEurocCameraYaml(path); },
              path + ":" + std::to_string(LineOf(path, "distortion_coefficients:")) +
                  ": distortion_coefficients: expected 4 [k1, k2, p1, p2] or 5 [k1, k2, p1, p2, "
                  "k3] distortion coefficients for distortion_model radial-tangential, found 6");
  WriteText(path, head +
                      "distortion_model: rational_polynomial\n"
                      "distortion_coefficients: [0.1, 0.002, 4e-4, -3e-4, 1e-4]\n");
  ExpectError([&] { ReadEurocCameraYaml(path); },
              path + ":" + std::to_string(LineOf(path, "distortion_coefficients:")) +
                  ": distortion_coefficients: expected 8 [k1, k2, p1, p2, k3, k4, k5, k6] "
                  "distortion coefficients for distortion_model rational_polynomial, found 5");
}

TEST(CalibrationTest, RigYamlRoundTrip) {
  TempDir dir;
  RigCalibration rig;
  rig.rig.AddCamera(
      "left",
      factors::Camera::Create(CameraModelType::kRadialTangential, 752, 480,
                              {458.654, 457.296, 367.215, 248.375, -0.28, 0.07, 1e-4, 1e-5}),
      factors::SE3d(factors::SO3d::Exp(Eigen::Vector3d(0.3, 0.2, -0.1)),
                    Eigen::Vector3d(-0.02, -0.06, 0.01)));
  rig.rig.AddCamera(
      "right",
      factors::Camera::Create(CameraModelType::kPinhole, 752, 480, {457.0, 456.0, 380.0, 255.0}),
      factors::SE3d(factors::SO3d(), Eigen::Vector3d(0.09, -0.06, 0.01)));
  rig.camera_rates_hz = {20.0, 0.0};
  ImuCalibration imu;
  imu.rate_hz = 200.0;
  imu.noise.accel_noise_density = 2.5e-3;
  rig.imu = imu;
  const std::string path = dir / "rig.yaml";
  WriteRigYaml(path, rig);
  const RigCalibration back = ReadRigYaml(path);
  ASSERT_EQ(back.rig.num_cameras(), 2);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(back.rig.name(i), rig.rig.name(i));
    EXPECT_EQ(back.rig.camera(i).model_type(), rig.rig.camera(i).model_type());
    EXPECT_EQ(back.rig.camera(i).params(), rig.rig.camera(i).params());
    EXPECT_EQ(back.rig.camera(i).width(), 752);
    EXPECT_LT((back.rig.body_from_cam(i).Matrix() - rig.rig.body_from_cam(i).Matrix())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-15);
  }
  EXPECT_EQ(back.camera_rates_hz, (std::vector<double>{20.0, 0.0}));
  ASSERT_TRUE(back.imu.has_value());
  EXPECT_EQ(back.imu->rate_hz, 200.0);
  EXPECT_EQ(back.imu->noise.accel_noise_density, 2.5e-3);

  // Errors: unknown key, unknown model, wrong parameter count, all with file:line.
  const std::string text = ReadText(path);
  WriteText(path, Replace(text, "    model: pinhole", "    model: pinhole\n    focal: 3"));
  ExpectError([&] { ReadRigYaml(path); },
              path + ":" + std::to_string(LineOf(path, "focal")) +
                  ": unknown key 'cameras[1].focal' (known here: body_from_cam, model, name, "
                  "params, rate_hz, resolution)");
  WriteText(path, Replace(text, "    model: pinhole", "    model: omni"));
  ExpectError([&] { ReadRigYaml(path); },
              path + ":" + std::to_string(LineOf(path, "model: omni")) +
                  ": cameras[1].model: unknown camera model 'omni'; known models: pinhole, radtan, "
                  "equidistant, radtan5, rational");
  WriteText(path, Replace(text, "[457, 456, 380, 255]", "[457, 456, 380]"));
  try {
    ReadRigYaml(path);
    ADD_FAILURE() << "no exception";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ":" + std::to_string(LineOf(path, "[457, 456, 380]")) +
                                    ": cameras[1].params: "));
  }
}

TEST(CalibrationTest, KalibrCamchainAndImuYaml) {
  TempDir dir;
  // TUM-VI style (dso/camchain.yaml): equidistant, T_cam_imu = cam_from_imu.
  const factors::SE3d cam_from_imu(factors::SO3d::Exp(Eigen::Vector3d(1.2, -1.1, 1.3)),
                                   Eigen::Vector3d(0.045, -0.071, -0.044));
  const Eigen::Matrix4d m = cam_from_imu.Matrix();
  std::string rows;
  for (int r = 0; r < 4; ++r) {
    rows += "  - [";
    for (int c = 0; c < 4; ++c) {
      char buffer[40];
      std::snprintf(buffer, sizeof(buffer), "%s%.17g", c ? ", " : "", m(r, c));
      rows += buffer;
    }
    rows += "]\n";
  }
  WriteText(dir / "camchain.yaml",
            "cam0:\n  T_cam_imu:\n" + rows +
                "  cam_overlaps: [1]\n  camera_model: pinhole\n"
                "  distortion_coeffs: [0.0034823894022493434, 0.0007150348452162257,\n"
                "    -0.0020532361418706202, 0.00020293673591811182]\n"
                "  distortion_model: equidistant\n"
                "  intrinsics: [190.97847715128717, 190.9733070521226, 254.93170605935475,\n"
                "    256.8974428996504]\n"
                "  resolution: [512, 512]\n  rostopic: /cam0/image_raw\n"
                "cam1:\n  camera_model: pinhole\n  distortion_model: none\n"
                "  intrinsics: [190, 190, 255, 256]\n  resolution: [512, 512]\n");
  const RigCalibration chain = ReadKalibrCamchain(dir / "camchain.yaml");
  ASSERT_EQ(chain.rig.num_cameras(), 2);
  EXPECT_EQ(chain.rig.camera(0).model_type(), CameraModelType::kEquidistant);
  EXPECT_EQ(chain.rig.camera(0).params()[0], 190.97847715128717);
  EXPECT_EQ(chain.rig.camera(0).params()[7], 0.00020293673591811182);
  EXPECT_EQ(chain.rig.camera(1).model_type(), CameraModelType::kPinhole);
  EXPECT_LT(
      (chain.rig.body_from_cam(0).Matrix() - cam_from_imu.Inverse().Matrix()).cwiseAbs().maxCoeff(),
      1e-12);

  // Kalibr imu.yaml, nested under imu0 (the camchain-imucam output) or at the top level.
  WriteText(dir / "imu.yaml",
            "imu0:\n  accelerometer_noise_density: 0.0028\n  accelerometer_random_walk: 0.00086\n"
            "  gyroscope_noise_density: 0.00016\n  gyroscope_random_walk: 2.2e-05\n"
            "  model: calibrated\n  rostopic: /imu0\n  update_rate: 200.0\n");
  ImuCalibration imu = ReadImuYaml(dir / "imu.yaml");
  EXPECT_EQ(imu.noise.accel_noise_density, 0.0028);
  EXPECT_EQ(imu.noise.gyro_random_walk, 2.2e-05);
  EXPECT_EQ(imu.rate_hz, 200.0);
  WriteText(dir / "imu.yaml",
            "accelerometer_noise_density: 0.0028\naccelerometer_random_walk: 0.00086\n"
            "gyroscope_noise_density: 0.00016\ngyroscope_random_walk: -2.2e-05\n");
  try {
    ReadImuYaml(dir / "imu.yaml");
    ADD_FAILURE() << "no exception";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr((dir / "imu.yaml") + ":1: "));
    EXPECT_THAT(e.what(), HasSubstr("gyro_random_walk"));
  }
  WriteText(dir / "imu.yaml", "accelerometer_noise_density: 0.0028\n");
  ExpectError([&] { ReadImuYaml(dir / "imu.yaml"); },
              (dir / "imu.yaml") + ":1: required key 'gyroscope_noise_density' is missing");
}

TEST(CalibrationTest, KittiCalibration) {
  TempDir dir;
  // KITTI odometry sequence 00, calib.txt (P0, P1 of the gray pair; P2, P3 colour; Tr).
  const std::string path = dir / "calib.txt";
  WriteText(path,
            "P0: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 0.000000000000e+00 "
            "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 "
            "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 0.000000000000e+00\n"
            "P1: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 -3.861448000000e+02 "
            "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 "
            "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 0.000000000000e+00\n"
            "Tr: 4.276802385584e-04 -9.999672484946e-01 -8.084491683471e-03 -1.198459927713e-02 "
            "-7.210626507497e-03 8.081198471645e-03 -9.999413164504e-01 -5.403984729748e-02 "
            "9.999738645903e-01 4.859485810390e-04 -7.206933692422e-03 -2.921968648686e-01\n");
  const factors::CameraRig rig = ReadKittiCalibration(path, 1241, 376);
  ASSERT_EQ(rig.num_cameras(), 2);
  EXPECT_EQ(rig.camera(0).params(), (std::vector<double>{718.856, 718.856, 607.1928, 185.2157}));
  EXPECT_EQ(rig.camera(1).width(), 1241);
  EXPECT_NEAR(rig.StereoBaseline(0, 1), 386.1448 / 718.856, 1e-12);
  // cam1 is to the right of cam0: its centre at +x in the body (= cam0) frame.
  EXPECT_NEAR(rig.body_from_cam(1).translation().x(), 0.5371657, 1e-6);

  WriteText(path, "P0: 1 2 3\n");
  ExpectError([&] { ReadKittiCalibration(path, 10, 10); },
              path + ":1: expected 12 columns, found 3");
  WriteText(path, "P1: 1 0 0 0 0 1 0 0 0 0 1 0\n");
  ExpectError([&] { ReadKittiCalibration(path, 10, 10); },
              path + ":1: expected 'P0:', found 'P1:'");
}

TEST(CalibrationTest, GtsamKittiCalibrationFile) {
  CAIRN_REQUIRE_DATA(path, "kitti_odometry_00_first_frames/gtsam_VO_calibration00.txt");
  const factors::CameraRig rig = ReadKittiCalibration(path, 1241, 376);
  ASSERT_EQ(rig.num_cameras(), 2);
  EXPECT_EQ(rig.camera(0).params(), (std::vector<double>{718.856, 718.856, 607.1928, 185.2157}));
  EXPECT_DOUBLE_EQ(rig.StereoBaseline(0, 1), 0.5371657189);
}

}  // namespace
}  // namespace cairn::io
