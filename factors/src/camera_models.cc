#include "cairn/factors/camera_models.h"

#include <algorithm>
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

bool BernsteinPositive(const double* b, int degree, int depth) {
  const int n = degree;
  if (!(b[0] > 0.0) || !(b[n] > 0.0)) return false;  // b[0], b[n] are p(0), p(1)
  bool all_positive = true;
  for (int i = 1; i < n; ++i) all_positive = all_positive && b[i] > 0.0;
  if (all_positive) return true;
  if (depth <= 0) return false;
  // de Casteljau subdivision at u = 1/2.
  constexpr int kMaxDegree = 8;
  double left[kMaxDegree + 1];
  double right[kMaxDegree + 1];
  double work[kMaxDegree + 1];
  for (int i = 0; i <= n; ++i) work[i] = b[i];
  for (int level = 0; level <= n; ++level) {
    left[level] = work[0];
    right[n - level] = work[n - level];
    for (int i = 0; i < n - level; ++i) work[i] = 0.5 * (work[i] + work[i + 1]);
  }
  return BernsteinPositive(left, n, depth - 1) && BernsteinPositive(right, n, depth - 1);
}

bool PolynomialPositiveUpTo(const double* c, int degree, double s_max) {
  constexpr int kMaxDegree = 8;
  // a_i = c_i s_max^i is the polynomial in u = s / s_max on [0, 1]; its Bernstein coefficients
  // are b_j = sum_{i <= j} C(j, i) / C(n, i) a_i.
  double a[kMaxDegree + 1];
  double power = 1.0;
  for (int i = 0; i <= degree; ++i) {
    a[i] = c[i] * power;
    power *= s_max;
  }
  double b[kMaxDegree + 1];
  for (int j = 0; j <= degree; ++j) {
    double sum = 0.0;
    double ratio = 1.0;  // C(j, i) / C(n, i), from i = 0
    for (int i = 0; i <= j; ++i) {
      sum += ratio * a[i];
      ratio *= static_cast<double>(j - i) / static_cast<double>(degree - i);
    }
    b[j] = sum;
  }
  return BernsteinPositive(b, degree, 24);
}

bool BrownConradyMonotonicUpTo(const double* k, double r2) {
  if (!(r2 >= 0.0)) return false;
  if (r2 == 0.0) return true;
  // num = 1 + k1 s + k2 s^2 + k3 s^3, den = 1 + k4 s + k5 s^2 + k6 s^3, and the monotonicity
  // polynomial P = (1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3) den - 2 s num (k4 + 2 k5 s + 3 k6 s^2).
  const double num[4] = {1.0, k[0], k[1], k[2]};
  const double den[4] = {1.0, k[3], k[4], k[5]};
  const double d_num[4] = {1.0, 3.0 * k[0], 5.0 * k[1], 7.0 * k[2]};
  const double d_den[3] = {k[3], 2.0 * k[4], 3.0 * k[5]};
  const bool rational = k[3] != 0.0 || k[4] != 0.0 || k[5] != 0.0;
  if (!rational) return PolynomialPositiveUpTo(d_num, 3, r2);
  // The denominator at r2 in the Horner form of BrownConradyModel::Radial, so that the sign at the
  // domain's edge (a pole) is the one Project sees, then on the whole interval.
  if (!(1.0 + r2 * (k[3] + r2 * (k[4] + r2 * k[5])) > 0.0)) return false;
  if (!PolynomialPositiveUpTo(den, 3, r2)) return false;
  double P[7] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) P[i + j] += d_num[i] * den[j];
    for (int j = 0; j < 3; ++j) P[i + j + 1] -= 2.0 * num[i] * d_den[j];
  }
  return PolynomialPositiveUpTo(P, 6, r2);
}

}  // namespace internal

// ---- Pinhole
// -------------------------------------------------------------------------------------

std::string PinholeModel::CheckParams(const double* params) {
  static constexpr const char* kNames[] = {"fx", "fy", "cx", "cy"};
  return CheckIntrinsics(params, kNumParams, kNames);
}

// ---- Brown-Conrady (radtan, radtan5, rational)
// -----------------------------------------------------------

