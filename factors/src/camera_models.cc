#include "cairn/factors/camera_models.h"

#include <cmath>
#include <iomanip>
#include <sstream>

namespace cairn::factors {
namespace {

std::string FormatValue(double value) {
  std::ostringstream out;
  out << std::setprecision(10) << value;
  return out.str();
}

// "" when value is positive and finite, else a message naming it.
std::string CheckPositive(const char* name, double value) {
  if (std::isfinite(value) && value > 0.0) return {};
  return std::string(name) + " must be positive and finite, got " + FormatValue(value);
}

std::string CheckFinite(const char* name, double value) {
  if (std::isfinite(value)) return {};
  return std::string(name) + " must be finite, got " + FormatValue(value);
}

// Checks [fx, fy, cx, cy] followed by finite coefficients named in `names`.
std::string CheckIntrinsics(const double* params, int num_params, const char* const* names) {
  for (int i = 0; i < num_params; ++i) {
    std::string message =
        i < 2 ? CheckPositive(names[i], params[i]) : CheckFinite(names[i], params[i]);
    if (!message.empty()) return message;
  }
  return {};
}

}  // namespace

namespace internal {

bool BernsteinPositive(const double* b, int depth) {
  if (!(b[0] > 0.0) || !(b[4] > 0.0)) return false;  // the end values are exact
  if (b[1] > 0.0 && b[2] > 0.0 && b[3] > 0.0) return true;
  if (depth <= 0) return false;
  // de Casteljau subdivision at u = 1/2.
  double left[5];
  double right[5];
  double work[5] = {b[0], b[1], b[2], b[3], b[4]};
  for (int level = 0; level < 5; ++level) {
    left[level] = work[0];
    right[4 - level] = work[4 - level];
    for (int i = 0; i < 4 - level; ++i) work[i] = 0.5 * (work[i] + work[i + 1]);
  }
  return BernsteinPositive(left, depth - 1) && BernsteinPositive(right, depth - 1);
}

}  // namespace internal

// ---- Pinhole
// -------------------------------------------------------------------------------------

std::string PinholeModel::CheckParams(const double* params) {
  static constexpr const char* kNames[] = {"fx", "fy", "cx", "cy"};
  return CheckIntrinsics(params, kNumParams, kNames);
}

// ---- Radial-tangential
// ---------------------------------------------------------------------------

void RadialTangentialModel::Distort(const double* params, double x, double y, double* xd,
                                    double* yd, double* d_xd_d_xy) {
  const double k1 = params[4];
  const double k2 = params[5];
  const double p1 = params[6];
  const double p2 = params[7];
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * k2);
  *xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  *yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  if (d_xd_d_xy != nullptr) {
    // d radial / d(x, y) = 2 (k1 + 2 k2 r^2) (x, y).
    const double d_radial = 2.0 * (k1 + 2.0 * k2 * r2);
    d_xd_d_xy[0] = radial + d_radial * x * x + 2.0 * p1 * y + 6.0 * p2 * x;
    d_xd_d_xy[1] = d_radial * x * y + 2.0 * p1 * x + 2.0 * p2 * y;
    d_xd_d_xy[2] = d_xd_d_xy[1];
    d_xd_d_xy[3] = radial + d_radial * y * y + 6.0 * p1 * y + 2.0 * p2 * x;
  }
}

bool RadialTangentialModel::ProjectWithJacobian(const double* params, const double* point,
                                                double* uv, double* d_uv_d_point,
                                                double* d_uv_d_params) {
  if (point[2] <= kMinDepth) return false;
  const double inv_z = 1.0 / point[2];
  const double x = point[0] * inv_z;
  const double y = point[1] * inv_z;
  const double r2 = x * x + y * y;
  if (!(r2 < internal::RadialTangentialMaxRadiusSquared(params[4], params[5]))) return false;
  const double fx = params[0];
  const double fy = params[1];
  double xd;
  double yd;
  double D[4];
  Distort(params, x, y, &xd, &yd, d_uv_d_point != nullptr ? D : nullptr);
  uv[0] = fx * xd + params[2];
  uv[1] = fy * yd + params[3];
  if (d_uv_d_point != nullptr) {
    // d(x, y)/d point = [1/Z, 0, -x/Z; 0, 1/Z, -y/Z].
    double* J = d_uv_d_point;
    J[0] = fx * D[0] * inv_z;
    J[1] = fx * D[1] * inv_z;
    J[2] = -fx * (D[0] * x + D[1] * y) * inv_z;
    J[3] = fy * D[2] * inv_z;
    J[4] = fy * D[3] * inv_z;
    J[5] = -fy * (D[2] * x + D[3] * y) * inv_z;
  }
  if (d_uv_d_params != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, kNumParams, Eigen::RowMajor>> J(d_uv_d_params);
    const double two_xy = 2.0 * x * y;
    J << xd, 0.0, 1.0, 0.0, fx * x * r2, fx * x * r2 * r2, fx * two_xy, fx * (r2 + 2.0 * x * x),
        0.0, yd, 0.0, 1.0, fy * y * r2, fy * y * r2 * r2, fy * (r2 + 2.0 * y * y), fy * two_xy;
  }
  return true;
}

