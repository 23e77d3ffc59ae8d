// Gravity-direction error of a visual-inertial estimate whose world frame is not the reference's.
//
// The rotation between the two world frames is taken from the ORIENTATIONS of the associated
// poses, R = argmin sum_k |R_ref,k - R R_est,k|_F^2 (the chordal mean of R_ref,k R_est,k^T, by
// SVD), not from an SE(3) position alignment, so it stays well determined for a body that barely
// moves (the start of EuRoC V1_01). The error is the angle between R gravity_in_est and
// gravity_in_ref.
#pragma once

#include <Eigen/Core>

#include "cairn/eval/association.h"
#include "cairn/factors/trajectory.h"

namespace cairn::eval {

// Degrees. Throws std::invalid_argument when no pose associates or a gravity vector is zero or not
// finite.
double GravityErrorDegrees(const factors::Trajectory& ref, const factors::Trajectory& est,
                           const Eigen::Vector3d& gravity_in_est,
                           const Eigen::Vector3d& gravity_in_ref = Eigen::Vector3d(0, 0, -1),
                           const AssociationOptions& association = {});

}  // namespace cairn::eval
