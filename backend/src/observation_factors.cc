#include "observation_factors.h"

#include <stdexcept>
#include <string>

#include "cairn/factors/camera.h"
#include "cairn/factors/reprojection_factors.h"

namespace cairn::backend::internal {

void CheckObservationCameras(const factors::CameraRig& rig, const Observation& o) {
  const std::string name = "observation (keyframe " + std::to_string(o.keyframe_id) + ", camera " +
                           std::to_string(o.camera_index) + ", landmark " +
                           std::to_string(o.landmark_id) + ")";
  if (o.camera_index < 0 || o.camera_index >= rig.num_cameras()) {
    throw std::invalid_argument(name + ": camera_index not in the rig (" +
                                std::to_string(rig.num_cameras()) + " cameras)");
  }
  if (o.uv_right.has_value()) {
    if (o.right_camera_index < 0 || o.right_camera_index >= rig.num_cameras() ||
        o.right_camera_index == o.camera_index) {
      throw std::invalid_argument(name + ": right_camera_index not a second camera of the rig");
    }
    if (rig.camera(o.right_camera_index).model_type() != rig.camera(o.camera_index).model_type()) {
      throw std::invalid_argument(name + ": stereo cameras must share a camera model");
    }
  }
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
          return factors::MakeStereoReprojectionFactor<Model>(
              k, rig.body_from_cam(o.camera_index), kr, rig.body_from_cam(o.right_camera_index),
              o.uv, *o.uv_right, o.sigma);
        }
        if (o.depth.has_value()) {
          *dof = 3;
          return factors::MakeDepthReprojectionFactor<Model>(
              k, rig.body_from_cam(o.camera_index), o.uv, *o.depth, o.sigma, o.depth_sigma);
        }
        *dof = 2;
        return factors::MakeMonoReprojectionFactor<Model>(k, rig.body_from_cam(o.camera_index),
                                                          o.uv, o.sigma);
      });
}

ceres::LossFunction* MakeLoss(RobustLoss loss, double scale) {
  switch (loss) {
    case RobustLoss::kNone:
      return nullptr;
    case RobustLoss::kHuber:
      return new ceres::HuberLoss(scale);
    case RobustLoss::kCauchy:
      return new ceres::CauchyLoss(scale);
  }
  return nullptr;
}

}  // namespace cairn::backend::internal
