#include "cairn/io/calibration.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string_view>

#include <Eigen/SVD>

#include "cairn/factors/camera_models.h"
#include "cairn/io/config.h"
#include "text_file.h"

namespace cairn::io {
namespace {

using internal::File;
using internal::FinishWriting;
using internal::OpenForWriting;

using factors::CameraModelType;

constexpr double kRotationTolerance = 1e-6;

// A 4x4 rigid transform from {rows, cols, data}, 16 flat numbers, or 4 rows of 4.
factors::SE3d ReadTransform(const ConfigNode& node) {
  std::vector<double> v;
  if (node.IsMap()) {
    int rows = 0, cols = 0;
    node.GetRequired("rows", &rows);
    node.GetRequired("cols", &cols);
    if (rows != 4 || cols != 4)
      node.Fail("expected a 4x4 matrix, found rows " + std::to_string(rows) + ", cols " +
                std::to_string(cols));
    node.GetRequired("data", &v);
  } else if (node.IsSequence()) {
    for (const ConfigNode& e : node.Elements()) {
      if (e.IsSequence()) {
        std::vector<double> row;
        e.As(&row);
        if (row.size() != 4)
          e.Fail("expected a row of 4 numbers, found " + std::to_string(row.size()));
        v.insert(v.end(), row.begin(), row.end());
      } else {
        v.emplace_back();
        e.As(&v.back());
      }
    }
  } else {
    node.Fail("expected a 4x4 matrix");
  }
  if (v.size() != 16) node.Fail("expected 16 numbers, found " + std::to_string(v.size()));
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = v[4 * r + c];
  }
  if (m.row(3) != Eigen::RowVector4d(0.0, 0.0, 0.0, 1.0)) {
    node.Fail("the last row of the transform must be [0, 0, 0, 1]");
  }
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  const double orthogonality =
      (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(orthogonality <= kRotationTolerance) || !(R.determinant() > 0.0)) {
    std::ostringstream msg;
    msg << "the 3x3 block is not a rotation (max |R^T R - I| = " << orthogonality
        << ", det = " << R.determinant() << ")";
    node.Fail(msg.str());
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d R_projected = svd.matrixU() * svd.matrixV().transpose();
  return factors::SE3d(factors::SO3d::FromMatrix(R_projected),
                       Eigen::Vector3d(m.topRightCorner<3, 1>()));
}

// camera_model + distortion_model + the number of coefficients -> CameraModelType (EuRoC, Kalibr
// and ROS names).
CameraModelType ModelType(const ConfigNode& map, const std::string& coefficients_key,
                          const std::vector<double>& coefficients) {
  const std::size_t num_coefficients = coefficients.size();
  std::string camera_model = "pinhole";
  map.Get("camera_model", &camera_model);
  if (camera_model != "pinhole") {
    map.RequiredChild("camera_model")
        .Fail("unknown camera model '" + camera_model + "' (known: pinhole)");
  }
  std::string distortion = "none";
  map.Get("distortion_model", &distortion);
  const auto expect = [&](const std::string& what) {
    const std::optional<ConfigNode> c = map.Child(coefficients_key);
    (c ? *c : map)
        .Fail("expected " + what + " distortion coefficients for distortion_model " + distortion +
              ", found " + std::to_string(num_coefficients));
  };
  if (distortion == "radial-tangential" || distortion == "radtan" || distortion == "plumb_bob") {
    if (num_coefficients == 4) return CameraModelType::kRadialTangential;
    if (num_coefficients == 5) return CameraModelType::kRadialTangentialK3;
    expect("4 [k1, k2, p1, p2] or 5 [k1, k2, p1, p2, k3]");
  }
  if (distortion == "rational_polynomial" || distortion == "rational") {
    if (num_coefficients == 8) return CameraModelType::kRational;
    expect("8 [k1, k2, p1, p2, k3, k4, k5, k6]");
  }
  if (distortion == "equidistant" || distortion == "equi" || distortion == "fisheye" ||
      distortion == "kannala-brandt") {
    if (num_coefficients == 4) return CameraModelType::kEquidistant;
    expect("4 [k1, k2, k3, k4]");
  }
  if (distortion == "none") {
    for (const double c : coefficients) {
      if (c != 0.0) {
        map.RequiredChild(coefficients_key)
            .Fail("non-zero coefficients with distortion_model none");
      }
    }
    return CameraModelType::kPinhole;
  }
  map.RequiredChild("distortion_model")
      .Fail("unknown camera model '" + distortion +
            "' (known distortion models: radial-tangential, rational_polynomial, equidistant, "
            "none)");
}

// The largest factor by which a lens model may stretch or shrink the radius of the image corners
// (distorted radius / undistorted radius, radial terms only). Real radial-tangential lenses stay
// well inside it (EuRoC: 0.79, TUM fr1: 0.97); k1 = 50 on a EuRoC camera gives 3.7.
constexpr double kMaxRadialStretch = 2.5;

// The normalised radius (fx = fy = 1) of the image corner farthest from the principal point.
double CornerRadius(const factors::Camera& camera) {
  const std::vector<double>& p = camera.params();
  double r2 = 0.0;
  for (const double u : {-0.5, camera.width() - 0.5}) {
    for (const double v : {-0.5, camera.height() - 0.5}) {
      const double x = (u - p[2]) / p[0];
      const double y = (v - p[3]) / p[1];
      r2 = std::max(r2, x * x + y * y);
    }
  }
  return std::sqrt(r2);
}

// The undistorted radius r in [0, r_max] where distorted(r) reaches `target` (distorted is
// increasing there), or a negative value when it does not.
template <typename Distorted>
double SolveIncreasing(const Distorted& distorted, double target, double r_max) {
  if (!(distorted(r_max) >= target)) return -1.0;
  double lo = 0.0, hi = r_max;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (distorted(mid) < target ? lo : hi) = mid;
  }
  return hi;
}

// "" when the principal point lies in the image, else why not.
std::string PrincipalPointProblem(const factors::Camera& camera) {
  const std::vector<double>& p = camera.params();
  if (p[2] >= 0.0 && p[2] <= camera.width() - 1.0 && p[3] >= 0.0 && p[3] <= camera.height() - 1.0) {
    return {};
  }
  std::ostringstream msg;
  msg << "the principal point (cx, cy) = (" << p[2] << ", " << p[3] << ") is outside the "
      << camera.width() << "x" << camera.height() << " image";
  return msg.str();
}

// "" when the lens model maps the whole image one to one (the distortion is monotonic out to the
// farthest image corner, so it can be inverted) with a plausible stretch, else why not. Radial
// terms only (the tangential terms are small in every real calibration).
std::string DistortionProblem(const factors::Camera& camera) {
  const std::vector<double>& p = camera.params();
  const double corner = CornerRadius(camera);
  std::ostringstream msg;
  double r = 0.0;  // The undistorted radius of the farthest corner (equidistant: its angle).
  if (camera.model_type() == CameraModelType::kRadialTangential) {
    const double k1 = p[4], k2 = p[5];
    const auto distorted = [&](double x) { return x * (1.0 + x * x * (k1 + x * x * k2)); };
    const double r_fold = std::sqrt(factors::internal::RadialTangentialMaxRadiusSquared(k1, k2));
    r = SolveIncreasing(distorted, corner, std::min(r_fold, 100.0 * corner + 10.0));
    if (r < 0.0) {
      msg << "the radial distortion (k1 = " << k1 << ", k2 = " << k2
          << ") is not invertible over the image: it folds back at normalised radius " << r_fold
          << ", before the image corners (distorted radius " << corner << ")";
      return msg.str();
    }
  } else if (camera.model_type() == CameraModelType::kEquidistant) {
    const double* k = p.data() + 4;
    const auto distorted = [&](double t) {
      const double t2 = t * t;
      return t * (1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
    };
    constexpr double kPi = 3.14159265358979323846;
    r = SolveIncreasing(distorted, corner, kPi);
    if (r < 0.0 || !factors::internal::EquidistantMonotonicUpTo(k, r * r)) {
      msg << "the equidistant distortion (k1..k4 = " << k[0] << ", " << k[1] << ", " << k[2] << ", "
          << k[3] << ") is not invertible over the image: theta_d(theta) is not "
          << "increasing up to the image corners (theta_d = " << corner << ")";
      return msg.str();
    }
  } else {
    return {};
  }
  const double stretch = r > 0.0 ? corner / r : 1.0;
  if (stretch > kMaxRadialStretch || stretch < 1.0 / kMaxRadialStretch) {
    msg << "implausible distortion: it scales the radius of the image corners by " << stretch
        << " (allowed " << 1.0 / kMaxRadialStretch << " to " << kMaxRadialStretch
        << "); the coefficients do not belong to this camera";
    return msg.str();
  }
  return {};
}

// Camera::Create with its errors at the node holding the bad value: the intrinsics (fx, fy, cx,
// cy, and a principal point outside the image) or the distortion coefficients (not invertible
// over the image, implausible).
factors::Camera MakeCamera(const ConfigNode& intrinsics, const ConfigNode& distortion,
                           CameraModelType type, int width, int height,
                           const std::vector<double>& params) {
  const auto create = [&]() {
    try {
      return factors::Camera::Create(type, width, height, params);
    } catch (const std::invalid_argument& e) {
      bool pinhole_ok = params.size() >= 4 && width > 0 && height > 0;
      try {
        if (pinhole_ok) {
          factors::Camera::Create(CameraModelType::kPinhole, width, height,
                                  {params[0], params[1], params[2], params[3]});
        }
      } catch (const std::invalid_argument&) {
        pinhole_ok = false;
      }
      (pinhole_ok ? distortion : intrinsics).Fail(e.what());
    }
  };
  factors::Camera camera = create();
  if (const std::string problem = PrincipalPointProblem(camera); !problem.empty()) {
    intrinsics.Fail(problem);
  }
  if (const std::string problem = DistortionProblem(camera); !problem.empty()) {
    distortion.Fail(problem);
  }
  return camera;
}

factors::Camera MakeCamera(const ConfigNode& node, CameraModelType type, int width, int height,
                           const std::vector<double>& params) {
  return MakeCamera(node, node, type, width, height, params);
}

// The camera of a EuRoC sensor.yaml or a Kalibr camchain entry.
factors::Camera ReadCamera(const ConfigNode& map, const std::string& coefficients_key) {
  std::vector<double> coefficients;
  map.Get(coefficients_key, &coefficients);
  const CameraModelType type = ModelType(map, coefficients_key, coefficients);
  std::vector<int> resolution;
  map.GetRequired("resolution", &resolution);
  if (resolution.size() != 2) {
    map.RequiredChild("resolution").Fail("expected [width, height]");
  }
  if (resolution[0] <= 0 || resolution[1] <= 0) {
    map.RequiredChild("resolution").Fail("width and height must be positive");
  }
  std::vector<double> params;
  map.GetRequired("intrinsics", &params);
  if (params.size() != 4) {
    map.RequiredChild("intrinsics")
        .Fail("expected 4 numbers [fu, fv, cu, cv], found " + std::to_string(params.size()));
  }
  if (type != CameraModelType::kPinhole) {
    params.insert(params.end(), coefficients.begin(), coefficients.end());
  }
  const ConfigNode intrinsics = map.RequiredChild("intrinsics");
  const std::optional<ConfigNode> distortion = map.Child(coefficients_key);
  return MakeCamera(intrinsics, distortion ? *distortion : intrinsics, type, resolution[0],
                    resolution[1], params);
}

void ReadNoise(const ConfigNode& map, factors::ImuNoise* noise) {
  map.GetRequired("gyroscope_noise_density", &noise->gyro_noise_density);
  map.GetRequired("gyroscope_random_walk", &noise->gyro_random_walk);
  map.GetRequired("accelerometer_noise_density", &noise->accel_noise_density);
  map.GetRequired("accelerometer_random_walk", &noise->accel_random_walk);
  try {
    noise->Check();
  } catch (const std::invalid_argument& e) {
    map.Fail(e.what());
  }
}

std::string List(const double* v, std::size_t n) {
  std::string out = "[";
  char buffer[32];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buffer, sizeof(buffer), "%.17g", v[i]);
    out += (i == 0 ? "" : ", ") + std::string(buffer);
  }
  return out + "]";
}