bool RadialTangentialModel::Unproject(const double* params, const double* uv, double* bearing) {
  const double target_x = (uv[0] - params[2]) / params[0];
  const double target_y = (uv[1] - params[3]) / params[1];
  if (!std::isfinite(target_x) || !std::isfinite(target_y)) return false;
  const double r2_max = internal::RadialTangentialMaxRadiusSquared(params[4], params[5]);
  double x = target_x;
  double y = target_y;
  bool converged = false;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    double xd;
    double yd;
    double D[4];
    Distort(params, x, y, &xd, &yd, D);
    const double ex = xd - target_x;
    const double ey = yd - target_y;
    if (std::abs(ex) < kTolerance && std::abs(ey) < kTolerance) {
      converged = true;
      break;
    }
    const double det = D[0] * D[3] - D[1] * D[2];
    if (!(std::abs(det) > 1e-12)) return false;
    x -= (D[3] * ex - D[1] * ey) / det;
    y -= (D[0] * ey - D[2] * ex) / det;
    if (!std::isfinite(x) || !std::isfinite(y)) return false;
  }
  if (!converged || !(x * x + y * y < r2_max)) return false;
  Eigen::Map<Eigen::Vector3d> b(bearing);
  b << x, y, 1.0;
  b.normalize();
  return true;
}

std::string RadialTangentialModel::CheckParams(const double* params) {
  static constexpr const char* kNames[] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2"};
  return CheckIntrinsics(params, kNumParams, kNames);
}

// ---- Equidistant
// ---------------------------------------------------------------------------------

