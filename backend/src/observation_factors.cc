#include "observation_factors.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "cairn/factors/camera.h"
#include "cairn/factors/reprojection_factors.h"
#include "cairn/factors/sqrt_information.h"

namespace cairn::backend::internal {
namespace {

// The visual factors on (world_from_body [7], point_in_world [3]), whitened by diag(1 / sigma).
template <typename Cost, int kRows>
using Whitened = factors::DiagonalSqrtInformationWeighted<Cost, kRows, 7, 3>;

}  // namespace

void CheckObservationCameras(const factors::CameraRig& rig, const Observation& o) {
  const std::string name = "observation (keyframe " + std::to_string(o.keyframe_id) + ", camera " +
                           std::to_string(o.camera_index) + ", landmark " +
                           std::to_string(o.landmark_id) + ")";
  o.CheckCameras(rig, name);
}

std::unique_ptr<ceres::CostFunction> MakeObservationCost(const factors::CameraRig& rig,
                                                         const Observation& o, int* dof) {
  CheckObservationCameras(rig, o);
  const factors::Camera& camera = rig.camera(o.camera_index);
  return factors::VisitCameraModel(
      camera.model_type(), [&](auto model) -> std::unique_ptr<ceres::CostFunction> {
        using Model = decltype(model);
        const factors::ModelIntrinsics<Model> k =
            Eigen::Map<const factors::ModelIntrinsics<Model>>(camera.params().data());
        if (o.uv_right.has_value()) {
          const factors::Camera& right = rig.camera(o.right_camera_index);
          const factors::ModelIntrinsics<Model> kr =
              Eigen::Map<const factors::ModelIntrinsics<Model>>(right.params().data());
          *dof = 4;
          using Cost = factors::StereoReprojectionCostFunction<Model>;
          return std::make_unique<Whitened<Cost, 4>>(
              Eigen::Vector4d::Constant(1.0 / o.sigma), k, rig.body_from_cam(o.camera_index), kr,
              rig.body_from_cam(o.right_camera_index), o.uv, *o.uv_right);
        }
        if (o.depth.has_value()) {
          *dof = 3;
          using Cost = factors::DepthReprojectionCostFunction<Model>;
          return std::make_unique<Whitened<Cost, 3>>(
              Eigen::Vector3d(1.0 / o.sigma, 1.0 / o.sigma, 1.0 / o.depth_sigma), k,
              rig.body_from_cam(o.camera_index), o.uv, *o.depth);
        }
        *dof = 2;
        using Cost = factors::MonoReprojectionCostFunction<Model>;
        return std::make_unique<Whitened<Cost, 2>>(Eigen::Vector2d::Constant(1.0 / o.sigma), k,
                                                   rig.body_from_cam(o.camera_index), o.uv);
      });
}

ceres::Problem::Options NonOwningProblemOptions() {
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.enable_fast_removal = true;
  return problem_options;
}

}  // namespace cairn::backend::internal