std::string MatrixList(const factors::SE3d& T) {
  const Eigen::Matrix4d m = T.Matrix();
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> row_major = m;
  return List(row_major.data(), 16);
}

std::string Number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.17g", v);
  return buffer;
}

// Quotes a string for YAML (double-quoted, with escapes).
std::string Quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

}  // namespace

CameraCalibration ReadEurocCameraYaml(const std::string& path, const std::string& name) {
  const ConfigNode root = ConfigNode::Load(path);
  if (!root.IsMap()) root.Fail("expected a map of sensor keys");
  std::string sensor_type;
  if (root.Get("sensor_type", &sensor_type) && sensor_type != "camera") {
    root.RequiredChild("sensor_type").Fail("expected 'camera', found '" + sensor_type + "'");
  }
  CameraCalibration calibration;
  calibration.name = name;
  calibration.camera = ReadCamera(root, "distortion_coefficients");
  if (const std::optional<ConfigNode> t = root.Child("T_BS")) {
    calibration.body_from_cam = ReadTransform(*t);
  }
  root.Get("rate_hz", &calibration.rate_hz);
  return calibration;
}

ImuCalibration ReadImuYaml(const std::string& path) {
  const ConfigNode root = ConfigNode::Load(path);
  if (!root.IsMap()) root.Fail("expected a map of IMU keys");
  const ConfigNode map = root.Has("imu0") ? root.RequiredChild("imu0") : root;
  ImuCalibration imu;
  ReadNoise(map, &imu.noise);
  if (!map.Get("rate_hz", &imu.rate_hz)) map.Get("update_rate", &imu.rate_hz);
  if (const std::optional<ConfigNode> t = map.Child("T_BS")) {
    imu.body_from_imu = ReadTransform(*t);
  } else if (const std::optional<ConfigNode> t = map.Child("T_i_b")) {
    imu.body_from_imu = ReadTransform(*t).Inverse();
  }
  return imu;
}