bool EquidistantModel::ProjectWithJacobian(const double* params, const double* point, double* uv,
                                           double* d_uv_d_point, double* d_uv_d_params) {
  const double X = point[0];
  const double Y = point[1];
  const double Z = point[2];
  const double r2 = X * X + Y * Y;
  const double rho2 = r2 + Z * Z;
  if (!(rho2 > kMinDepth * kMinDepth)) return false;
  const double k1 = params[4];
  const double k2 = params[5];
  const double k3 = params[6];
  const double k4 = params[7];
  double theta2;
  double theta_over_r;
  // scale = theta_d / r as a function of (r^2, Z), and its partial derivatives.
  double scale;
  double d_scale_d_r2 = 0.0;
  double d_scale_d_z = 0.0;
  const bool need_point_jacobian = d_uv_d_point != nullptr;
  if (Z > 0.0 && r2 < kAxisTaylorThreshold * Z * Z) {
    const double t2 = r2 / (Z * Z);
    theta2 = t2 * (1.0 - t2 * (2.0 / 3.0));
    if (!IsValidTheta(params, theta2)) return false;
    theta_over_r = (1.0 - t2 * (1.0 / 3.0 - t2 * 0.2)) / Z;
    const double poly = 1.0 + theta2 * (k1 + theta2 * (k2 + theta2 * (k3 + theta2 * k4)));
    scale = theta_over_r * poly;
    if (need_point_jacobian) {
      // scale = (1 + (k1 - 1/3) t^2) / Z + O(t^4) / Z.
      d_scale_d_r2 = (k1 - 1.0 / 3.0) / (Z * Z * Z);
      d_scale_d_z = -(1.0 + 3.0 * (k1 - 1.0 / 3.0) * t2) / (Z * Z);
    }
  } else {
    const double r = std::sqrt(r2);
    const double theta = std::atan2(r, Z);
    theta2 = theta * theta;
    if (!IsValidTheta(params, theta2)) return false;
    theta_over_r = theta / r;
    const double poly = 1.0 + theta2 * (k1 + theta2 * (k2 + theta2 * (k3 + theta2 * k4)));
    scale = theta_over_r * poly;
    if (need_point_jacobian) {
      // d theta_d / d theta, d theta / dr = Z / rho^2, d theta / dZ = -r / rho^2.
      const double d_theta_d =
          1.0 + theta2 * (3.0 * k1 + theta2 * (5.0 * k2 + theta2 * (7.0 * k3 + theta2 * 9.0 * k4)));
      const double d_scale_d_r = (d_theta_d * Z / rho2 - scale) / r;
      d_scale_d_r2 = d_scale_d_r / (2.0 * r);
      d_scale_d_z = -d_theta_d / rho2;
    }
  }
  const double fx = params[0];
  const double fy = params[1];
  uv[0] = fx * scale * X + params[2];
  uv[1] = fy * scale * Y + params[3];
  if (need_point_jacobian) {
    double* J = d_uv_d_point;
    const double two_d_r2 = 2.0 * d_scale_d_r2;
    J[0] = fx * (scale + two_d_r2 * X * X);
    J[1] = fx * two_d_r2 * X * Y;
    J[2] = fx * d_scale_d_z * X;
    J[3] = fy * two_d_r2 * X * Y;
    J[4] = fy * (scale + two_d_r2 * Y * Y);
    J[5] = fy * d_scale_d_z * Y;
  }
  if (d_uv_d_params != nullptr) {
    // d theta_d / d k_i = theta^(2i+1), so d(theta_d / r) / d k_i = (theta / r) theta^(2i).
    const double t2 = theta_over_r * theta2;
    const double t4 = t2 * theta2;
    const double t6 = t4 * theta2;
    const double t8 = t6 * theta2;
    const double ux = fx * X;
    const double vy = fy * Y;
    Eigen::Map<Eigen::Matrix<double, 2, kNumParams, Eigen::RowMajor>> J(d_uv_d_params);
    J << scale * X, 0.0, 1.0, 0.0, ux * t2, ux * t4, ux * t6, ux * t8,  //
        0.0, scale * Y, 0.0, 1.0, vy * t2, vy * t4, vy * t6, vy * t8;
  }
  return true;
}

bool EquidistantModel::Unproject(const double* params, const double* uv, double* bearing) {
  const double mx = (uv[0] - params[2]) / params[0];
  const double my = (uv[1] - params[3]) / params[1];
  if (!std::isfinite(mx) || !std::isfinite(my)) return false;
  const double theta_d = std::sqrt(mx * mx + my * my);
  Eigen::Map<Eigen::Vector3d> b(bearing);
  if (theta_d < 1e-10) {
    // theta = theta_d (1 + O(theta_d^2)): the pinhole bearing is exact in double here.
    b << mx, my, 1.0;
    b.normalize();
    return true;
  }
  const double k1 = params[4];
  const double k2 = params[5];
  const double k3 = params[6];
  const double k4 = params[7];
  double theta = theta_d;
  bool converged = false;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    const double theta2 = theta * theta;
    const double f =
        theta * (1.0 + theta2 * (k1 + theta2 * (k2 + theta2 * (k3 + theta2 * k4)))) - theta_d;
    if (std::abs(f) < kTolerance) {
      converged = true;
      break;
    }
    const double df =
        1.0 + theta2 * (3.0 * k1 + theta2 * (5.0 * k2 + theta2 * (7.0 * k3 + theta2 * 9.0 * k4)));
    if (!(std::abs(df) > 1e-12)) return false;
    theta -= f / df;
    if (!std::isfinite(theta)) return false;
  }
  if (!converged || !(theta > 0.0) || !IsValidTheta(params, theta * theta)) return false;
  const double s = std::sin(theta) / theta_d;
  b << s * mx, s * my, std::cos(theta);
  return true;
}

std::string EquidistantModel::CheckParams(const double* params) {
  static constexpr const char* kNames[] = {"fx", "fy", "cx", "cy", "k1", "k2", "k3", "k4"};
  return CheckIntrinsics(params, kNumParams, kNames);
}

}  // namespace cairn::factors
