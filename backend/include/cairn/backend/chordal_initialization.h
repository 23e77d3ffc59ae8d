// Chordal initialisation of SE(3) pose graphs and SE-Sync's objective.
//
// Carlone, Tron, Daniilidis, Dellaert, "Initialization techniques for 3D SLAM: a survey on
// rotation estimation and its use in pose graph optimization", ICRA 2015:
//  1. rotations: relax R_i to arbitrary 3x3 matrices and solve the linear least squares
//       min sum_ij kappa_ij |R_j - R_i R_ij|_F^2,  R_anchor = I,
//     (the rows of R decouple: x_j = R_ij^T x_i for each row x of R), then project each R_i onto
//     SO(3) with an SVD;
//  2. translations: with the rotations fixed, min sum_ij tau_ij |t_j - t_i - R_i t_ij|^2,
//     t_anchor = 0.
// Both are sparse normal-equation solves (Eigen SimplicialLDLT).
//
// The isotropic weights follow SE-Sync (Rosen et al., IJRR 2019) from the g2o information I:
// tau = 3 / tr(I_tt^-1), kappa = 3 / (2 tr(I_qq^-1)), where I_qq is the g2o rotation block on the
// quaternion vector part; PoseGraph stores information on phi = 2 qvec, so I_qq = 4 I_phiphi.
#pragma once

#include <map>

#include "cairn/backend/pose_graph.h"

namespace cairn::backend {

struct IsotropicWeights {
  double tau = 1.0;    // translation weight
  double kappa = 1.0;  // rotation weight
};
IsotropicWeights SeSyncWeights(const PoseGraphEdge& edge);

struct ChordalInitializationOptions {
  // Vertex fixed at the identity; -1 takes the smallest vertex id.
  int anchor_id = -1;
};

// world_from_body for every vertex of the graph. Throws std::invalid_argument when the graph is
// empty, the anchor is unknown, or some vertex is not connected to the anchor.
std::map<int, factors::SE3d> ChordalInitialization(
    const PoseGraph& graph, const ChordalInitializationOptions& options = {});

// SE-Sync's objective  sum_ij kappa_ij |R_j - R_i R_ij|_F^2 + tau_ij |t_j - t_i - R_i t_ij|^2
// evaluated at `poses` (every vertex must have a pose; std::invalid_argument otherwise).
double SeSyncObjective(const PoseGraph& graph, const std::map<int, factors::SE3d>& poses);

}  // namespace cairn::backend
