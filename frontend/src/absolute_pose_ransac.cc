// Absolute pose: OpenGV's P3P (Kneip, Gao) and GP3P inside RunRansac, then a Ceres refinement of
// the bearing errors (geometric_solvers.h, section 1).
#include <string>
#include <vector>

#include <ceres/autodiff_cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <opengv/absolute_pose/CentralAbsoluteAdapter.hpp>
#include <opengv/absolute_pose/NoncentralAbsoluteAdapter.hpp>
#include <opengv/sac_problems/absolute_pose/AbsolutePoseSacProblem.hpp>

#include "cairn/core/check.h"
#include "cairn/factors/pose_manifold.h"
#include "cairn/frontend/geometric_solvers.h"
#include "geometric_ransac.h"

namespace cairn::frontend {

namespace {

using Problem = opengv::sac_problems::absolute_pose::AbsolutePoseSacProblem;

// The correspondences in OpenGV's containers (the adapters keep references to them).
struct AbsoluteInput {
  opengv::bearingVectors_t bearings;           // unit, camera frame
  opengv::points_t points;                     // world frame
  std::vector<int> cameras;                    // rig camera of each bearing
  opengv::translations_t cam_offsets;          // body_from_cam translations
  opengv::rotations_t cam_rotations;           // body_from_cam rotations
  std::vector<Eigen::Vector3d> points_vector;  // the same points, for the degeneracy checks
  std::vector<factors::SE3d> cam_from_body;
  int size() const { return static_cast<int>(bearings.size()); }
};

AbsoluteInput MakeInput(std::string_view function,
                        const std::vector<Eigen::Vector3d>& bearings_in_cam,
                        const std::vector<int>& camera_indices,
                        const std::vector<Eigen::Vector3d>& points_in_world,
                        const std::vector<factors::SE3d>& body_from_cam) {
  internal::RequireSameSize(function, "bearings_in_cam", bearings_in_cam.size(), "points_in_world",
                            points_in_world.size());
  internal::RequireSameSize(function, "bearings_in_cam", bearings_in_cam.size(), "camera_indices",
                            camera_indices.size());
  internal::RequireFiniteVectors(function, "bearings_in_cam", bearings_in_cam, true);
  internal::RequireFiniteVectors(function, "points_in_world", points_in_world, false);
  AbsoluteInput in;
  for (std::size_t c = 0; c < body_from_cam.size(); ++c) {
    const factors::SE3d& T = body_from_cam[c];
    core::Require(T.translation().allFinite() && T.rotation().Matrix().allFinite(), function,
                  ": body_from_cam[", c, "] is not finite");
    in.cam_offsets.push_back(T.translation());
    in.cam_rotations.push_back(T.rotation().Matrix());
    in.cam_from_body.push_back(T.Inverse());
  }
  for (std::size_t i = 0; i < bearings_in_cam.size(); ++i) {
    const int c = camera_indices[i];
    core::Require(c >= 0 && c < static_cast<int>(body_from_cam.size()), function,
                  ": camera_indices[", i, "] = ", c, " is outside [0, ", body_from_cam.size(), ")");
    in.bearings.push_back(bearings_in_cam[i].normalized());
    in.points.push_back(points_in_world[i]);
    in.cameras.push_back(c);
  }
  in.points_vector = points_in_world;
  return in;
}

factors::SE3d ToSE3(const opengv::transformation_t& T) {
  return factors::SE3d(factors::SO3d::FromMatrix(T.leftCols<3>()), T.col(3));
}
opengv::transformation_t ToOpenGV(const factors::SE3d& T) {
  opengv::transformation_t m;
  m.leftCols<3>() = T.rotation().Matrix();
  m.col(3) = T.translation();
  return m;
}

// r = normalise(p_cam) - f (3 rows, ~ the angle theta in radians for small errors; |r| =
// 2 sin(theta / 2)), p_cam = cam_from_body * world_from_body^-1 * p_w. Block: world_from_body
// [qx qy qz qw tx ty tz] on SE3Manifold.
class BearingChordError {
 public:
  BearingChordError(const Eigen::Vector3d& bearing, const Eigen::Vector3d& point_in_world,
                    const factors::SE3d& cam_from_body)
      : bearing_(bearing),
        point_in_world_(point_in_world),
        cam_from_body_rotation_(cam_from_body.rotation().Matrix()),
        cam_from_body_translation_(cam_from_body.translation()) {}

  template <typename T>
  bool operator()(const T* world_from_body, T* residual) const {
    using Vector3 = Eigen::Matrix<T, 3, 1>;
    const factors::SE3<T> T_wb = factors::SE3<T>::FromData(world_from_body);
    const Vector3 p_b =
        T_wb.rotation().Inverse() * (point_in_world_.template cast<T>() - T_wb.translation());
    const Vector3 p_c =
        cam_from_body_rotation_.template cast<T>() * p_b + cam_from_body_translation_.cast<T>();
    const T norm = p_c.norm();
    if (!(norm > T(1e-12))) return false;
    Eigen::Map<Vector3> r(residual);
    r = p_c / norm - bearing_.template cast<T>();
    return true;
  }

