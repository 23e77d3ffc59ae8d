// Camera projection models (COLMAP-style static model structs, templated for autodiff).
//
// Frames and units: a point in the camera frame, point_in_cam = [x, y, z] in metres, z along the
// optical axis; pixel coordinates uv in pixels with the origin at the centre of the top-left pixel.
//
// Every model struct provides
//   kType, kName, kNumParams, kParamsInfo          model identity and parameter layout
//   template <T> bool Project(params, point, uv)   uv from a camera-frame point; false outside the
//                                                  model's domain (behind the camera, z <=
//                                                  kMinDepth; see each model for the rest)
//   bool ProjectWithJacobian(params, point, uv, d_uv_d_point, d_uv_d_params)
//                                                  analytic twin (row-major 2x3 and 2xkNumParams;
//                                                  either Jacobian may be nullptr)
//   bool Unproject(params, uv, bearing)            unit bearing vector; iterative where needed
//   std::string CheckParams(params)                "" or a message naming the bad parameter
// The runtime class Camera (camera.h) dispatches on kType.
//
// Domains. Project and ProjectWithJacobian return false (and leave uv unspecified) exactly when
// the point is outside the model's domain, the set on which its (radial) distortion is strictly
// monotonic, hence invertible (see each model); Unproject returns false when uv is not the image of
// a point of the domain (or its iteration does not converge). Whether uv lies inside the image
// rectangle is a separate question (Camera::IsInImage). The domain tests look at the scalar part
// only, so a ceres::Jet point is valid exactly when its double value is. Inside the domain Project
// never differentiates sqrt at 0 (the equidistant model switches to a Taylor series near the
// optical axis), so Jet derivatives are finite and exact everywhere in it.
#pragma once

#include <cmath>
#include <limits>
#include <string>

#include <ceres/jet.h>

#include <Eigen/Core>

namespace cairn::factors {

// Appended in the order the models were added (values are not stored anywhere; names are).
enum class CameraModelType {
  kPinhole,
  kRadialTangential,
  kEquidistant,
  kRadialTangentialK3,
  kRational
};

// Points closer than this to the camera plane (metres along z) are outside the domain of the
// pinhole and radial-tangential models; the equidistant model, which sees beyond 90 degrees,
// instead rejects points closer than this to the camera centre (|point| <= kMinDepth).
inline constexpr double kMinDepth = 1e-6;

namespace internal {

// The double value of a scalar or of a (possibly nested) ceres::Jet.
inline double ScalarPart(double x) { return x; }
template <typename T, int N>
double ScalarPart(const ceres::Jet<T, N>& x) {
  return ScalarPart(x.a);
}

// Radial-tangential domain: the smallest positive root s of 1 + 3 k1 s + 5 k2 s^2 (the derivative
// of r (1 + k1 r^2 + k2 r^4) with respect to r, as a function of s = r^2), or +infinity when the
// radial distortion is monotonic for every r.
inline double RadialTangentialMaxRadiusSquared(double k1, double k2) {
  const double disc = 9.0 * k1 * k1 - 20.0 * k2;
  if (disc < 0.0) return std::numeric_limits<double>::infinity();
  // Smallest positive root, in the cancellation-free form 2c / (-b + sqrt(b^2 - 4ac)).
  const double denom = -3.0 * k1 + std::sqrt(disc);
  if (!(denom > 0.0)) return std::numeric_limits<double>::infinity();
  return 2.0 / denom;
}

// True when p(u) = sum_i b[i] C(n,i) u^i (1-u)^(n-i) > 0 on [0, 1] (degree n <= 8), by Bernstein
// subdivision (exact up to rounding and a 2^-depth resolution, where it answers false). Slow path
// of EquidistantMonotonicUpTo and PolynomialPositiveUpTo.
bool BernsteinPositive(const double* b, int degree, int depth);
// The degree-4 case.
inline bool BernsteinPositive(const double* b, int depth) { return BernsteinPositive(b, 4, depth); }

// True when c[0] + c[1] s + ... + c[degree] s^degree > 0 for every s in [0, s_max] (degree <= 8,
// s_max >= 0 and finite; false when a scaled coefficient overflows).
bool PolynomialPositiveUpTo(const double* c, int degree, double s_max);

// Brown-Conrady domain (BrownConradyModel): true when, for the radial coefficients
// k = [k1, k2, k3, k4, k5, k6], den(s) = 1 + k4 s + k5 s^2 + k6 s^3 and P(s) of BrownConradyModel
// are positive on [0, r2].
bool BrownConradyMonotonicUpTo(const double* k, double r2);

// Equidistant domain: true when d theta_d / d theta = 1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3 + 9 k4 s^4
// (s = theta^2) is positive on [0, theta2], i.e. theta_d(theta) is strictly increasing there.
inline bool EquidistantMonotonicUpTo(const double* k, double theta2) {
  // Coefficients in u = s / theta2, then the Bernstein coefficients of the quartic on [0, 1].
  const double c1 = 3.0 * k[0] * theta2;
  const double c2 = 5.0 * k[1] * theta2 * theta2;
  const double c3 = 7.0 * k[2] * theta2 * theta2 * theta2;
  const double c4 = 9.0 * k[3] * theta2 * theta2 * theta2 * theta2;
  const double b[5] = {1.0, 1.0 + c1 / 4.0, 1.0 + c1 / 2.0 + c2 / 6.0,
                       1.0 + 0.75 * c1 + c2 / 2.0 + c3 / 4.0, 1.0 + c1 + c2 + c3 + c4};
  if (b[1] > 0.0 && b[2] > 0.0 && b[3] > 0.0 && b[4] > 0.0) return true;  // the usual case
  return BernsteinPositive(b, 24);
}

}  // namespace internal

// Pinhole: u = fx x/z + cx, v = fy y/z + cy. Params [fx, fy, cx, cy].
// Domain: z > kMinDepth.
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
    if (!b.allFinite()) return false;
    b.normalize();
    return true;
  }

  static std::string CheckParams(const double* params);
};