RigCalibration ReadKalibrCamchain(const std::string& path) {
  const ConfigNode root = ConfigNode::Load(path);
  if (!root.IsMap()) root.Fail("expected a map cam0, cam1, ...");
  RigCalibration out;
  for (int i = 0;; ++i) {
    const std::string name = "cam" + std::to_string(i);
    const std::optional<ConfigNode> cam = root.Child(name);
    if (!cam) break;
    const factors::Camera camera = ReadCamera(*cam, "distortion_coeffs");
    factors::SE3d body_from_cam;
    if (const std::optional<ConfigNode> t = cam->Child("T_cam_imu")) {
      body_from_cam = ReadTransform(*t).Inverse();
    }
    out.rig.AddCamera(name, camera, body_from_cam);
    out.camera_rates_hz.push_back(0.0);
  }
  if (out.rig.num_cameras() == 0) root.Fail("no camera 'cam0' in the camera chain");
  return out;
}

factors::CameraRig ReadKittiCalibration(const std::string& path, int width, int height) {
  std::vector<Eigen::Matrix<double, 3, 4>> projections;
  std::vector<std::size_t> lines;
  bool gtsam_format = false;
  double gtsam_values[6] = {};
  internal::ForEachDataLine(path, [&](std::size_t line_number, std::string_view line) {
    const std::size_t colon = line.find(':');
    if (colon == std::string_view::npos) {
      // The GTSAM VO_calibration format: "fx fy skew cx cy baseline" on one line.
      const std::vector<double> v = internal::ParseLine(line, false, {6}, path, line_number);
      if (gtsam_format || !projections.empty()) {
        throw ParseError(path, line_number, "expected 'P<i>: 12 numbers' lines");
      }
      std::copy(v.begin(), v.end(), gtsam_values);
      gtsam_format = true;
      return;
    }
    const std::string_view key = line.substr(0, colon);
    if (gtsam_format) throw ParseError(path, line_number, "unexpected line after the calibration");
    if (key.size() < 2 || key[0] != 'P') return;  // Tr:, R0_rect:, ... are not used.
    const std::string expected = "P" + std::to_string(projections.size());
    if (key != expected) {
      throw ParseError(path, line_number,
                       "expected '" + expected + ":', found '" + std::string(key) + ":'");
    }
    const std::vector<double> v =
        internal::ParseLine(line.substr(colon + 1), false, {12}, path, line_number);
    Eigen::Matrix<double, 3, 4> P;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) P(r, c) = v[4 * r + c];
    }
    projections.push_back(P);
    lines.push_back(line_number);
  });
  factors::CameraRig rig;
  const auto make = [&](std::size_t line, double fx, double fy, double cx, double cy) {
    const auto create = [&]() {
      try {
        return factors::Camera::Create(CameraModelType::kPinhole, width, height, {fx, fy, cx, cy});
      } catch (const std::invalid_argument& e) {
        throw ParseError(path, line, e.what());
      }
    };
    factors::Camera camera = create();
    if (const std::string problem = PrincipalPointProblem(camera); !problem.empty()) {
      throw ParseError(path, line, problem);
    }
    return camera;
  };
  if (gtsam_format) {
    const double* g = gtsam_values;
    if (g[2] != 0.0) throw ParseError(path, 1, "non-zero skew is not supported");
    if (!(g[5] > 0.0)) throw ParseError(path, 1, "the baseline must be positive");
    const factors::Camera camera = make(1, g[0], g[1], g[3], g[4]);
    rig.AddCamera("cam0", camera, factors::SE3d());
    rig.AddCamera("cam1", camera, factors::SE3d(factors::SO3d(), Eigen::Vector3d(g[5], 0.0, 0.0)));
    return rig;
  }
  if (projections.empty()) throw ParseError(path, 0, "no 'P0:' projection matrix");
  for (std::size_t i = 0; i < projections.size(); ++i) {
    const Eigen::Matrix<double, 3, 4>& P = projections[i];
    const Eigen::Matrix3d K = P.leftCols<3>();
    if (K(0, 1) != 0.0 || K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0) {
      throw ParseError(path, lines[i],
                       "not a rectified projection matrix [fx 0 cx tx; 0 fy cy ty; 0 0 1 tz]");
    }
    const Eigen::Vector3d t = K.inverse() * P.col(3);  // cam_i_from_cam0 translation.
    rig.AddCamera("cam" + std::to_string(i), make(lines[i], K(0, 0), K(1, 1), K(0, 2), K(1, 2)),
                  factors::SE3d(factors::SO3d(), -t));
  }
  return rig;
}

