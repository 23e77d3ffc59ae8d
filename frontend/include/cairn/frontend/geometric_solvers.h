// Geometric verification for relocalisation and loop closing: OpenGV minimal solvers inside a
// seeded RANSAC loop, and the Sim(3) / SE(3) refinement with reprojection errors both ways
// (ORB-SLAM's Sim3Solver and OptimizeSim3).
//
//  1. EstimateAbsolutePose      bearings in one camera + world points -> world_from_cam
//                               (P3P: Kneip, CVPR 2011, or Gao et al., PAMI 2003; OpenGV), then a
//                               Ceres refinement of the angular errors over the inliers.
//     EstimateRigAbsolutePose   bearings in the cameras of a rig + world points -> world_from_body
//                               (GP3P: Kneip et al., ECCV 2014; OpenGV NoncentralAbsoluteAdapter).
//  2. EstimateRigidAlignment    3D-3D, SE(3): a_from_b with p_a = R p_b + t (Arun et al., PAMI
//                               1987; OpenGV threept_arun / PointCloudSacProblem), metric maps.
//  3. EstimateSimilarity        3D-3D with scale, Sim(3): cam1_from_cam2 with p1 = s R p2 + t
//                               (closed form of Umeyama, PAMI 1991, on 3 points) and ORB-SLAM's
//                               inlier test by reprojection into both keyframes; monocular maps
//                               (or fix_scale = true for metric maps).
//  4. RefineSimilarity / RefineRigid
//                               Ceres, Huber loss: the same two-way reprojection errors.
//
// Frames (DESIGN.md): a transform named a_from_b maps b-coordinates to a-coordinates. Bearings are
// directions in the camera frame (x right, y down, z forward); they need not be unit (they are
// normalised) but must be finite and non-zero. Points are in metres (map units for monocular
// maps). Pixels follow camera.h (origin at the centre of the top-left pixel).
//
// Angular threshold. The absolute-pose solvers classify a correspondence by the angle theta
// between the measured bearing f and the direction of the point in the camera; a pixel error e at
// focal length f_px is the angle AngleFromPixels(e, f_px) = atan(e / f_px) (near the principal
// point; 2 px at 500 px is 4.0e-3 rad). OpenGV's score is 1 - cos(theta).
//
// RANSAC (RunRansac in src/geometric_ransac.h, the same loop for every solver): draws minimal
// samples with std::mt19937(options.seed) (partial Fisher-Yates), skips samples whose points are
// collinear and hypotheses the solver rejects, keeps the hypothesis with the most inliers (first
// one on ties), and stops after max_iterations hypotheses or when the best inlier ratio w gives
// log(1 - probability) / log(1 - w^sample_size) hypotheses. OpenGV's own sac::Ransac is not used:
// it seeds from the clock unless told otherwise (and then always 12345), prints to stdout/stderr
// on degenerate input and draws one hypothesis more than max_iterations. Same input + same
// seed -> bit-identical result, run to run and thread to thread.
//
// Failures are results, not exceptions: success = false with `failure` and a `reason` naming the
// count that fell short. Degenerate input (the points, or the inliers' points, collinear: the
// second principal standard deviation below kCollinearRatio of the first) is a failure, never a
// transform. Bad API arguments (sizes that differ, non-finite values, a camera index outside the
// rig, options out of range) throw std::invalid_argument naming the function and field.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/camera.h"
#include "cairn/factors/se3.h"
#include "cairn/factors/sim3.h"

