// backend::Smoother: the incremental keyframe smoother (local window bundle adjustment, optionally
// visual-inertial) at the heart of Cairn.
//
// InsertKeyframe(keyframe, new_landmarks) does, in order:
//  1. build: adds the new landmarks and the keyframe (with its observations) to the Map under the
//     write lock, then, under the read lock, copies the state of the ACTIVE WINDOW out of the Map:
//     the last `window_size` keyframes inserted (the new one included), plus in kFix mode up to
//     `num_covisible_keyframes` keyframes selected by covisibility with the new keyframe (weight
//     >= min_covisibility_weight); the landmarks they observe; every observation of those
//     landmarks.
//  2. solve: Levenberg-Marquardt (Ceres, options.solver: factors::SolverOptions) over the window's
//  poses (and velocities/biases where IMU
//     factors or priors touch them) and landmarks, with the residuals below, landmarks eliminated
//     first (Schur complement, DENSE_SCHUR or SPARSE_SCHUR).
//  3. outlier rejection: every visual residual whose whitened squared norm exceeds the chi-square
//     threshold of its dimension (or that cannot be evaluated, e.g. behind the camera) is removed,
//     then 4. re-solve (when any was removed).
//  5. write-back: poses, velocities, biases and points into the Map under the write lock; the
//     rejected observations are removed from the Map (a landmark left without observations too).
//  6. leave: when the window holds window_size keyframes, the oldest leaves it:
//     - kFix (ORB-SLAM local BA): it stays in the Map and becomes a FIXED keyframe of later solves
//       whenever it observes a window landmark (as do all keyframes outside the window that do);
//       a fixed keyframe holds its pose only: the velocity and bias of the one before the window
//       stay variables of the IMU factor into the window (not written back);
//     - kMarginalize: its pose, velocity and bias and the landmarks no other window keyframe
//       observes are marginalised; its observations of the others stay, conditioned (see below).
//
// Residuals (all whitened by the observation's sigma, pixels -> unitless, through
// factors::DiagonalSqrtInformationWeighted, sqrt_information.h):
//  - mono: factors::MonoReprojectionCostFunction, 2 rows, chi2_mono (5.991 = chi2(2, 0.95));
//  - stereo (uv_right set): factors::StereoReprojectionCostFunction, 4 rows [uL vL uR vR] (a
//    general rig; both cameras of the same model), chi2_stereo (9.488 = chi2(4, 0.95);
//    ORB-SLAM's 7.815 is for its 3-row rectified [uL vL uR] residual);
//  - depth (depth set): factors::DepthReprojectionCostFunction, 3 rows, chi2_depth (7.815);
//  - IMU (keyframe.preintegration set, from the previously inserted keyframe; SetImuFactors):
//    factors::MakeImuFactor, 15 rows, on (pose, velocity, bias) of both keyframes. When the
//    write-back moves the earlier keyframe's bias past the preintegration's reintegration
//    thresholds, the later keyframe's preintegration is re-integrated at the new bias;
//  - marginalisation priors (kMarginalize).
// Landmarks are optimised as world points whatever their Map parameterisation (inverse-depth ones
// are written back as inverse depth along the new host ray, Map::SetLandmarkPoint). A landmark
// enters the window only with >= 2 active observations or one stereo/depth observation.
// Gauge: when no keyframe of the problem is fixed and no prior exists (the start), the oldest
// window keyframe is held constant.
// With kMarginalize / kCondition the keyframes that left the window are fixed keyframes of later
// solves too, for their observations that were not marginalised.
//
// MARGINALISATION (kMarginalize) and CONSISTENCY. When keyframe K leaves, its pose, velocity and
// bias are marginalised, with the landmarks K observes that are not TRACKED (observed by another
// window keyframe); K's observations of the tracked ones are handled by tracked_landmarks:
//  - kCondition (default): they stay in later problems as residuals on the landmark alone, with
//    K's pose held at its estimate x0_K (as kFix holds its leaving keyframes), so a track is never
//    cut and no observation is lost. The exact marginal would put them into the prior, over the
//    window AND those landmarks, coupled with each other through K's 6 dof (a dense block over
//    ~3 x 150 landmark coordinates per update, which Ceres' Schur elimination of the landmarks
//    could no longer use; docs/backend.md). Conditioning drops that coupling: it ignores K's
//    uncertainty in those residuals (slightly overconfident), while the prior keeps it;
//  - kMarginalize (VINS-Mono): the tracked landmarks are marginalised too and re-enter later as
//    NEW variables (their past observations consumed): the track is cut;
//  - kDrop (OKVIS, Leutenegger et al. IJRR 2015): the observations of the landmarks the newest
//    keyframe tracks are dropped; the other landmarks are marginalised.
// The factors removed are every problem observation of the marginalised landmarks (those of
// constant keyframes condition the result), K's IMU factors and every prior touching K. They are
// linearised at the just-optimised estimate x0 and reduced by the Schur complement
// (LinearizeAndMarginalize, marginalization.h) to a linear prior r = J delta(x) + r0 on the window
// keyframes' poses, velocities and biases (factors::MarginalizationPriorCostFunction); with IMU
// factors it carries the velocity and bias chain, without them and with kCondition it is usually
// empty (nothing links K to the window but its tracked landmarks). Consistency is kept by
// FIRST-ESTIMATE JACOBIANS: the prior's J and r0 are frozen at x0 and its states are only ever
// evaluated relative to x0 (delta = x ominus x0), so later relinearisation cannot create
// information along directions that were unobservable at x0 (Huang et al. ICRA 2008; OKVIS, IJRR
// 2015). A marginalised landmark's observations are consumed: observations made before its
// marginalisation never re-enter; if it is observed again later it re-enters as a NEW variable
// initialised from the Map, constrained only by the new observations (information is lost, never
// counted twice). Priors only grow over the window's keyframes (dense 6-15 dof blocks), never over
// landmarks, so the Schur structure is kept. Gauge: the prior and (kCondition) the conditioned
// keyframes; the first prior is conditioned on the constant start keyframe.
// ResetMarginalization() drops the priors (after a loop closure moved the window).
//
// Threading: see map.h. InsertKeyframe must be called from one thread at a time (the smoother's
// worker); other threads read map() under map().ReadLock() at any time, and may write under
// WriteLock() (e.g. a loop closer); write-back skips keyframes/landmarks removed meanwhile.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cairn/backend/map.h"
#include "cairn/factors/camera_rig.h"
#include "cairn/factors/marginalization_prior_factor.h"
#include "cairn/factors/solver_options.h"