namespace {

// d radial / ds at s = r2, given radial(r2).
template <int N>
double RadialSlope(const double* params, double r2, double radial) {
  const double k1 = params[4];
  const double k2 = params[5];
  if constexpr (N == 4) {
    (void)radial;
    return k1 + 2.0 * k2 * r2;
  } else {
    const double d_num = k1 + r2 * (2.0 * k2 + 3.0 * params[8] * r2);
    if constexpr (N == 5) {
      (void)radial;
      return d_num;
    } else {
      const double den = 1.0 + r2 * (params[9] + r2 * (params[10] + r2 * params[11]));
      const double d_den = params[9] + r2 * (2.0 * params[10] + 3.0 * params[11] * r2);
      return (d_num - radial * d_den) / den;
    }
  }
}

}  // namespace

template <int N>
void BrownConradyModel<N>::Distort(const double* params, double x, double y, double* xd, double* yd,
                                   double* d_xd_d_xy) {
  const double p1 = params[6];
  const double p2 = params[7];
  const double r2 = x * x + y * y;
  const double radial = Radial(params, r2);
  *xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  *yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  if (d_xd_d_xy != nullptr) {
    // d radial / d(x, y) = 2 (d radial / ds) (x, y).
    const double d_radial = 2.0 * RadialSlope<N>(params, r2, radial);
    d_xd_d_xy[0] = radial + d_radial * x * x + 2.0 * p1 * y + 6.0 * p2 * x;
    d_xd_d_xy[1] = d_radial * x * y + 2.0 * p1 * x + 2.0 * p2 * y;
    d_xd_d_xy[2] = d_xd_d_xy[1];
    d_xd_d_xy[3] = radial + d_radial * y * y + 6.0 * p1 * y + 2.0 * p2 * x;
  }
}

template <int N>
bool BrownConradyModel<N>::ProjectWithJacobian(const double* params, const double* point,
                                               double* uv, double* d_uv_d_point,
                                               double* d_uv_d_params) {
  if (point[2] <= kMinDepth) return false;
  const double inv_z = 1.0 / point[2];
  const double x = point[0] * inv_z;
  const double y = point[1] * inv_z;
  const double r2 = x * x + y * y;
  if (!IsValidRadius(params, r2)) return false;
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
    const double fxx = fx * x;
    const double fyy = fy * y;
    J.template leftCols<8>() << xd, 0.0, 1.0, 0.0, fxx * r2, fxx * r2 * r2, fx * two_xy,
        fx * (r2 + 2.0 * x * x), 0.0, yd, 0.0, 1.0, fyy * r2, fyy * r2 * r2,
        fy * (r2 + 2.0 * y * y), fy * two_xy;
    if constexpr (N >= 5) {
      const double r6 = r2 * r2 * r2;
      J(0, 8) = fxx * r6;
      J(1, 8) = fyy * r6;
    }
    if constexpr (N == 8) {
      // radial = num / den: d radial / d k_i = s^i / den (i = 1..3), -radial s^(i-3) / den
      // (i = 4..6).
      const double inv_den = 1.0 / (1.0 + r2 * (params[9] + r2 * (params[10] + r2 * params[11])));
      const double radial = Radial(params, r2);
      J.col(4) *= inv_den;
      J.col(5) *= inv_den;
      J.col(8) *= inv_den;
      double s_power = r2;
      for (int i = 0; i < 3; ++i) {
        const double d_radial = -radial * s_power * inv_den;
        J(0, 9 + i) = fxx * d_radial;
        J(1, 9 + i) = fyy * d_radial;
        s_power *= r2;
      }
    }
  }
  return true;
}

