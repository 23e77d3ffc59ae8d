#include "cairn/factors/snavely_reprojection_factor.h"

#include <cmath>
#include <stdexcept>

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Geometry>

namespace cairn::factors {
namespace {

void CheckObservation(const Eigen::Vector2d& uv_observed) {
  if (!uv_observed.allFinite()) throw std::invalid_argument("uv_observed must be finite");
}

}  // namespace

SnavelyReprojectionError::SnavelyReprojectionError(const Eigen::Vector2d& uv_observed)
    : uv_observed_(uv_observed) {
  CheckObservation(uv_observed);
}

std::unique_ptr<ceres::CostFunction> SnavelyReprojectionError::Create(
    const Eigen::Vector2d& uv_observed) {
  return std::make_unique<ceres::AutoDiffCostFunction<SnavelyReprojectionError, 2, 9, 3>>(
      new SnavelyReprojectionError(uv_observed));
}

SnavelyReprojectionCostFunction::SnavelyReprojectionCostFunction(const Eigen::Vector2d& uv_observed)
    : uv_observed_(uv_observed) {
  CheckObservation(uv_observed);
}

bool SnavelyReprojectionCostFunction::Evaluate(double const* const* parameters, double* residuals,
                                               double** jacobians) const {
  return Compute(parameters[0], parameters[1], uv_observed_, residuals,
                 jacobians == nullptr ? nullptr : jacobians[0],
                 jacobians == nullptr ? nullptr : jacobians[1]);
}

bool SnavelyReprojectionCostFunction::Compute(const double* cam, const double* X,
                                              const Eigen::Vector2d& uv_observed, double* residuals,
                                              double* d_r_d_camera, double* d_r_d_point) {
  const double w0 = cam[0], w1 = cam[1], w2 = cam[2];
  const double theta_sq = w0 * w0 + w1 * w1 + w2 * w2;
  // R = I + a W + b W^2,  Jl = I + b W + c W^2  (W = hat(w)).
  double a, b, c;
  if (theta_sq < 1e-4) {
    // Taylor series; the next terms are below 1e-16 relative.
    a = 1.0 - theta_sq / 6.0 * (1.0 - theta_sq / 20.0);
    b = 0.5 - theta_sq / 24.0 * (1.0 - theta_sq / 30.0);
    c = 1.0 / 6.0 - theta_sq / 120.0 * (1.0 - theta_sq / 42.0);
  } else {
    const double theta = std::sqrt(theta_sq);
    const double s = std::sin(theta), co = std::cos(theta);
    a = s / theta;
    b = (1.0 - co) / theta_sq;
    c = (theta - s) / (theta_sq * theta);
  }
  // w x X and w x (w x X).
  const double wx0 = w1 * X[2] - w2 * X[1];
  const double wx1 = w2 * X[0] - w0 * X[2];
  const double wx2 = w0 * X[1] - w1 * X[0];
  const double wwx0 = w1 * wx2 - w2 * wx1;
  const double wwx1 = w2 * wx0 - w0 * wx2;
  const double wwx2 = w0 * wx1 - w1 * wx0;
  const double RX0 = X[0] + a * wx0 + b * wwx0;
  const double RX1 = X[1] + a * wx1 + b * wwx1;
  const double RX2 = X[2] + a * wx2 + b * wwx2;
  const double P0 = RX0 + cam[3], P1 = RX1 + cam[4], P2 = RX2 + cam[5];
  if (!(std::abs(P2) >= kSnavelyMinAbsDepth)) return false;
  const double inv_z = 1.0 / P2;
  const double px = -P0 * inv_z, py = -P1 * inv_z;
  const double f = cam[6], k1 = cam[7], k2 = cam[8];
  const double n = px * px + py * py;
  const double d = 1.0 + n * (k1 + k2 * n);
  const double fd = f * d;
  residuals[0] = fd * px - uv_observed[0];
  residuals[1] = fd * py - uv_observed[1];
  if (!std::isfinite(residuals[0]) || !std::isfinite(residuals[1])) return false;
  if (d_r_d_camera == nullptr && d_r_d_point == nullptr) return true;

  // d r / d p = fd I + g p p^T with g = 2 f (k1 + 2 k2 n).
  const double g = 2.0 * f * (k1 + 2.0 * k2 * n);
  const double A00 = fd + g * px * px, A01 = g * px * py, A11 = fd + g * py * py;
  // d p / d P = -1/P.z [1 0 px; 0 1 py]; J_P = A * that.
  const double s = -inv_z;
  double JP[2][3];
  JP[0][0] = s * A00;
  JP[0][1] = s * A01;
  JP[0][2] = s * (A00 * px + A01 * py);
  JP[1][0] = s * A01;
  JP[1][1] = s * A11;
  JP[1][2] = s * (A01 * px + A11 * py);

  if (d_r_d_camera != nullptr) {
    double* J = d_r_d_camera;  // 2 x 9, row-major
    // M = -hat(RX) Jl,  Jl = I + b W + c W^2.
    Eigen::Matrix3d W;
    W << 0.0, -w2, w1, w2, 0.0, -w0, -w1, w0, 0.0;
    Eigen::Matrix3d Jl = Eigen::Matrix3d::Identity() + b * W + c * (W * W);
    Eigen::Matrix3d H;
    H << 0.0, RX2, -RX1, -RX2, 0.0, RX0, RX1, -RX0, 0.0;  // -hat(RX)
    const Eigen::Matrix3d M = H * Jl;
    for (int r = 0; r < 2; ++r) {
      for (int k = 0; k < 3; ++k) {
        J[9 * r + k] = JP[r][0] * M(0, k) + JP[r][1] * M(1, k) + JP[r][2] * M(2, k);
        J[9 * r + 3 + k] = JP[r][k];
      }
    }
    J[6] = d * px;
    J[15] = d * py;
    J[7] = f * n * px;
    J[16] = f * n * py;
    J[8] = f * n * n * px;
    J[17] = f * n * n * py;
  }
  if (d_r_d_point != nullptr) {
    // d r / d X = J_P R,  R = I + a W + b W^2; computed as rows J_P R = (R^T J_P^T)^T.
    const Eigen::Vector3d w(w0, w1, w2);
    double* J = d_r_d_point;
    for (int r = 0; r < 2; ++r) {
      const Eigen::Vector3d v(JP[r][0], JP[r][1], JP[r][2]);
      // R^T v = v - a w x v + b w x (w x v).
      const Eigen::Vector3d wv = w.cross(v);
      const Eigen::Vector3d out = v - a * wv + b * w.cross(wv);
      J[3 * r + 0] = out[0];
      J[3 * r + 1] = out[1];
      J[3 * r + 2] = out[2];
    }
  }
  return true;
}

}  // namespace cairn::factors
