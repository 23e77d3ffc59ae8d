// Pose graphs over SE(2): planar world_from_body poses [x, y, theta], relative-pose edges, 2D
// chordal initialisation, SE-Sync's 2D objective and the optimiser (the 2D twins of
// pose_graph.h, chordal_initialization.h and pose_graph_optimizer.h; g2o I/O in g2o_io.h).
//
// An edge (from, to) measures from_T_to = world_from_from^-1 * world_from_to with a 3x3
// information matrix on g2o's EdgeSE2 error r = [R_z^T (R_i^T (t_j - t_i) - t_z); Wrap(theta_j -
// theta_i - theta_z)] (metres, radians; factors/se2.h), exactly as EDGE_SE2 lines store it.
//
// SE-Sync's 2D isotropic weights (Rosen et al., IJRR 2019; its g2o reader): tau = 2 / tr(I_tt^-1)
// from the 2x2 translation block, kappa = I_theta_theta. Its objective is
//   F = sum_ij kappa_ij |R_j - R_i R_ij|_F^2 + tau_ij |t_j - t_i - R_i t_ij|^2,
// the function its published optima (manhattan 6.432e3, CSAIL 3.170e1, ...) refer to.
//
// 2D chordal initialisation (Carlone et al., ICRA 2015, in the plane):
//  1. rotations: relax each R_i to z_i = (c_i, s_i) in R^2 and solve the linear least squares
//       min sum_ij kappa_ij |z_j - M(theta_ij) z_i|^2,  z_anchor = (1, 0),
//     with M(theta) = [[cos, -sin], [sin, cos]] (complex multiplication by e^{i theta}); then
//     theta_i = atan2(s_i, c_i) (the projection of z_i onto the unit circle);
//  2. translations with the rotations fixed: min sum_ij tau_ij |t_j - t_i - R_i t_ij|^2,
//     t_anchor = 0.
// Both are sparse normal-equation solves (Eigen SimplicialLDLT).
#pragma once

#include <map>
#include <set>
#include <vector>

#include <Eigen/Core>

#include "cairn/backend/chordal_initialization.h"
#include "cairn/backend/pose_graph_optimizer.h"
#include "cairn/factors/se2.h"

namespace cairn::backend {

struct PoseGraph2dEdge {
  int from = 0;                                               // vertex id
  int to = 0;                                                 // vertex id
  factors::SE2d from_T_to;                                    // measurement
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();  // on [r_t (2); r_theta]
};

struct PoseGraph2d {
  // Vertex id -> world_from_body. A graph read without VERTEX_SE2 lines has no poses.
  std::map<int, factors::SE2d> poses;
  std::vector<PoseGraph2dEdge> edges;
  // Vertices held at their pose by the optimiser (g2o FIX lines).
  std::set<int> fixed;

  // Ids of all vertices mentioned by edges, poses or `fixed`, sorted.
  std::vector<int> VertexIds() const;
  // Throws std::invalid_argument when an edge is a self-loop, refers to a vertex without a pose
  // (when poses are given), or its information matrix is not finite, symmetric and positive
  // definite.
  void Check() const;
};

IsotropicWeights SeSyncWeights(const PoseGraph2dEdge& edge);

// world_from_body for every vertex (the anchor at the identity; -1 takes the smallest id).
// Throws std::invalid_argument when the graph has no edges, the anchor is unknown, or a vertex
// is not connected to the anchor.
std::map<int, factors::SE2d> ChordalInitialization(
    const PoseGraph2d& graph, const ChordalInitializationOptions& options = {});

// SE-Sync's 2D objective F (see above) at `poses` (every vertex must have one).
double SeSyncObjective(const PoseGraph2d& graph, const std::map<int, factors::SE2d>& poses);

// Optimises the poses of `graph` in place, with the options of the SE(3) optimiser:
//  - kGeodesic: factors::RelativeSE2 whitened by each edge's information (g2o's chi-square / 2);
//  - kChordal: factors::ChordalSE2 with SE-Sync's weights (Ceres cost = F / 2).
// The anchor (options.anchor_id; else the smallest id of `graph.fixed`; else the smallest vertex
// id) and every vertex of `graph.fixed` are held constant. With the chordal start the anchor
// keeps its given pose (identity when it has none), and the other fixed vertices keep theirs.
PoseGraphSummary OptimizePoseGraph(const PoseGraphOptimizerOptions& options, PoseGraph2d* graph);

}  // namespace cairn::backend
