// Pose-only optimisation: the body pose of one frame from 2D-3D correspondences with fixed
// landmarks, robustified, with chi-square inlier classification (ORB-SLAM's PoseOptimization).
//
// Residuals (the definitions of factors/reprojection_factors.h, whitened by the observation's
// pixel sigma with factors::Whiten, S = diag(1 / sigma), the whitening of every Cairn factor
// (sqrt_information.h); evaluated by hand-written code here, checked against those factors in
// tests):
//  - mono:   MonoReprojectionFactor, 2 rows, outlier when r^T r > chi2_mono (5.991 = chi2(2, .95));
//  - stereo: StereoReprojectionFactor (uv_right in camera right_camera_index), 4 rows,
//            chi2_stereo (9.488 = chi2(4, .95));
//  - depth:  DepthReprojectionFactor (pixels / pixel sigma, metres / depth sigma), 3 rows,
//            chi2_depth (7.815 = chi2(3, .95)).
// The pose block is world_from_body [qx qy qz qw tx ty tz] on SE3Manifold; the points are constant
// blocks. Algorithm: `rounds` rounds of Levenberg-Marquardt (a dense 6x6 system in the tangent
// space of SE3Manifold, at most solver.max_iterations iterations, stopping when the cost drops by
// less than solver.function_tolerance relative or the step is under solver.parameter_tolerance)
// over the current inliers with the robust loss solver.loss (Huber by default; Cauchy; none) of
// scale sqrt(chi2) of the residual's dimension (ORB-SLAM; solver.loss_scale is not used), none in
// the last `rounds_without_loss` rounds; after every round ALL observations are re-classified by
// their chi-square value at the new pose (an outlier may come back). Observations whose point is
// behind the camera are outliers.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/camera_rig.h"
#include "cairn/factors/se3.h"
#include "cairn/factors/solver_options.h"
#include "cairn/factors/visual_measurement.h"

namespace cairn::frontend {

// One 2D-3D correspondence of a frame: a visual measurement (factors/visual_measurement.h) of
// the point point_in_world (m, world frame).
struct PoseObservation : factors::VisualMeasurement {
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
};

// The pose optimiser's defaults of the shared solver options (factors/solver_options.h): 10
// iterations per round, function_tolerance 1e-6 (Ceres' default), parameter_tolerance 1e-9 (an
// absolute tangent step, radians and metres), Huber loss. linear_solver and num_threads are
// not used (one dense 6x6 system).
inline factors::SolverOptions PoseOptimizerSolverDefaults() {
  factors::SolverOptions solver;
  solver.max_iterations = 10;  // per round (the configuration key iterations_per_round)
  solver.function_tolerance = 1e-6;
  solver.parameter_tolerance = 1e-9;
  return solver;
}

struct PoseOptimizerOptions {
  int rounds = 4;               // classification rounds (>= 1)
  int rounds_without_loss = 2;  // last rounds without the robust loss (>= 0)
  double chi2_mono = 5.991;
  double chi2_stereo = 9.488;
  double chi2_depth = 7.815;
  factors::SolverOptions solver = PoseOptimizerSolverDefaults();
  // Throws std::invalid_argument naming the bad field ("PoseOptimizerOptions.<field>").
  void Check() const;
};

struct PoseOptimizerSummary {
  int num_observations = 0;
  int num_inliers = 0;
  int iterations = 0;
  double final_cost = 0.0;
  bool success = false;  // at least one solve ran and the pose is finite
};

// Refines *world_from_body (initial value in, result out). inliers (resized to
// observations.size()) gets the final classification. Throws std::invalid_argument for a camera
// index outside the rig.
PoseOptimizerSummary OptimizePose(const factors::CameraRig& rig,
                                  const std::vector<PoseObservation>& observations,
                                  const PoseOptimizerOptions& options,
                                  factors::SE3d* world_from_body, std::vector<bool>* inliers);

namespace internal {

// One observation's whitened residual (rows 2, 3 or 4, as above) and its Jacobian w.r.t. the
// right perturbation [rho; phi] of world_from_body (SE3Manifold's tangent). Rows: [u v] of
// camera_index, then [u v] of right_camera_index (stereo) or the depth (RGB-D).
struct PoseResidual {
  int rows = 0;
  Eigen::Matrix<double, 4, 1> residual;
  Eigen::Matrix<double, 4, 6> jacobian;
};

class PoseResidualEvaluator {
 public:
  explicit PoseResidualEvaluator(const factors::CameraRig& rig);
  // False when a camera cannot project the point (behind it, outside its domain) or the result
  // is not finite. Camera indices must be valid.
  bool Evaluate(const PoseObservation& observation, const Eigen::Matrix3d& body_from_world_rotation,
                const Eigen::Vector3d& world_from_body_translation, PoseResidual* out,
                bool want_jacobian) const;

 private:
  const factors::CameraRig& rig_;
  std::vector<Eigen::Matrix3d> cam_from_body_rotation_;
  std::vector<Eigen::Vector3d> cam_from_body_translation_;
};

}  // namespace internal
}  // namespace cairn::frontend