RigCalibration ReadRigYaml(const std::string& path) {
  const ConfigNode root = ConfigNode::Load(path);
  if (!root.IsMap()) root.Fail("expected a map with 'cameras'");
  RigCalibration out;
  const ConfigNode cameras = root.RequiredChild("cameras");
  if (cameras.Elements().empty()) cameras.Fail("expected at least one camera");
  for (const ConfigNode& cam : cameras.Elements()) {
    std::string name, model;
    cam.GetRequired("name", &name);
    CameraModelType type = CameraModelType::kPinhole;
    if (!cam.GetEnum("model", &type, &factors::CameraModelTypeFromString)) {
      cam.Fail("required key 'model' is missing");
    }
    std::vector<int> resolution;
    cam.GetRequired("resolution", &resolution);
    if (resolution.size() != 2) cam.RequiredChild("resolution").Fail("expected [width, height]");
    std::vector<double> params;
    cam.GetRequired("params", &params);
    const factors::Camera camera =
        MakeCamera(cam.RequiredChild("params"), type, resolution[0], resolution[1], params);
    const factors::SE3d body_from_cam = ReadTransform(cam.RequiredChild("body_from_cam"));
    double rate = 0.0;
    cam.Get("rate_hz", &rate);
    try {
      out.rig.AddCamera(name, camera, body_from_cam);
    } catch (const std::invalid_argument& e) {
      cam.Fail(e.what());
    }
    out.camera_rates_hz.push_back(rate);
  }
  if (const std::optional<ConfigNode> imu = root.Child("imu")) {
    ImuCalibration calibration;
    ReadNoise(*imu, &calibration.noise);
    imu->Get("rate_hz", &calibration.rate_hz);
    if (const std::optional<ConfigNode> t = imu->Child("body_from_imu")) {
      calibration.body_from_imu = ReadTransform(*t);
    }
    out.imu = calibration;
  }
  root.CheckAllKeysUsed();
  return out;
}

