// The trajectory type shared by io/ (files), eval/ (metrics) and system/ (outputs).
//
// A trajectory is a time-ordered list of poses world_from_body (a transform named a_from_b maps
// b-coordinates to a-coordinates, DESIGN.md): the body origin in world coordinates is
// world_from_body.translation(). Times are double seconds; units are metres.
//
// It lives here, beside SE3d, rather than in cairn::core: core depends on Eigen only and the pose
// type is factors' SE3d; eval and io both depend on factors already, so neither needs the other.
#pragma once

#include <vector>

#include "cairn/factors/se3.h"

namespace cairn::factors {

// One timestamped pose.
struct StampedPose {
  double timestamp = 0.0;  // Seconds.
  SE3d world_from_body;    // Body (sensor) pose in the world (trajectory) frame.
};

// Poses in increasing time order (io's readers enforce this; equal consecutive times only with
// io::ReadOptions::allow_duplicate_timestamps).
using Trajectory = std::vector<StampedPose>;

}  // namespace cairn::factors
