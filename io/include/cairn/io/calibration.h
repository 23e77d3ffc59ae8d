// Calibration files: EuRoC/ASL sensor.yaml (camera and IMU), Kalibr camchain.yaml and imu.yaml,
// KITTI odometry calib.txt, and Cairn's own rig YAML (read and write).
//
// Frames (DESIGN.md): body_from_cam maps camera-frame points to the body frame; the body frame is
// the IMU frame when there is an IMU. Units: metres, seconds, radians, pixels. IMU noise as
// continuous-time densities (factors::ImuNoise, Kalibr/EuRoC names).
//
// EuRoC/ASL sensor.yaml (mav0/camN/sensor.yaml), as in the dataset:
//   T_BS: {cols: 4, rows: 4, data: [16 numbers, row-major]}  body_from_cam (B = body, S = sensor)
//   rate_hz: 20
//   resolution: [width, height]
//   camera_model: pinhole
//   intrinsics: [fu, fv, cu, cv]
//   distortion_model: radial-tangential | rational_polynomial | equidistant | none
//   distortion_coefficients: [k1, k2, p1, p2] or [k1, k2, p1, p2, k3] (radial-tangential) |
//                            [k1, k2, p1, p2, k3, k4, k5, k6] (rational_polynomial) |
//                            [k1, k2, k3, k4] (equidistant)
// mapped to factors::Camera "radtan" (4 coefficients) / "radtan5" (5) / "rational" /
// "equidistant" / "pinhole" (params = intrinsics followed by the coefficients, OpenCV's order).
// Accepted aliases: "radtan", "plumb_bob" (radial-tangential); "rational" (rational_polynomial);
// "equi", "fisheye", "kannala-brandt" (equidistant). Another number of coefficients throws
// ParseError naming the coefficients key. Any other camera_model (omni, ds, eucm, ...) or
// distortion_model throws ParseError "<file>:<line>: camera_model: unknown camera model '<name>'
// (known: ...)". The imu0/sensor.yaml variant holds T_BS (body_from_imu), rate_hz and the four
// noise keys gyroscope_noise_density, gyroscope_random_walk, accelerometer_noise_density,
// accelerometer_random_walk.
//
// Kalibr camchain.yaml (camchain-imucam output; TUM-VI dso/camchain.yaml): a map cam0, cam1, ...
// with T_cam_imu (4x4 nested rows, cam_from_imu: body_from_cam is its inverse), camera_model,
// intrinsics, distortion_model, distortion_coeffs, resolution. Kalibr imu.yaml: the noise keys and
// update_rate at the top level or under "imu0:" (T_i_b, when present, is imu_from_body: its inverse
// is body_from_imu).
//
// KITTI odometry calib.txt: lines "P0: 12 numbers" ... "P3:", "Tr: ..." (row-major 3x4 rectified
// projection matrices P_i = K_i [I | t_i] of the rectified cameras; t_i = K_i^-1 P_i(:, 3) is the
// translation of cam_i_from_cam0, so body_from_cam_i = (I, -t_i) with the body frame = cam0: for
// the gray pair P1(0, 3) = -fx * baseline). Also accepted: the one-line "fx fy skew cx cy baseline"
// file of GTSAM's VO examples (VO_calibration00.txt).
//
// Cairn rig YAML (written by WriteRigYaml, read by ReadRigYaml; unknown keys are errors):
//   cameras:
//     - name: cam0
//       model: radtan                    # factors::CameraModelTypeToString
//       resolution: [752, 480]
//       params: [fx, fy, cx, cy, ...]    # the model's kParamsInfo layout
//       body_from_cam: [16 numbers]      # 4x4 row-major, last row 0 0 0 1
//       rate_hz: 20                      # optional
//   imu:                                 # optional
//     rate_hz: 200
//     body_from_imu: [16 numbers]        # optional, identity by default
//     gyroscope_noise_density: 1.6968e-4
//     gyroscope_random_walk: 1.9393e-5
//     accelerometer_noise_density: 2.0e-3
//     accelerometer_random_walk: 3.0e-3
//
// Transforms: 4x4 matrices given as {rows, cols, data}, 16 flat numbers or 4 rows of 4. The last
// row must be [0 0 0 1] and the rotation block must satisfy max|R^T R - I| <= 1e-6 and det(R) > 0
// (it is then projected onto SO(3)). Errors: ParseError "<file>:<line>: <key path>: <what>";
// writers throw std::runtime_error naming the file. Numbers are written with 17 significant digits.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "cairn/factors/camera.h"
#include "cairn/factors/camera_rig.h"
#include "cairn/factors/imu_preintegration.h"
#include "cairn/factors/se3.h"
#include "cairn/io/trajectory_io.h"  // ParseError