RigCalibration ReadRigCalibration(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    fs::path mav0 = fs::path(path) / "mav0";
    if (!fs::is_directory(mav0, ec)) mav0 = fs::path(path);
    RigCalibration out;
    for (int i = 0;; ++i) {
      const std::string name = "cam" + std::to_string(i);
      const fs::path yaml = mav0 / name / "sensor.yaml";
      if (!fs::exists(yaml, ec)) break;
      const CameraCalibration c = ReadEurocCameraYaml(yaml.string(), name);
      out.rig.AddCamera(name, c.camera, c.body_from_cam);
      out.camera_rates_hz.push_back(c.rate_hz);
    }
    if (out.rig.num_cameras() == 0) {
      throw ParseError((mav0 / "cam0" / "sensor.yaml").string(), 0,
                       "cannot open for reading (not a EuRoC/ASL sequence folder)");
    }
    if (fs::exists(mav0 / "imu0" / "sensor.yaml", ec)) {
      out.imu = ReadImuYaml((mav0 / "imu0" / "sensor.yaml").string());
    }
    return out;
  }
  const ConfigNode root = ConfigNode::Load(path);
  if (root.IsMap()) {
    const std::vector<std::string> keys = root.Keys();
    const auto has = [&](const char* key) {
      return std::find(keys.begin(), keys.end(), key) != keys.end();
    };
    if (has("cameras")) return ReadRigYaml(path);
    if (has("cam0")) return ReadKalibrCamchain(path);
    if (has("intrinsics")) {
      const CameraCalibration c = ReadEurocCameraYaml(path, "cam0");
      RigCalibration out;
      out.rig.AddCamera(c.name, c.camera, c.body_from_cam);
      out.camera_rates_hz.push_back(c.rate_hz);
      return out;
    }
  }
  throw ParseError(
      path, 0,
      "not a rig calibration: expected 'cameras' (Cairn rig YAML), 'cam0' (Kalibr camchain) or "
      "'intrinsics' (EuRoC sensor.yaml)");
}

