// Internal: the whitened analytic cost function of a Map observation; shared by the smoother and
// global bundle adjustment.
#pragma once

#include <memory>

#include <ceres/cost_function.h>
#include <ceres/problem.h>

#include "cairn/backend/map.h"
#include "cairn/factors/camera_rig.h"

namespace cairn::backend::internal {

// Mono, stereo (uv_right) or depth (depth) reprojection factor on (world_from_body, point) of
// `observation`, whitened by its sigma; *dof is its residual count (2, 4, 3). Throws
// std::invalid_argument for a camera index outside the rig or a stereo pair of different models.
std::unique_ptr<ceres::CostFunction> MakeObservationCost(const factors::CameraRig& rig,
                                                         const Observation& observation, int* dof);

// Throws std::invalid_argument naming the observation when its camera indices are not in the rig.
// Problem options of the smoother's window and global BA: the cost functions own nothing shared
// (manifolds and losses are owned by the caller), fast removal for outlier rejection.
ceres::Problem::Options NonOwningProblemOptions();

void CheckObservationCameras(const factors::CameraRig& rig, const Observation& observation);

}  // namespace cairn::backend::internal