// Radial-tangential (Brown-Conrady) with OpenCV's coefficient order, in three sizes:
//   RadialTangentialModel, "radtan": [fx, fy, cx, cy, k1, k2, p1, p2] (EuRoC / Kalibr
//     "pinhole-radtan", OpenCV plumb_bob with k3 = 0);
//   RadialTangentialK3Model, "radtan5": [fx, fy, cx, cy, k1, k2, p1, p2, k3] (OpenCV's default 5
//     coefficients, ROS plumb_bob, TUM RGB-D fr1/fr2);
//   RationalModel, "rational": [fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6] (OpenCV
//     CALIB_RATIONAL_MODEL, ROS rational_polynomial).
// The params after (fx, fy, cx, cy) are OpenCV's distCoeffs vector of the same length.
//   x = X/Z, y = Y/Z, s = r^2 = x^2 + y^2
//   radial = num(s) / den(s) = (1 + k1 s + k2 s^2 + k3 s^3) / (1 + k4 s + k5 s^2 + k6 s^3)
//            (k3 = 0 for radtan, k4 = k5 = k6 = 0 for radtan and radtan5)
//   x_d = x radial + 2 p1 x y + p2 (s + 2 x^2)
//   y_d = y radial + p1 (s + 2 y^2) + 2 p2 x y
//   u = fx x_d + cx,  v = fy y_d + cy
// Domain: Z > kMinDepth and the radial part r radial(r^2) strictly increasing on [0, r], with
// the denominator positive there (rational). d(r radial)/dr = P(s) / den(s)^2 with
//   P(s) = (1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3) den(s) - 2 s num(s) (k4 + 2 k5 s + 3 k6 s^2),
// so the test is P > 0 (and den > 0) on [0, r^2]: for radtan the closed form r^2 < r2_max, the
// smallest positive root of 1 + 3 k1 s + 5 k2 s^2 (+infinity when there is none, as for EuRoC);
// for radtan5 and rational Bernstein bounds of P and den on [0, r^2] (as the equidistant model).
// The tangential terms are assumed small and do not enter the domain test.
// Unproject: first the radial part alone, |(x_d, y_d)| = r radial(r^2), by Newton steps
// safeguarded by bisection inside a bracket [lo, hi] of the domain (hi doubled from |(x_d, y_d)|
// until it passes the target or leaves the domain; beyond the largest distorted radius the start
// is the domain's edge); then damped Newton on the full 2x2 distortion from that start, at most
// kMaxIterations, converged when the residual is below kTolerance (1 + |(x_d, y_d)|) (normalised
// units). False when it does not converge or the result is outside the domain: pixels past the
// fold of a strongly barrel-distorted lens, or where large tangential terms fold the 2x2 map.
template <int kNumCoefficients>
struct BrownConradyModel {
  static_assert(kNumCoefficients == 4 || kNumCoefficients == 5 || kNumCoefficients == 8,
                "Brown-Conrady models have 4, 5 or 8 coefficients");
  static constexpr CameraModelType kType =
      kNumCoefficients == 4   ? CameraModelType::kRadialTangential
      : kNumCoefficients == 5 ? CameraModelType::kRadialTangentialK3
                              : CameraModelType::kRational;
  static constexpr const char* kName = kNumCoefficients == 4   ? "radtan"
                                       : kNumCoefficients == 5 ? "radtan5"
                                                               : "rational";
  static constexpr int kNumParams = 4 + kNumCoefficients;
  static constexpr const char* kParamsInfo =
      kNumCoefficients == 4   ? "fx, fy, cx, cy, k1, k2, p1, p2"
      : kNumCoefficients == 5 ? "fx, fy, cx, cy, k1, k2, p1, p2, k3"
                              : "fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6";
  static constexpr int kMaxIterations = 30;
  static constexpr double kTolerance = 1e-13;