void WriteRigYaml(const std::string& path, const RigCalibration& calibration) {
  const factors::CameraRig& rig = calibration.rig;
  if (rig.num_cameras() == 0) throw std::invalid_argument("WriteRigYaml: the rig has no camera");
  File f = OpenForWriting(path);
  std::fprintf(f.get(), "# Cairn camera rig (io/calibration.h). body_from_cam: 4x4 row-major.\n");
  std::fprintf(f.get(), "cameras:\n");
  for (int i = 0; i < rig.num_cameras(); ++i) {
    const factors::Camera& camera = rig.camera(i);
    std::fprintf(f.get(), "  - name: %s\n", Quoted(rig.name(i)).c_str());
    std::fprintf(f.get(), "    model: %s\n",
                 factors::CameraModelTypeToString(camera.model_type()).c_str());
    std::fprintf(f.get(), "    resolution: [%d, %d]\n", camera.width(), camera.height());
    std::fprintf(f.get(), "    params: %s\n",
                 List(camera.params().data(), camera.params().size()).c_str());
    std::fprintf(f.get(), "    body_from_cam: %s\n", MatrixList(rig.body_from_cam(i)).c_str());
    const double rate = i < static_cast<int>(calibration.camera_rates_hz.size())
                            ? calibration.camera_rates_hz[i]
                            : 0.0;
    if (rate > 0.0) std::fprintf(f.get(), "    rate_hz: %s\n", Number(rate).c_str());
  }
  if (calibration.imu) {
    const ImuCalibration& imu = *calibration.imu;
    std::fprintf(f.get(), "imu:\n");
    if (imu.rate_hz > 0.0) std::fprintf(f.get(), "  rate_hz: %s\n", Number(imu.rate_hz).c_str());
    std::fprintf(f.get(), "  body_from_imu: %s\n", MatrixList(imu.body_from_imu).c_str());
    std::fprintf(f.get(), "  gyroscope_noise_density: %s\n",
                 Number(imu.noise.gyro_noise_density).c_str());
    std::fprintf(f.get(), "  gyroscope_random_walk: %s\n",
                 Number(imu.noise.gyro_random_walk).c_str());
    std::fprintf(f.get(), "  accelerometer_noise_density: %s\n",
                 Number(imu.noise.accel_noise_density).c_str());
    std::fprintf(f.get(), "  accelerometer_random_walk: %s\n",
                 Number(imu.noise.accel_random_walk).c_str());
  }
  FinishWriting(std::move(f), path);
}