namespace cairn::backend {

enum class LeavePolicy { kFix, kMarginalize };
const char* ToString(LeavePolicy policy);
// "fix", "marginalize"; throws std::invalid_argument listing the known names.
LeavePolicy LeavePolicyFromString(const std::string& name);

// kMarginalize: the leaving keyframe's observations of landmarks still tracked in the window
// (see MARGINALISATION above).
enum class TrackedLandmarkPolicy { kCondition, kMarginalize, kDrop };
const char* ToString(TrackedLandmarkPolicy policy);
// "condition", "marginalize", "drop"; throws std::invalid_argument listing the known names.
TrackedLandmarkPolicy TrackedLandmarkPolicyFromString(const std::string& name);

// The robust loss of the visual residuals (factors/solver_options.h).
using factors::RobustLoss;
using factors::RobustLossFromString;
using factors::ToString;

// The smoother's defaults of the shared solver options: a few iterations per update (4, then
// max_resolve_iterations after outlier rejection), DENSE_SCHUR (or SPARSE_SCHUR), Huber loss of
// scale sqrt(5.991) on the whitened visual residuals.
inline factors::SolverOptions SmootherSolverDefaults() {
  factors::SolverOptions solver;
  solver.max_iterations = 4;  // first solve
  return solver;
}

struct SmootherOptions {
  int window_size = 10;              // keyframes optimised per update (>= 2)
  int num_covisible_keyframes = 0;   // kFix only: extra optimised keyframes (>= 0)
  int min_covisibility_weight = 15;  // shared landmarks to be selected (>= 1)
  // Keyframes outside the optimised set that observe its landmarks enter the problem held fixed
  // (ORB-SLAM's local BA): 0 = all of them; N > 0 = the N that observe the most of those
  // landmarks (ties: the newest), the others' observations left out (>= 0). 20 of them hold the
  // gauge as well as all (rendered MH_01 stereo: same ATE, 0.9x the median and 0.73x the p95
  // smoother CPU time, docs/backend.md).
  int max_fixed_keyframes = 20;
  LeavePolicy leave_policy = LeavePolicy::kFix;
  // Iterations, tolerances, linear solver (DENSE_SCHUR or SPARSE_SCHUR), threads, robust loss.
  factors::SolverOptions solver = SmootherSolverDefaults();
  bool reject_outliers = true;                             // chi-square test then re-solve
  double chi2_mono = 5.991;                                // 2 dof, 95 %
  double chi2_stereo = 9.488;                              // 4 dof, 95 %
  double chi2_depth = 7.815;                               // 3 dof, 95 %
  int max_resolve_iterations = 1;                          // solve after outlier rejection (>= 1)
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);  // world frame, IMU factors
  // Refine the gravity DIRECTION in every solve with IMU factors (kFix only): a 2-dof tilt
  // (factors::ImuGravityFactor) shared by the window's IMU factors, with a prior of this sigma
  // [rad] around the current gravity; the solved gravity replaces it (gravity()). A visual-inertial
  // map's world frame is the visual one, so its gravity is an estimate that the window's IMU
  // data keep correcting (a 0.5 deg error is ~0.09 m/s^2, 10-20 sigma of a keyframe interval's
  // preintegrated position at EuRoC noise).
  bool estimate_gravity = false;
  double gravity_tilt_prior_sigma = 0.002;
  // kMarginalize: the leaving keyframe's observations of tracked landmarks are kept conditioned
  // on its pose (kCondition), marginalised with the landmarks (kMarginalize, VINS-Mono) or
  // dropped (kDrop, OKVIS).
  TrackedLandmarkPolicy tracked_landmarks = TrackedLandmarkPolicy::kCondition;
  factors::MarginalizationOptions marginalization;  // kMarginalize
  // Throws std::invalid_argument naming the bad field (e.g. "SmootherOptions.solver.loss_scale").
  void Check() const;
};

