// Two-view triangulation of a point from bearings, with the checks of ORB-SLAM's
// CreateNewMapPoints: positive depth in both views, enough parallax, small reprojection error.
#pragma once

#include <optional>

#include <Eigen/Core>

#include "cairn/factors/se3.h"

namespace cairn::frontend {

// Linear (DLT, homogeneous SVD) triangulation of bearings f1 in camera 1 and f2 in camera 2
// (any scale, camera frames) with world_from_cam poses; returns point_in_world, or nullopt when the
// system is degenerate (point at infinity).
std::optional<Eigen::Vector3d> TriangulateDlt(const factors::SE3d& world_from_cam1,
                                              const Eigen::Vector3d& f1,
                                              const factors::SE3d& world_from_cam2,
                                              const Eigen::Vector3d& f2);

// Cosine of the parallax angle of point p seen from the centres c1 and c2.
double ParallaxCosine(const Eigen::Vector3d& p, const Eigen::Vector3d& c1,
                      const Eigen::Vector3d& c2);

// Angle (radians) between two bearings of a point in one camera frame and the ray from `c` in
// another: the angular reprojection error of p in camera world_from_cam for observed bearing f.
double AngularError(const factors::SE3d& world_from_cam, const Eigen::Vector3d& f,
                    const Eigen::Vector3d& point_in_world);

}  // namespace cairn::frontend