namespace cairn::io {

// One camera of a calibration file.
struct CameraCalibration {
  std::string name;  // e.g. "cam0".
  factors::Camera camera =
      factors::Camera::Create(factors::CameraModelType::kPinhole, 1, 1, {1.0, 1.0, 0.0, 0.0});
  factors::SE3d body_from_cam;  // Extrinsics (identity when unknown).
  double rate_hz = 0.0;         // Frame rate, 0 when unknown.
};

// An IMU's calibration.
struct ImuCalibration {
  factors::ImuNoise noise;      // Continuous-time densities.
  double rate_hz = 0.0;         // Sample rate, 0 when unknown.
  factors::SE3d body_from_imu;  // Identity when the IMU defines the body frame.
};

// A sensor head: the cameras (in file order) and an optional IMU.
struct RigCalibration {
  factors::CameraRig rig;
  std::optional<ImuCalibration> imu;
  std::vector<double> camera_rates_hz;  // Per camera, 0 when unknown.
};

// EuRoC/ASL mav0/camN/sensor.yaml. `name` becomes CameraCalibration::name.
CameraCalibration ReadEurocCameraYaml(const std::string& path, const std::string& name = "cam0");
// EuRoC/ASL mav0/imu0/sensor.yaml or a Kalibr imu.yaml (see the header comment).
ImuCalibration ReadImuYaml(const std::string& path);
// Kalibr camchain.yaml: cameras cam0, cam1, ... in index order.
RigCalibration ReadKalibrCamchain(const std::string& path);
// KITTI calib.txt (or the GTSAM one-line variant): the rectified pinhole cameras "cam0".."camN"
// with image size width x height (calib.txt does not hold it).
factors::CameraRig ReadKittiCalibration(const std::string& path, int width, int height);

// Cairn rig YAML.
RigCalibration ReadRigYaml(const std::string& path);
void WriteRigYaml(const std::string& path, const RigCalibration& calibration);

// Any rig source, detected from the content: a Cairn rig YAML (has "cameras"), a Kalibr camchain
// (has "cam0"), a EuRoC camera sensor.yaml (has "intrinsics": one camera "cam0"), or a EuRoC/ASL
// sequence folder (<path>/mav0 or <path> = mav0: camN/sensor.yaml for cam0, cam1, ... while
// present, and imu0/sensor.yaml when present). Throws ParseError naming the file otherwise.
RigCalibration ReadRigCalibration(const std::string& path);

// Writers of the EuRoC/ASL sensor.yaml files that ReadEurocCameraYaml / ReadImuYaml read back
// (with the "%YAML:1.0" first line of the dataset). A pinhole camera is written with
// distortion_model "radial-tangential" and zero coefficients, as EuRoC tools expect 4 of them;
// it reads back as a radtan camera with zero distortion (same projection). radtan5 is written as
// "radial-tangential" with 5 coefficients, rational as "rational_polynomial" with 8.
void WriteEurocCameraYaml(const std::string& path, const CameraCalibration& camera,
                          const std::string& comment = "");
void WriteEurocImuYaml(const std::string& path, const ImuCalibration& imu,
                       const std::string& comment = "");

}  // namespace cairn::io