  // True when s = r^2 = `r2` lies in the radial domain (double or Jet; only the scalar parts of
  // the coefficients are read).
  template <typename T>
  static bool IsValidRadius(const T* params, double r2) {
    if constexpr (kNumCoefficients == 4) {
      return r2 < internal::RadialTangentialMaxRadiusSquared(internal::ScalarPart(params[4]),
                                                             internal::ScalarPart(params[5]));
    } else {
      // [k1, k2, k3, k4, k5, k6], zeros for the coefficients the model lacks.
      double k[6] = {};
      k[0] = internal::ScalarPart(params[4]);
      k[1] = internal::ScalarPart(params[5]);
      k[2] = internal::ScalarPart(params[8]);
      if constexpr (kNumCoefficients == 8) {
        for (int i = 0; i < 3; ++i) k[3 + i] = internal::ScalarPart(params[9 + i]);
      }
      return internal::BrownConradyMonotonicUpTo(k, r2);
    }
  }

  // radial(s) of the header comment.
  template <typename T>
  static T Radial(const T* params, const T& r2) {
    if constexpr (kNumCoefficients == 4) {
      return T(1) + r2 * (params[4] + r2 * params[5]);
    } else if constexpr (kNumCoefficients == 5) {
      return T(1) + r2 * (params[4] + r2 * (params[5] + r2 * params[8]));
    } else {
      return (T(1) + r2 * (params[4] + r2 * (params[5] + r2 * params[8]))) /
             (T(1) + r2 * (params[9] + r2 * (params[10] + r2 * params[11])));
    }
  }

  template <typename T>
  static bool Project(const T* params, const T* point, T* uv) {
    if (point[2] <= T(kMinDepth)) return false;
    const T inv_z = T(1) / point[2];
    const T x = point[0] * inv_z;
    const T y = point[1] * inv_z;
    const T r2 = x * x + y * y;
    if (!IsValidRadius(params, internal::ScalarPart(r2))) return false;
    const T& p1 = params[6];
    const T& p2 = params[7];
    const T radial = Radial(params, r2);
    const T two_xy = T(2) * x * y;
    const T xd = x * radial + p1 * two_xy + p2 * (r2 + T(2) * x * x);
    const T yd = y * radial + p1 * (r2 + T(2) * y * y) + p2 * two_xy;
    uv[0] = params[0] * xd + params[2];
    uv[1] = params[1] * yd + params[3];
    return true;
  }

  static bool ProjectWithJacobian(const double* params, const double* point, double* uv,
                                  double* d_uv_d_point, double* d_uv_d_params);
  static bool Unproject(const double* params, const double* uv, double* bearing);
  static std::string CheckParams(const double* params);

  // The distortion on normalised coordinates, (x, y) -> (x_d, y_d), with its 2x2 Jacobian
  // (row-major, may be nullptr). Exposed for Unproject and the tests.
  static void Distort(const double* params, double x, double y, double* xd, double* yd,
                      double* d_xd_d_xy);

  // The radial stage of Unproject: r in the domain with r radial(r^2) = r_d, to rounding; where
  // r_d is beyond the largest distorted radius of the domain, the radius of its edge (0 for
  // r_d <= 0 or NaN).
  static double UndistortRadius(const double* params, double r_d);
};

using RadialTangentialModel = BrownConradyModel<4>;
using RadialTangentialK3Model = BrownConradyModel<5>;
using RationalModel = BrownConradyModel<8>;

extern template struct BrownConradyModel<4>;
extern template struct BrownConradyModel<5>;
extern template struct BrownConradyModel<8>;

