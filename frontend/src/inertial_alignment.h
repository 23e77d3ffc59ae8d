// The steps of InitializeInertial (inertial_initializer.h has the maths): gyro bias from the
// rotations, linear alignment, the Ceres MAP refinement and the observability analysis. Private
// to cairn::frontend.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/imu_preintegration.h"
#include "cairn/factors/se3.h"
#include "cairn/factors/so3.h"
#include "cairn/frontend/inertial_initializer.h"

namespace cairn::frontend::internal {

// The keyframes' visual poses and working copies of the preintegrations (interval k is keyframe
// k -> k + 1; preintegrations.size() == poses.size() - 1), which the steps may re-integrate.
struct InertialWindow {
  std::vector<factors::SE3d> poses;
  std::vector<factors::ImuPreintegration> preintegrations;
  // Noise of the visual poses (InertialInitializerOptions::pose_*_sigma).
  double pose_position_sigma = 0.0;
  double pose_rotation_sigma = 0.0;
};

// Covariance of interval k's [r_R, r_v, r_p]: the preintegration's plus the visual poses' noise
// (both ends): + 2 pose_rotation_sigma^2 on r_R, + 2 pose_position_sigma^2 on r_p.
Eigen::Matrix<double, 9, 9> IntervalCovariance(const InertialWindow& window, std::size_t k);

// Step 1: b_g minimising sum_k |Log(DeltaR_k(b_g)^T R_i^T R_j)|^2 (weighted by the rotation block
// of each covariance) + |b_g - prior_gyro|^2 / prior_sigma^2, by Gauss-Newton from prior_gyro.
Eigen::Vector3d EstimateGyroBias(const InertialWindow& window, const Eigen::Vector3d& prior_gyro,
                                 double prior_sigma);

// Step 2: gravity in W, scale and velocities by weighted linear least squares at `bias`, then
// with |g_W| = gravity_magnitude imposed (two tangent-plane refinements).
struct LinearAlignment {
  bool ok = false;
  std::string reason;  // why not (rank deficient, non-positive scale)
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();  // g_W [m/s^2]
  double scale = 1.0;
  std::vector<Eigen::Vector3d> velocities;  // metric, in W
};
LinearAlignment AlignLinear(const InertialWindow& window, const factors::ImuBias& bias,
                            bool estimate_scale, double gravity_magnitude);

// The unknowns of the MAP refinement.
struct InertialState {
  factors::SO3d world_from_gravity;  // R_WG
  double log_scale = 0.0;
  std::vector<Eigen::Vector3d> velocities;
  factors::ImuBias bias;
};

// Step 3: one Levenberg-Marquardt solve of the inertial-only MAP problem from `state` (updated in
// place; world_from_gravity re-centred on the tilt found).
struct RefinementSummary {
  bool usable = false;  // Ceres' IsSolutionUsable and every value finite
  int iterations = 0;
  double final_cost = 0.0;
};
RefinementSummary RefineInertial(const InertialWindow& window,
                                 const InertialInitializerOptions& options, InertialState* state);

// Step 4: marginal standard deviations of the gravity tilt and log-scale from H^-1 at `state`.
struct InertialUncertainty {
  bool ok = false;
  std::string reason;  // why not (H singular)
  double scale_relative_std = 0.0;
  double gravity_std_deg = 0.0;
};
InertialUncertainty EstimateUncertainty(const InertialWindow& window,
                                        const InertialInitializerOptions& options,
                                        const InertialState& state);

// The smallest rotation R_WG taking (0, 0, -1) to gravity_in_world / |gravity_in_world|.
factors::SO3d WorldFromGravity(const Eigen::Vector3d& gravity_in_world);

}  // namespace cairn::frontend::internal
