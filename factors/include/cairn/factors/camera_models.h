// Camera projection models (COLMAP-style static model structs, templated for autodiff).
//
// Frames and units: a point in the camera frame, point_in_cam = [x, y, z] in metres, z along the
// optical axis; pixel coordinates uv in pixels with the origin at the centre of the top-left pixel.
//
// Every model struct provides
//   kType, kName, kNumParams, kParamsInfo          model identity and parameter layout
//   template <T> bool Project(params, point, uv)   uv from a camera-frame point; false outside the
//                                                  model's domain (behind the camera, z <=
//                                                  kMinDepth)
//   bool ProjectWithJacobian(params, point, uv, d_uv_d_point, d_uv_d_params)
//                                                  analytic twin (row-major 2x3 and 2xkNumParams;
//                                                  either Jacobian may be nullptr)
//   bool Unproject(params, uv, bearing)            unit bearing vector; iterative where needed
//   std::string CheckParams(params)                "" or a message naming the bad parameter
// The runtime class Camera (camera.h) dispatches on kType.
#pragma once

#include <string>

#include <Eigen/Core>

namespace cairn::factors {

enum class CameraModelType { kPinhole, kRadialTangential, kEquidistant };

// Points closer than this to the camera plane (metres along z) are outside every model's domain.
inline constexpr double kMinDepth = 1e-6;

// Pinhole: u = fx x/z + cx, v = fy y/z + cy. Params [fx, fy, cx, cy].
struct PinholeModel {
  static constexpr CameraModelType kType = CameraModelType::kPinhole;
  static constexpr const char* kName = "pinhole";
  static constexpr int kNumParams = 4;
  static constexpr const char* kParamsInfo = "fx, fy, cx, cy";

  template <typename T>
  static bool Project(const T* params, const T* point, T* uv) {
    if (point[2] <= T(kMinDepth)) return false;
    const T inv_z = T(1) / point[2];
    uv[0] = params[0] * point[0] * inv_z + params[2];
    uv[1] = params[1] * point[1] * inv_z + params[3];
    return true;
  }

  static bool ProjectWithJacobian(const double* params, const double* point, double* uv,
                                  double* d_uv_d_point, double* d_uv_d_params) {
    if (point[2] <= kMinDepth) return false;
    const double inv_z = 1.0 / point[2];
    const double xn = point[0] * inv_z;
    const double yn = point[1] * inv_z;
    uv[0] = params[0] * xn + params[2];
    uv[1] = params[1] * yn + params[3];
    if (d_uv_d_point != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(d_uv_d_point);
      J << params[0] * inv_z, 0.0, -params[0] * xn * inv_z, 0.0, params[1] * inv_z,
          -params[1] * yn * inv_z;
    }
    if (d_uv_d_params != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 4, Eigen::RowMajor>> J(d_uv_d_params);
      J << xn, 0.0, 1.0, 0.0, 0.0, yn, 0.0, 1.0;
    }
    return true;
  }

  static bool Unproject(const double* params, const double* uv, double* bearing) {
    Eigen::Map<Eigen::Vector3d> b(bearing);
    b << (uv[0] - params[2]) / params[0], (uv[1] - params[3]) / params[1], 1.0;
    b.normalize();
    return true;
  }

  static std::string CheckParams(const double* params);
};

}  // namespace cairn::factors