// Equidistant (Kannala-Brandt, 4 coefficients): TUM-VI / Kalibr "pinhole-equi" / OpenCV fisheye.
// Params [fx, fy, cx, cy, k1, k2, k3, k4].
//   r = sqrt(X^2 + Y^2), theta = atan2(r, Z) (angle from the optical axis, in [0, pi])
//   theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)
//   u = fx theta_d X / r + cx,  v = fy theta_d Y / r + cy   (at r = 0: u = cx, v = cy)
//
// Domain: |point| > kMinDepth, theta <= kMaxTheta = 3 pi / 4 (a 270 degree field of view), and
// theta_d strictly increasing on [0, theta], i.e.
//   1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3 + 9 k4 s^4 > 0 for every s in [0, theta^2]
// (checked on the whole interval, by Bernstein bounds, not only at theta). Points with Z <= 0 are
// therefore valid: fisheye lenses such as TUM-VI's see 195 degrees, and the corners of its
// 512 x 512 image are 116 degrees off the axis. The cap keeps points behind the camera at least 45
// degrees away from the direction -Z, where X / r is undefined.
//
// Near the axis (r^2 < kAxisTaylorThreshold Z^2, Z > 0), theta / r and theta^2 come from their
// Taylor series in t^2 = r^2 / Z^2, so no sqrt(0) is taken and Jet derivatives are exact.
//
// Unproject: Newton iterations on theta_d(theta) = |m|, m = ((u - cx) / fx, (v - cy) / fy),
// started at theta = |m|, at most kMaxIterations, converged when |theta_d(theta) - |m|| <
// kTolerance; then bearing = (sin(theta) m / |m|, cos(theta)). False when it does not converge or
// theta is outside the domain.
struct EquidistantModel {
  static constexpr CameraModelType kType = CameraModelType::kEquidistant;
  static constexpr const char* kName = "equidistant";
  static constexpr int kNumParams = 8;
  static constexpr const char* kParamsInfo = "fx, fy, cx, cy, k1, k2, k3, k4";
  static constexpr double kMaxTheta = 2.356194490192344929;  // 3 pi / 4
  static constexpr double kAxisTaylorThreshold = 1e-8;       // on r^2 / Z^2
  static constexpr int kMaxIterations = 30;
  static constexpr double kTolerance = 1e-13;

  // True when theta^2 = `theta2` lies in the domain for these parameters (double or Jet; only the
  // scalar parts of k1..k4 are read).
  template <typename T>
  static bool IsValidTheta(const T* params, double theta2) {
    if (!(theta2 <= kMaxTheta * kMaxTheta)) return false;
    const double k[4] = {internal::ScalarPart(params[4]), internal::ScalarPart(params[5]),
                         internal::ScalarPart(params[6]), internal::ScalarPart(params[7])};
    return internal::EquidistantMonotonicUpTo(k, theta2);
  }

  template <typename T>
  static bool Project(const T* params, const T* point, T* uv) {
    using std::atan2;
    using std::sqrt;
    const T r2 = point[0] * point[0] + point[1] * point[1];
    const double r2_s = internal::ScalarPart(r2);
    const double z_s = internal::ScalarPart(point[2]);
    if (!(r2_s + z_s * z_s > kMinDepth * kMinDepth)) return false;
    T theta2;
    T theta_over_r;
    if (z_s > 0.0 && r2_s < kAxisTaylorThreshold * z_s * z_s) {
      // atan(t) / t = 1 - t^2/3 + t^4/5 - ..., theta^2 = t^2 (1 - 2 t^2 / 3 + ...), t = r / Z.
      const T t2 = r2 / (point[2] * point[2]);
      theta2 = t2 * (T(1) - t2 * T(2.0 / 3.0));
      if (!IsValidTheta(params, internal::ScalarPart(theta2))) return false;
      theta_over_r = (T(1) - t2 * (T(1.0 / 3.0) - t2 * T(0.2))) / point[2];
    } else {
      const T r = sqrt(r2);  // r > 0 here whenever the point is in the domain
      const T theta = atan2(r, point[2]);
      theta2 = theta * theta;
      if (!IsValidTheta(params, internal::ScalarPart(theta2))) return false;
      theta_over_r = theta / r;
    }
    const T poly =
        T(1) +
        theta2 * (params[4] + theta2 * (params[5] + theta2 * (params[6] + theta2 * params[7])));
    const T scale = theta_over_r * poly;  // theta_d / r
    uv[0] = params[0] * scale * point[0] + params[2];
    uv[1] = params[1] * scale * point[1] + params[3];
    return true;
  }

  static bool ProjectWithJacobian(const double* params, const double* point, double* uv,
                                  double* d_uv_d_point, double* d_uv_d_params);
  static bool Unproject(const double* params, const double* uv, double* bearing);
  static std::string CheckParams(const double* params);
};

}  // namespace cairn::factors