struct SmootherSummary {
  KeyframeId keyframe_id = -1;          // the inserted keyframe
  int iterations = 0;                   // both solves
  double initial_cost = 0.0;            // Ceres cost before the first solve
  double final_cost = 0.0;              // after the last solve
  int outliers_removed = 0;             // observations rejected (and removed from the Map)
  int window_size = 0;                  // optimised keyframes
  int num_fixed_keyframes = 0;          // constant keyframes in the problem
  int num_landmarks = 0;                // optimised landmarks
  int num_residuals = 0;                // residual blocks (visual, IMU, priors)
  std::vector<KeyframeId> left_window;  // keyframes that left the window in this update
  int marginalized_keyframes = 0;       // of which marginalised (kMarginalize)
  int marginalized_landmarks = 0;
  double build_seconds = 0.0;  // map insertion + problem construction
  double solve_seconds = 0.0;
  double outlier_seconds = 0.0;
  double resolve_seconds = 0.0;
  double write_back_seconds = 0.0;
  double marginalization_seconds = 0.0;
  double total_seconds = 0.0;
  // CPU time of the calling thread over the update (with solver.num_threads = 1, the whole
  // update's CPU time; on a loaded machine it stays near the unloaded wall time).
  double cpu_seconds = 0.0;
};

class Smoother {
 public:
  // Calls options.Check(); throws std::invalid_argument for a rig without cameras.
  Smoother(SmootherOptions options, factors::CameraRig rig);
  ~Smoother();
  Smoother(const Smoother&) = delete;
  Smoother& operator=(const Smoother&) = delete;

  // Inserts `keyframe` (its observations may reference `new_landmarks` and landmarks already in
  // the map; camera indices must exist in the rig) and optimises the window. Throws
  // std::invalid_argument for bad input, before anything is changed.
  SmootherSummary InsertKeyframe(Keyframe keyframe, std::vector<Landmark> new_landmarks = {});

  // The map (see the threading contract in map.h).
  const Map& map() const;
  Map* mutable_map();
  const SmootherOptions& options() const;
  const factors::CameraRig& rig() const;
  // Keyframes of the active window, oldest first.
  std::vector<KeyframeId> Window() const;
  int num_priors() const;
  // Drops the marginalisation priors (the next solve holds its oldest keyframe fixed instead).
  void ResetMarginalization();
  // IMU factors are used (the default) with `gravity` in the world frame [m/s^2]; a
  // visual-inertial system turns them off until its IMU initialisation has estimated gravity,
  // velocities and biases. Call from the thread that calls InsertKeyframe.
  void SetImuFactors(bool enabled, const Eigen::Vector3d& gravity);
  bool imu_factors_enabled() const;
  // The gravity of the IMU factors (refined by each solve with estimate_gravity).
  const Eigen::Vector3d& gravity() const;

 private:
  class Impl;  // smoother_impl.h: the window, the priors and the steps of InsertKeyframe
  std::unique_ptr<Impl> impl_;
};

}  // namespace cairn::backend