void WriteEurocCameraYaml(const std::string& path, const CameraCalibration& calibration,
                          const std::string& comment) {
  const factors::Camera& camera = calibration.camera;
  const std::vector<double>& p = camera.params();
  std::string distortion_model = "radial-tangential";
  std::vector<double> coefficients(4, 0.0);
  if (camera.model_type() != CameraModelType::kPinhole) {
    coefficients.assign(p.begin() + 4, p.end());
    if (camera.model_type() == CameraModelType::kEquidistant) distortion_model = "equidistant";
    if (camera.model_type() == CameraModelType::kRational) distortion_model = "rational_polynomial";
  }
  File f = OpenForWriting(path);
  std::fprintf(f.get(), "%%YAML:1.0\n# General sensor definitions.\nsensor_type: camera\n");
  std::fprintf(f.get(), "comment: %s\n\n", Quoted(comment).c_str());
  std::fprintf(f.get(), "# Sensor extrinsics wrt. the body-frame.\nT_BS:\n  cols: 4\n  rows: 4\n");
  std::fprintf(f.get(), "  data: %s\n\n", MatrixList(calibration.body_from_cam).c_str());
  std::fprintf(f.get(), "# Camera specific definitions.\nrate_hz: %s\n",
               Number(calibration.rate_hz).c_str());
  std::fprintf(f.get(), "resolution: [%d, %d]\ncamera_model: pinhole\n", camera.width(),
               camera.height());
  std::fprintf(f.get(), "intrinsics: %s #fu, fv, cu, cv\n", List(p.data(), 4).c_str());
  std::fprintf(f.get(), "distortion_model: %s\n", distortion_model.c_str());
  std::fprintf(f.get(), "distortion_coefficients: %s\n",
               List(coefficients.data(), coefficients.size()).c_str());
  FinishWriting(std::move(f), path);
}

void WriteEurocImuYaml(const std::string& path, const ImuCalibration& imu,
                       const std::string& comment) {
  File f = OpenForWriting(path);
  std::fprintf(f.get(), "%%YAML:1.0\nsensor_type: imu\ncomment: %s\n\n", Quoted(comment).c_str());
  std::fprintf(f.get(), "# Sensor extrinsics wrt. the body-frame.\nT_BS:\n  cols: 4\n  rows: 4\n");
  std::fprintf(f.get(), "  data: %s\n", MatrixList(imu.body_from_imu).c_str());
  std::fprintf(f.get(), "rate_hz: %s\n\n", Number(imu.rate_hz).c_str());
  std::fprintf(f.get(), "# inertial sensor noise model parameters (static)\n");
  std::fprintf(f.get(), "gyroscope_noise_density: %s     # [ rad / s / sqrt(Hz) ]\n",
               Number(imu.noise.gyro_noise_density).c_str());
  std::fprintf(f.get(), "gyroscope_random_walk: %s       # [ rad / s^2 / sqrt(Hz) ]\n",
               Number(imu.noise.gyro_random_walk).c_str());
  std::fprintf(f.get(), "accelerometer_noise_density: %s  # [ m / s^2 / sqrt(Hz) ]\n",
               Number(imu.noise.accel_noise_density).c_str());
  std::fprintf(f.get(), "accelerometer_random_walk: %s    # [ m / s^3 / sqrt(Hz) ]\n",
               Number(imu.noise.accel_random_walk).c_str());
  FinishWriting(std::move(f), path);
}

}  // namespace cairn::io
