// Reading and writing g2o pose-graph files (3D: VERTEX_SE3:QUAT, EDGE_SE3:QUAT).
//
// VERTEX_SE3:QUAT id x y z qx qy qz qw
// EDGE_SE3:QUAT from to x y z qx qy qz qw I11 I12 .. I16 I22 .. I66   (upper triangle, row-major)
// g2o's EdgeSE3 error is [t; qvec] with qvec the vector part of the error quaternion (~ phi / 2).
// PoseGraph stores the information on [t; phi], so reading maps I -> D I D with
// D = diag(1, 1, 1, 1/2, 1/2, 1/2) and writing maps it back; a round trip is exact.
// Other tags (FIX, PARAMS_*) are ignored; 2D tags (VERTEX_SE2, EDGE_SE2) are rejected with a
// message, since Cairn models SE(3) graphs.
#pragma once

#include <stdexcept>
#include <string>

#include "cairn/backend/pose_graph.h"

namespace cairn::backend {

// Thrown for unreadable files and malformed lines; the message is "<file>:<line>: <what>".
class G2oError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

PoseGraph ReadG2o(const std::string& path);

// Writes vertices (sorted by id) and edges with full precision. Throws G2oError when the file
// cannot be written.
void WriteG2o(const std::string& path, const PoseGraph& graph);

}  // namespace cairn::backend
