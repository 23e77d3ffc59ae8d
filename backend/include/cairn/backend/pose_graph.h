// Pose graphs over SE(3): vertices world_from_body poses, edges relative-pose measurements.
//
// An edge (from, to) measures from_T_to = world_from_from^-1 * world_from_to with a 6x6
// information matrix on the tangent error [t_E; phi_E] of E = Z^-1 T_from^-1 T_to (translation
// in metres first, rotation angle-axis in radians second; the order of factors/se3.h).
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/se3.h"

namespace cairn::backend {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct PoseGraphEdge {
  int from = 0;                                 // vertex id
  int to = 0;                                   // vertex id
  factors::SE3d from_T_to;                      // measurement
  Matrix6d information = Matrix6d::Identity();  // on [t_E; phi_E]
};

struct PoseGraph {
  // Vertex id -> world_from_body. A graph read from a file without VERTEX lines has no poses
  // (see ChordalInitialization).
  std::map<int, factors::SE3d> poses;
  std::vector<PoseGraphEdge> edges;

  // Ids of all vertices mentioned by edges or poses, sorted.
  std::vector<int> VertexIds() const;
  // Throws std::invalid_argument when an edge is a self-loop, or an information matrix is not
  // symmetric positive definite or not finite.
  void Check() const;
};

}  // namespace cairn::backend