 private:
  const Eigen::Vector3d bearing_;
  const Eigen::Vector3d point_in_world_;
  const Eigen::Matrix3d cam_from_body_rotation_;
  const Eigen::Vector3d cam_from_body_translation_;
};

// One Ceres solve of world_from_body over `inliers` (Huber of scale max_angle_error). False when
// the solve is unusable.
bool RefineOnce(const AbsoluteInput& in, const std::vector<int>& inliers,
                const AbsolutePoseOptions& options, factors::SE3d* world_from_body) {
  factors::SE3Manifold manifold;
  ceres::HuberLoss loss(options.max_angle_error);
  ceres::Problem problem(internal::BorrowingProblemOptions());
  double x[7];
  world_from_body->ToData(x);
  for (int i : inliers) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<BearingChordError, 3, 7>(
            new BearingChordError(in.bearings[i], in.points[i], in.cam_from_body[in.cameras[i]])),
        &loss, x);
  }
  problem.SetManifold(x, &manifold);
  if (!internal::SolveSmallProblem(&problem, options.refine_max_iterations, nullptr)) return false;
  *world_from_body = factors::SE3d::FromData(x);
  return true;
}

// Refinement rounds (see AbsolutePoseOptions::refine); false when a solve fails.
bool Refine(const AbsoluteInput& in, const Problem& problem, double threshold,
            const AbsolutePoseOptions& options, factors::SE3d* pose, std::vector<int>* inliers) {
  std::vector<int> all(in.size());
  for (int i = 0; i < in.size(); ++i) all[i] = i;
  std::vector<double> distances;
  for (int round = 0; round < options.refine_rounds; ++round) {
    if (static_cast<int>(inliers->size()) < 3) return true;  // the caller reports it
    if (!RefineOnce(in, *inliers, options, pose)) return false;
    distances.clear();
    problem.getSelectedDistancesToModel(ToOpenGV(*pose), all, distances);
    std::vector<int> reclassified = internal::Inliers(distances, threshold);
    const bool stable = reclassified == *inliers;
    *inliers = std::move(reclassified);
    if (stable) break;
  }
  return true;
}

// RANSAC over `adapter` (which views `in`), then the refinement and the final checks.
PoseEstimate RansacAndRefine(const AbsoluteInput& in,
                             opengv::absolute_pose::AbsoluteAdapterBase& adapter,
                             Problem::algorithm_t algorithm, const AbsolutePoseOptions& options) {
  const Problem problem(adapter, algorithm, /*randomSeed=*/false);
  const double threshold = 1.0 - std::cos(options.max_angle_error);
  // The minimal solvers use the first 3 of the 4 sampled points (the 4th picks a solution).
  auto sample_ok = [&](const std::vector<int>& sample) {
    return !internal::IsSampleCollinear(in.points_vector, {sample[0], sample[1], sample[2]});
  };
  internal::RansacOutcome<opengv::transformation_t> outcome =
      internal::RunRansac(problem, in.size(), threshold, options.ransac, sample_ok);
  if (!outcome.found) {
    return internal::Failed<factors::SE3d>(GeometricFailure::kDegenerate,
                                           "no sample gave a pose (near-collinear points)");
  }
  factors::SE3d pose = ToSE3(outcome.model);
  std::vector<int> inliers = outcome.inliers;
  if (options.refine && static_cast<int>(inliers.size()) >= options.ransac.min_inliers &&
      !Refine(in, problem, threshold, options, &pose, &inliers)) {
    return internal::Failed<factors::SE3d>(GeometricFailure::kRefinementFailed,
                                           "the Ceres refinement of the pose failed");
  }
  return internal::Finish(pose, inliers, outcome.iterations, options.ransac.min_inliers,
                          in.points_vector);
}

PoseEstimate Estimate(const AbsoluteInput& in, Problem::algorithm_t algorithm,
                      const AbsolutePoseOptions& options) {
  PoseEstimate result;
  if (!internal::CheckPointCount(in.size(), 4, options.ransac.min_inliers, &result)) return result;
  if (internal::IsCollinear(in.points_vector, {})) {
    return internal::Failed<factors::SE3d>(GeometricFailure::kDegenerate,
                                           "the world points are collinear");
  }
  // The adapters live on the stack: OpenGV's library deletes them with Eigen's aligned delete,
  // which does not match a C++17 new (AddressSanitizer: alloc-dealloc-mismatch).
  if (algorithm == Problem::GP3P) {
    opengv::absolute_pose::NoncentralAbsoluteAdapter adapter(in.bearings, in.cameras, in.points,
                                                             in.cam_offsets, in.cam_rotations);
    return RansacAndRefine(in, adapter, algorithm, options);
  }
  opengv::absolute_pose::CentralAbsoluteAdapter adapter(in.bearings, in.points);
  return RansacAndRefine(in, adapter, algorithm, options);
}

}  // namespace

PoseEstimate EstimateAbsolutePose(const std::vector<Eigen::Vector3d>& bearings_in_cam,
                                  const std::vector<Eigen::Vector3d>& points_in_world,
                                  const AbsolutePoseOptions& options) {
  options.Check();
  const AbsoluteInput in =
      MakeInput("EstimateAbsolutePose", bearings_in_cam,
                std::vector<int>(bearings_in_cam.size(), 0), points_in_world, {factors::SE3d()});
  return Estimate(in, options.solver == P3PSolver::kGao ? Problem::GAO : Problem::KNEIP, options);
}

PoseEstimate EstimateRigAbsolutePose(const std::vector<Eigen::Vector3d>& bearings_in_cam,
                                     const std::vector<int>& camera_indices,
                                     const std::vector<Eigen::Vector3d>& points_in_world,
                                     const std::vector<factors::SE3d>& body_from_cam,
                                     const AbsolutePoseOptions& options) {
  options.Check();
  const AbsoluteInput in = MakeInput("EstimateRigAbsolutePose", bearings_in_cam, camera_indices,
                                     points_in_world, body_from_cam);
  return Estimate(in, Problem::GP3P, options);
}

}  // namespace cairn::frontend
