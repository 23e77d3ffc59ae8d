// The Snavely / BAL reprojection residual (Agarwal, Snavely, Seitz, Szeliski, "Bundle Adjustment
// in the Large", ECCV 2010; the model of the BAL data sets and of Ceres'
// examples/snavely_reprojection_error.h).
//
// Parameter blocks (both Euclidean, no manifold):
//   camera (9): [w (angle-axis, radians, 3), t (3), f (pixels), k1, k2], cam_from_world;
//   point  (3): X, point in world.
// Residual (2, pixels, unwhitened):
//   P = R(w) X + t,   p = -P.xy / P.z,   d = 1 + k1 |p|^2 + k2 |p|^4,   r = f d p - uv_observed.
// The BAL camera looks down its -z axis (points in front have P.z < 0); pixels are centred on the
// principal point, y up. R(w) = Exp(hat(w)) (Rodrigues).
//
// Analytic Jacobians (SnavelyReprojectionCostFunction):
//   d r / d p  = f (d I + 2 (k1 + 2 k2 |p|^2) p p^T),   d p / d P = -1/P.z [I_2 | p],
//   J_P = d r / d p * d p / d P,
//   d r / d w  = -J_P hat(R X) Jl(w)   (Exp(w + d) = Exp(Jl(w) d) Exp(w), so3.h),
//   d r / d t  = J_P,   d r / d X = J_P R,
//   d r / d f  = d p,   d r / d k1 = f |p|^2 p,   d r / d k2 = f |p|^4 p.
// Numerical failure contract: returns false when |P.z| < kSnavelyMinAbsDepth (the projection is
// undefined there) or the result is not finite. Points behind the camera (P.z > 0) are NOT
// rejected: the BAL model is defined there and real BAL files contain such observations.
#pragma once

#include <cmath>
#include <memory>

#include <ceres/cost_function.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

namespace cairn::factors {

inline constexpr double kSnavelyMinAbsDepth = 1e-12;
inline constexpr int kSnavelyCameraSize = 9;

namespace snavely_internal {
// P = R(w) X = X + a w x X + b w x (w x X), a = sin(theta) / theta, b = (1 - cos(theta)) /
// theta^2. Unlike ceres::AngleAxisRotatePoint, small angles (theta^2 < 1e-4) use the Taylor
// series of a and b, so that autodiff derivatives stay accurate near w = 0 (the sqrt of
// theta^2 has an unbounded derivative there).
template <typename T>
void RotatePoint(const T* w, const T* X, T* P) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta_sq = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
  T a, b;
  if (theta_sq < T(1e-4)) {
    a = T(1.0) - theta_sq / T(6.0) * (T(1.0) - theta_sq / T(20.0));
    b = T(0.5) - theta_sq / T(24.0) * (T(1.0) - theta_sq / T(30.0));
  } else {
    const T theta = sqrt(theta_sq);
    a = sin(theta) / theta;
    b = (T(1.0) - cos(theta)) / theta_sq;
  }
  const T wx[3] = {w[1] * X[2] - w[2] * X[1], w[2] * X[0] - w[0] * X[2], w[0] * X[1] - w[1] * X[0]};
  const T wwx[3] = {w[1] * wx[2] - w[2] * wx[1], w[2] * wx[0] - w[0] * wx[2],
                    w[0] * wx[1] - w[1] * wx[0]};
  for (int i = 0; i < 3; ++i) P[i] = X[i] + a * wx[i] + b * wwx[i];
}
}  // namespace snavely_internal

// Autodiff twin; `Create` gives ceres::AutoDiffCostFunction<SnavelyReprojectionError, 2, 9, 3>.
class SnavelyReprojectionError {
 public:
  static constexpr int kNumResiduals = 2;

  // Throws std::invalid_argument when uv_observed is not finite.
  explicit SnavelyReprojectionError(const Eigen::Vector2d& uv_observed);

  template <typename T>
  bool operator()(const T* camera, const T* point, T* residuals) const {
    using std::abs;
    T P[3];
    snavely_internal::RotatePoint(camera, point, P);
    P[0] += camera[3];
    P[1] += camera[4];
    P[2] += camera[5];
    if (abs(P[2]) < T(kSnavelyMinAbsDepth)) return false;
    const T px = -P[0] / P[2];
    const T py = -P[1] / P[2];
    const T n = px * px + py * py;
    const T d = T(1.0) + n * (camera[7] + camera[8] * n);
    residuals[0] = camera[6] * d * px - T(uv_observed_[0]);
    residuals[1] = camera[6] * d * py - T(uv_observed_[1]);
    return true;
  }

  static std::unique_ptr<ceres::CostFunction> Create(const Eigen::Vector2d& uv_observed);

 private:
  const Eigen::Vector2d uv_observed_;
};

// Analytic twin of SnavelyReprojectionError.
class SnavelyReprojectionCostFunction final : public ceres::SizedCostFunction<2, 9, 3> {
 public:
  // Throws std::invalid_argument when uv_observed is not finite.
  explicit SnavelyReprojectionCostFunction(const Eigen::Vector2d& uv_observed);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  // The same evaluation without the Ceres interface: residuals (2) and, when not null, the
  // row-major Jacobians d_r_d_camera (2x9) and d_r_d_point (2x3).
  static bool Compute(const double* camera, const double* point, const Eigen::Vector2d& uv_observed,
                      double* residuals, double* d_r_d_camera, double* d_r_d_point);

 private:
  const Eigen::Vector2d uv_observed_;
};

}  // namespace cairn::factors