namespace cairn::frontend {

// Point sets whose second principal standard deviation is below this fraction of the first are
// collinear (degenerate for every solver here).
inline constexpr double kCollinearRatio = 1e-3;

// The angle (radians) of a pixel error `pixels` at focal length `focal` (pixels): atan(e / f).
inline double AngleFromPixels(double pixels, double focal) { return std::atan(pixels / focal); }

enum class GeometricFailure {
  kNone,              // success
  kTooFewPoints,      // fewer correspondences than the sample size or min_inliers
  kDegenerate,        // the points (or the inliers' points) are collinear
  kTooFewInliers,     // the best hypothesis (or the refinement) kept fewer than min_inliers
  kRefinementFailed,  // the refinement could not evaluate its start or left the domain
};
// "none", "too few points", "degenerate", "too few inliers", "refinement failed".
const char* ToString(GeometricFailure failure);

// The result of every estimator and refinement. `transform`'s meaning is given per function.
template <typename Transform>
struct GeometricEstimate {
  Transform transform;       // valid only when success
  std::vector<int> inliers;  // sorted indices into the input
  int iterations = 0;        // RANSAC hypotheses (refinement:
                             // solver iterations)
  bool success = false;      // failure == kNone
  GeometricFailure failure = GeometricFailure::kTooFewPoints;
  std::string reason;  // "" on success, else why
  // "success: 148 inliers, 23 iterations" or "failure (too few inliers): ...".
  std::string BriefReport() const;
};
using PoseEstimate = GeometricEstimate<factors::SE3d>;
using SimilarityEstimate = GeometricEstimate<factors::Sim3d>;

struct RansacOptions {
  int max_iterations = 300;   // hypotheses at most (>= 1)
  double probability = 0.99;  // in (0, 1): confidence of the adaptive stop
  int min_inliers = 15;       // >= the solver's sample size: fewer inliers is a failure
  uint32_t seed = 0;          // std::mt19937 seed of the sampling
  // Throws std::invalid_argument naming "<owner>.<field>".
  void Check(std::string_view owner) const;
};

// ---- 1. Absolute pose ----------------------------------------------------------------------

enum class P3PSolver { kKneip, kGao };
// "kneip", "gao"; FromString throws listing the names.
const char* ToString(P3PSolver solver);
P3PSolver P3PSolverFromString(const std::string& name);

struct AbsolutePoseOptions {
  P3PSolver solver = P3PSolver::kKneip;  // central only; the rig always uses GP3P
  // Inlier when the angle between bearing and point direction is below this (radians, > 0,
  // < pi / 2); default AngleFromPixels(sqrt(5.991), 458), chi2(2, 0.95) at 1 px, EuRoC's focal.
  double max_angle_error = 5.34e-3;
  RansacOptions ransac;
  // Ceres refinement after RANSAC: world_from_body minimising the chord errors
  // |normalise(p_cam) - f| (~ theta, radians) of the inliers with a Huber loss of scale
  // max_angle_error; then all correspondences are re-classified, and again while the inlier set
  // changes, at most refine_rounds times. The result's inliers are the last classification.
  bool refine = true;
  int refine_rounds = 3;           // >= 1
  int refine_max_iterations = 10;  // Ceres iterations per round, >= 1
  void Check() const;
};

// Central camera: world_from_cam from bearings_in_cam[i] (the direction of points_in_world[i] in
// the camera frame). At least 4 correspondences (P3P + one to choose among its solutions).
PoseEstimate EstimateAbsolutePose(const std::vector<Eigen::Vector3d>& bearings_in_cam,
                                  const std::vector<Eigen::Vector3d>& points_in_world,
                                  const AbsolutePoseOptions& options);

// Multi-camera rig: world_from_body from bearings_in_cam[i] in camera camera_indices[i], whose
// extrinsics are body_from_cam[camera_indices[i]] (CameraRig::body_from_cam). GP3P samples 4
// correspondences (3 + one to choose); options.solver is not used.
PoseEstimate EstimateRigAbsolutePose(const std::vector<Eigen::Vector3d>& bearings_in_cam,
                                     const std::vector<int>& camera_indices,
                                     const std::vector<Eigen::Vector3d>& points_in_world,
                                     const std::vector<factors::SE3d>& body_from_cam,
                                     const AbsolutePoseOptions& options);

// ---- 2. 3D-3D rigid alignment (metric maps) ------------------------------------------------

struct RigidAlignmentOptions {
  double max_point_error = 0.05;  // metres, > 0: inlier when |p_a - a_from_b p_b| is below
  RansacOptions ransac;
  // Arun over all inliers after RANSAC (OpenGV's PointCloudSacProblem::optimizeModelCoefficients),
  // then the correspondences are re-classified.
  bool refine = true;
  void Check() const;
};

// a_from_b with points_in_a[i] = a_from_b * points_in_b[i]; samples 3 correspondences.
PoseEstimate EstimateRigidAlignment(const std::vector<Eigen::Vector3d>& points_in_a,
                                    const std::vector<Eigen::Vector3d>& points_in_b,
                                    const RigidAlignmentOptions& options);

// ---- 3. Sim(3) RANSAC with ORB-SLAM's two-way reprojection test --------------------------------

// One match between keyframes 1 and 2: the landmarks each keyframe holds for it (in its own camera
// frame) and the keypoints that observed them.
struct KeyframeMatch {
  Eigen::Vector3d point_in_cam1 = Eigen::Vector3d::Zero();  // map units
  Eigen::Vector3d point_in_cam2 = Eigen::Vector3d::Zero();
  Eigen::Vector2d uv1 = Eigen::Vector2d::Zero();  // keypoint in image 1 (pixels)
  Eigen::Vector2d uv2 = Eigen::Vector2d::Zero();  // keypoint in image 2 (pixels)
  double sigma1 = 1.0;                            // pixel sigma of uv1 (> 0; ORB: 1.2^octave)
  double sigma2 = 1.0;                            // pixel sigma of uv2
};

// The two chi-square values of a match under cam1_from_cam2 = S:
//   e1 = |pi_1(S p2) - uv1|^2 / sigma1^2,   e2 = |pi_2(S^-1 p1) - uv2|^2 / sigma2^2.
// Both are +infinity when a point leaves its camera's domain (e.g. behind it).
struct TwoWayChi2 {
  double in_image1 = 0.0;
  double in_image2 = 0.0;
};
TwoWayChi2 EvaluateTwoWayChi2(const KeyframeMatch& match, const factors::Camera& camera1,
                              const factors::Camera& camera2, const factors::Sim3d& cam1_from_cam2);

struct SimilarityRansacOptions {
  // Inlier when both e1 and e2 are below (ORB-SLAM: 9.210 = chi2(2, 0.99)).
  double chi2_threshold = 9.210;
  bool fix_scale = false;  // s = 1 (ORB-SLAM3's mbFixScale: stereo, RGB-D, inertial maps)
  RansacOptions ransac{300, 0.99, 20, 0};  // ORB-SLAM: 300 iterations, 20 inliers
  void Check() const;
};

// cam1_from_cam2 (p1 = s R p2 + t) by Umeyama on 3 sampled matches (without scale when
// fix_scale). The cameras are those of keyframes 1 and 2.
SimilarityEstimate EstimateSimilarity(const std::vector<KeyframeMatch>& matches,
                                      const factors::Camera& camera1,
                                      const factors::Camera& camera2,
                                      const SimilarityRansacOptions& options);

// ---- 4. Refinement by two-way reprojection errors ---------------------------------------------

// Residuals per match (the landmarks are constant; whitened by 1 / sigma with
// DiagonalSqrtInformationWeighted, factors/sqrt_information.h):
//   r1 = (pi_1(S p2) - uv1) / sigma1,   r2 = (pi_2(S^-1 p1) - uv2) / sigma2   (2 + 2 rows),
// each with a Huber loss of scale sqrt(chi2_threshold). S is a Sim3Manifold block [qx qy qz qw tx
// ty tz s] (RefineSimilarity) or an SE3Manifold block [qx qy qz qw tx ty tz] (RefineRigid).
// Algorithm (ORB-SLAM's OptimizeSim3): first_iterations over all matches, then the matches with
// e1 or e2 >= chi2_threshold (or behind a camera) are dropped and second_iterations run over the
// rest; the result's inliers are all matches with e1 and e2 below chi2_threshold at the result.
struct TwoViewRefinementOptions {
  double chi2_threshold = 10.0;  // ORB-SLAM's th2 = 10 (> 0)
  int first_iterations = 5;      // >= 1
  int second_iterations = 10;    // >= 0
  int min_inliers = 15;          // >= 3: fewer after refinement is a failure
  void Check() const;
};

// Refines cam1_from_cam2 from `initial` (e.g. EstimateSimilarity's transform).
SimilarityEstimate RefineSimilarity(const std::vector<KeyframeMatch>& matches,
                                    const factors::Camera& camera1, const factors::Camera& camera2,
                                    const factors::Sim3d& initial,
                                    const TwoViewRefinementOptions& options);
// The same with s = 1: cam1_from_cam2 in SE(3) (metric maps).
PoseEstimate RefineRigid(const std::vector<KeyframeMatch>& matches, const factors::Camera& camera1,
                         const factors::Camera& camera2, const factors::SE3d& initial,
                         const TwoViewRefinementOptions& options);

}  // namespace cairn::frontend
