#include "cairn/frontend/pose_optimizer.h"

#include <array>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include <ceres/ceres.h>

#include "cairn/factors/camera.h"
#include "cairn/factors/pose_manifold.h"
#include "cairn/factors/reprojection_factors.h"

namespace cairn::frontend {

void PoseOptimizerOptions::Check() const {
  if (rounds < 1) throw std::invalid_argument("PoseOptimizerOptions::rounds must be >= 1");
  if (iterations_per_round < 1) {
    throw std::invalid_argument("PoseOptimizerOptions::iterations_per_round must be >= 1");
  }
  if (rounds_without_loss < 0) {
    throw std::invalid_argument("PoseOptimizerOptions::rounds_without_loss must be >= 0");
  }
  if (!(chi2_mono > 0) || !(chi2_stereo > 0) || !(chi2_depth > 0)) {
    throw std::invalid_argument("PoseOptimizerOptions::chi2_* must be > 0");
  }
}

namespace {

std::unique_ptr<ceres::CostFunction> MakeCost(const factors::CameraRig& rig,
                                              const PoseObservation& o) {
  const factors::Camera& camera = rig.camera(o.camera_index);
  return factors::VisitCameraModel(
      camera.model_type(), [&](auto model) -> std::unique_ptr<ceres::CostFunction> {
        using Model = decltype(model);
        const factors::ModelIntrinsics<Model> k =
            Eigen::Map<const factors::ModelIntrinsics<Model>>(camera.params().data());
        const factors::SE3d& body_from_cam = rig.body_from_cam(o.camera_index);
        if (o.uv_right) {
          const factors::Camera& right = rig.camera(o.right_camera_index);
          if (right.model_type() != camera.model_type()) {
            throw std::invalid_argument("OptimizePose: stereo cameras of different models");
          }
          const factors::ModelIntrinsics<Model> kr =
              Eigen::Map<const factors::ModelIntrinsics<Model>>(right.params().data());
          return factors::MakeStereoReprojectionFactor<Model>(
              k, body_from_cam, kr, rig.body_from_cam(o.right_camera_index), o.uv, *o.uv_right,
              o.sigma);
        }
        if (o.depth) {
          return factors::MakeDepthReprojectionFactor<Model>(k, body_from_cam, o.uv, *o.depth,
                                                             o.sigma, o.depth_sigma);
        }
        return factors::MakeMonoReprojectionFactor<Model>(k, body_from_cam, o.uv, o.sigma);
      });
}

}  // namespace

PoseOptimizerSummary OptimizePose(const factors::CameraRig& rig,
                                  const std::vector<PoseObservation>& observations,
                                  const PoseOptimizerOptions& options,
                                  factors::SE3d* world_from_body, std::vector<bool>* inliers) {
  options.Check();
  const int n = static_cast<int>(observations.size());
  PoseOptimizerSummary summary;
  summary.num_observations = n;
  inliers->assign(n, true);
  if (n == 0) return summary;

  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  std::vector<std::unique_ptr<ceres::LossFunction>> losses;
  std::vector<std::array<double, 3>> points(n);
  std::vector<double> chi2(n);
  costs.reserve(n);
  for (int i = 0; i < n; ++i) {
    const PoseObservation& o = observations[i];
    if (o.camera_index < 0 || o.camera_index >= rig.num_cameras() ||
        (o.uv_right && (o.right_camera_index < 0 || o.right_camera_index >= rig.num_cameras()))) {
      throw std::invalid_argument("OptimizePose: observation " + std::to_string(i) +
                                  " has a camera index outside the rig");
    }
    costs.push_back(MakeCost(rig, o));
    chi2[i] = o.uv_right ? options.chi2_stereo : (o.depth ? options.chi2_depth : options.chi2_mono);
    losses.push_back(std::make_unique<ceres::HuberLoss>(std::sqrt(chi2[i])));
    points[i] = {o.point_in_world.x(), o.point_in_world.y(), o.point_in_world.z()};
  }

  std::array<double, 7> pose;
  world_from_body->ToData(pose.data());
  factors::SE3Manifold manifold;
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.iterations_per_round;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;

  double residuals[4];
  for (int round = 0; round < options.rounds; ++round) {
    const bool robust = round < options.rounds - options.rounds_without_loss;
    ceres::Problem::Options problem_options;
    problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    problem.AddParameterBlock(pose.data(), 7, &manifold);
    int active = 0;
    for (int i = 0; i < n; ++i) {
      if (!(*inliers)[i]) continue;
      problem.AddResidualBlock(costs[i].get(), robust ? losses[i].get() : nullptr, pose.data(),
                               points[i].data());
      problem.SetParameterBlockConstant(points[i].data());
      ++active;
    }
    if (active < 3) break;
    ceres::Solver::Summary solver_summary;
    ceres::Solve(solver_options, &problem, &solver_summary);
    summary.iterations += static_cast<int>(solver_summary.iterations.size());
    summary.final_cost = solver_summary.final_cost;
    summary.success = true;
    // Re-classify every observation at the new pose.
    const double* blocks[2] = {pose.data(), nullptr};
    for (int i = 0; i < n; ++i) {
      blocks[1] = points[i].data();
      bool ok = costs[i]->Evaluate(blocks, residuals, nullptr);
      double e2 = 0.0;
      for (int r = 0; ok && r < costs[i]->num_residuals(); ++r) e2 += residuals[r] * residuals[r];
      ok = ok && std::isfinite(e2) && e2 <= chi2[i];
      (*inliers)[i] = ok;
    }
  }
  for (int i = 0; i < 7; ++i) {
    if (!std::isfinite(pose[i])) summary.success = false;
  }
  if (summary.success) *world_from_body = factors::SE3d::FromData(pose.data());
  for (int i = 0; i < n; ++i) summary.num_inliers += (*inliers)[i] ? 1 : 0;
  return summary;
}

}  // namespace cairn::frontend