template <int N>
double BrownConradyModel<N>::UndistortRadius(const double* params, double r_d) {
  if (!(r_d > 0.0)) return 0.0;
  // f(r) = r radial(r^2) - r_d, strictly increasing on the domain, f(0) = -r_d < 0. Bracket the
  // root: double hi until f(hi) >= 0, or find where the domain ends.
  const auto f = [&](double radius) { return radius * Radial(params, radius * radius) - r_d; };
  // The domain test, with radtan's closed-form bound computed once.
  [[maybe_unused]] double r2_max = 0.0;
  if constexpr (N == 4) r2_max = internal::RadialTangentialMaxRadiusSquared(params[4], params[5]);
  const auto in_domain = [&](double radius) {
    if constexpr (N == 4) {
      return radius * radius < r2_max;
    } else {
      return IsValidRadius(params, radius * radius);
    }
  };
  double lo = 0.0;
  double hi = r_d;
  bool bracketed = false;
  for (int doubling = 0; doubling < 64 && !bracketed; ++doubling) {
    if (!in_domain(hi)) {
      // The domain ends in (lo, hi): bisect on validity to its edge, then test the edge.
      double valid = lo;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (valid + hi);
        (in_domain(mid) ? valid : hi) = mid;
      }
      if (!(f(valid) >= 0.0)) return valid;  // r_d beyond the largest distorted radius
      hi = valid;
      bracketed = true;
    } else if (f(hi) >= 0.0) {
      bracketed = true;
    } else {
      lo = hi;
      hi *= 2.0;
    }
  }
  if (!bracketed) return lo;
  // Newton steps, safeguarded by bisection inside [lo, hi]. This stage only starts the full
  // iterations of Unproject, which test the convergence: a bracket narrowed to rounding ends it.
  const double tolerance = kTolerance * (1.0 + r_d);
  double radius = lo > 0.0 ? lo : hi;
  for (int iteration = 0; iteration < 200; ++iteration) {
    const double s = radius * radius;
    const double radial = Radial(params, s);
    const double value = radius * radial - r_d;
    if (std::abs(value) < tolerance || !(hi - lo > 1e-15 * hi)) break;
    (value < 0.0 ? lo : hi) = radius;
    // d(r radial)/dr = radial + 2 s d radial/ds.
    const double slope = radial + 2.0 * s * RadialSlope<N>(params, s, radial);
    double next = radius - value / slope;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    radius = next;
  }
  return radius;
}

template <int N>
bool BrownConradyModel<N>::Unproject(const double* params, const double* uv, double* bearing) {
  const double target_x = (uv[0] - params[2]) / params[0];
  const double target_y = (uv[1] - params[3]) / params[1];
  if (!std::isfinite(target_x) || !std::isfinite(target_y)) return false;
  // Radial stage: the start of the full Newton iterations (the domain's edge when r_d is beyond
  // the largest distorted radius: the tangential terms may still reach it from there).
  const double r_d = std::sqrt(target_x * target_x + target_y * target_y);
  const double r = UndistortRadius(params, r_d);
  const double scale = r_d > 0.0 ? r / r_d : 1.0;
  double x = target_x * scale;
  double y = target_y * scale;
  const double tolerance = kTolerance * (1.0 + r_d);
  double xd;
  double yd;
  double D[4];
  Distort(params, x, y, &xd, &yd, D);
  double ex = xd - target_x;
  double ey = yd - target_y;
  bool converged = false;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    if (std::abs(ex) < tolerance && std::abs(ey) < tolerance) {
      converged = true;
      break;
    }
    const double det = D[0] * D[3] - D[1] * D[2];
    if (!(std::abs(det) > 1e-12)) return false;
    const double dx = -(D[3] * ex - D[1] * ey) / det;
    const double dy = -(D[0] * ey - D[2] * ex) / det;
    // Damping: halve the step until the residual decreases.
    const double error = ex * ex + ey * ey;
    bool decreased = false;
    for (double step = 1.0; step > 1e-6 && !decreased; step *= 0.5) {
      const double x_try = x + step * dx;
      const double y_try = y + step * dy;
      double D_try[4];
      Distort(params, x_try, y_try, &xd, &yd, D_try);
      const double ex_try = xd - target_x;
      const double ey_try = yd - target_y;
      if (ex_try * ex_try + ey_try * ey_try < error) {
        x = x_try;
        y = y_try;
        ex = ex_try;
        ey = ey_try;
        std::copy(D_try, D_try + 4, D);
        decreased = true;
      }
    }
    if (!decreased) break;  // rounding floor: converged only if within tolerance (tested above)
  }
  if (!converged) converged = std::abs(ex) < tolerance && std::abs(ey) < tolerance;
  if (!converged || !IsValidRadius(params, x * x + y * y)) return false;
  Eigen::Map<Eigen::Vector3d> b(bearing);
  b << x, y, 1.0;
  b.normalize();
  return true;
}

template <int N>
std::string BrownConradyModel<N>::CheckParams(const double* params) {
  static constexpr const char* kNames[] = {"fx", "fy", "cx", "cy", "k1", "k2",
                                           "p1", "p2", "k3", "k4", "k5", "k6"};
  return CheckIntrinsics(params, kNumParams, kNames);
}

template struct BrownConradyModel<4>;
template struct BrownConradyModel<5>;
template struct BrownConradyModel<8>;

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
