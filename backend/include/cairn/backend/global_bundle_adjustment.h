// Global bundle adjustment over a whole Map (after loop closure): every keyframe pose and every
// landmark, with the visual residuals of backend::Smoother (mono / stereo / depth, whitened by each
// observation's sigma, robust loss) and, optionally, the IMU factors between consecutive keyframes
// (a keyframe's preintegration is used when the keyframe with the next smaller id still exists).
// Landmarks are eliminated first (Schur complement, SPARSE_SCHUR by default).
//
// Gauge: the keyframes of fixed_keyframe_ids are held constant; when it is empty, the first
// keyframe (smallest id) is. Landmarks with fewer than 2 observations and no stereo/depth one are
// left untouched. Results are written back into the Map under its write lock (the problem is built
// from a copy taken under the read lock, so trackers keep reading during the solve; map.h).
// Optional chi-square outlier rejection and re-solve as in the smoother (observations rejected are
// removed from the Map).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cairn/backend/map.h"
#include "cairn/factors/camera_rig.h"
#include "cairn/factors/solver_options.h"

namespace cairn::backend {

// Global BA's defaults of the shared solver options: up to 100 iterations, tight tolerances
// (1e-8, 1e-12, 1e-10), SPARSE_SCHUR (or DENSE_SCHUR, ITERATIVE_SCHUR), Huber loss of scale
// sqrt(5.991).
inline factors::SolverOptions GlobalBundleAdjustmentSolverDefaults() {
  factors::SolverOptions solver;
  solver.max_iterations = 100;
  solver.function_tolerance = 1e-8;
  solver.gradient_tolerance = 1e-12;
  solver.parameter_tolerance = 1e-10;
  solver.linear_solver = ceres::SPARSE_SCHUR;
  return solver;
}

struct GlobalBundleAdjustmentOptions {
  factors::SolverOptions solver = GlobalBundleAdjustmentSolverDefaults();
  bool reject_outliers = false;
  double chi2_mono = 5.991;
  double chi2_stereo = 9.488;
  double chi2_depth = 7.815;
  bool use_imu = true;                         // IMU factors from the keyframes' preintegrations
  std::vector<KeyframeId> fixed_keyframe_ids;  // empty: the first keyframe
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);
  // Polled after every solver iteration; returning true aborts the solve and nothing is written
  // back (summary.interrupted), e.g. when a new loop makes the result stale. Empty: never.
  std::function<bool()> should_stop;
  // Throws std::invalid_argument naming the bad field ("GlobalBundleAdjustmentOptions.solver.*").
  void Check() const;
};

struct GlobalBundleAdjustmentSummary {
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int outliers_removed = 0;
  int num_keyframes = 0;  // optimised (not fixed)
  int num_landmarks = 0;
  int num_residuals = 0;
  bool converged = false;
  bool interrupted = false;  // should_stop() ended the solve; the Map is unchanged
  double build_seconds = 0.0;
  double solve_seconds = 0.0;
  double outlier_seconds = 0.0;
  double resolve_seconds = 0.0;
  std::string ceres_report;
};

// Throws std::invalid_argument for bad options, an unknown fixed keyframe id or observations whose
// cameras are not in the rig.
GlobalBundleAdjustmentSummary GlobalBundleAdjustment(const factors::CameraRig& rig, Map* map,
                                                     const GlobalBundleAdjustmentOptions& options);

}  // namespace cairn::backend
