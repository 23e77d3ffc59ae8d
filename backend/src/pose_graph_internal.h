// Pieces shared by the SE(3), Sim(3) and SE(2) pose-graph code (chordal_initialization.cc,
// pose_graph_optimizer.cc, pose_graph_2d.cc): connectivity, sparse least squares, Ceres set-up.
#pragma once

#include <algorithm>
#include <array>
#include <map>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/SparseCore>

#include "cairn/backend/pose_graph_optimizer.h"

namespace cairn::backend::internal {

using Triplets = std::vector<Eigen::Triplet<double>>;

// Throws std::invalid_argument ("chordal initialisation: vertex V is not connected to the anchor
// vertex A") unless every id of `ids` is reachable from `anchor` over the (from, to) `links`.
void CheckConnected(const std::vector<std::pair<int, int>>& links, const std::vector<int>& ids,
                    int anchor);

// The chordal initialisation's set-up shared by SE(3) and SE(2) graphs: the anchor
// (`anchor_id`, or the smallest id when -1), checked to be a vertex to which every vertex is
// connected over the edges (from, to). Throws std::invalid_argument for a graph without edges, an
// unknown anchor or a disconnected vertex.
template <typename Edge>
int ChordalAnchor(const std::vector<int>& ids, const std::vector<Edge>& edges, int anchor_id) {
  if (ids.empty() || edges.empty()) {
    throw std::invalid_argument("chordal initialisation: the pose graph has no edges");
  }
  const int anchor = anchor_id < 0 ? ids.front() : anchor_id;
  if (!std::binary_search(ids.begin(), ids.end(), anchor)) {
    throw std::invalid_argument("chordal initialisation: anchor vertex " + std::to_string(anchor) +
                                " is not in the graph");
  }
  std::vector<std::pair<int, int>> links;
  links.reserve(edges.size());
  for (const Edge& e : edges) links.emplace_back(e.from, e.to);
  CheckConnected(links, ids, anchor);
  return anchor;
}

// The poses of `edge`'s two vertices in `poses`; std::invalid_argument ("<who>: vertex V has no
// pose") when one is missing.
template <typename Pose, typename Edge>
std::pair<const Pose*, const Pose*> EdgePoses(const std::map<int, Pose>& poses, const Edge& edge,
                                              const char* who) {
  const auto pi = poses.find(edge.from);
  const auto pj = poses.find(edge.to);
  if (pi == poses.end() || pj == poses.end()) {
    throw std::invalid_argument(std::string(who) + ": vertex " +
                                std::to_string(pi == poses.end() ? edge.from : edge.to) +
                                " has no pose");
  }
  return {&pi->second, &pj->second};
}

// Dense index of each non-anchor vertex of `ids` (the anchor -> -1).
std::unordered_map<int, int> IndexVertices(const std::vector<int>& ids, int anchor);

// Solves the normal equations of A x = b (A rows x cols, given by triplets) for every column of
// b. Throws std::invalid_argument when they are singular.
Eigen::MatrixXd SolveLeastSquares(int rows, int cols, const Triplets& a, const Eigen::MatrixXd& b);

// options.anchor_id, or the smallest of `ids` when it is -1; std::invalid_argument when the
// anchor is not one of `ids` (sorted).
int AnchorId(const PoseGraphOptimizerOptions& options, const std::vector<int>& ids);

ceres::Solver::Options ToCeresOptions(const PoseGraphOptimizerOptions& options);
ceres::Problem::Options ProblemOptions();  // the problem does not own the manifold
ceres::LossFunction* EdgeLoss(const PoseGraphOptimizerOptions& options);  // nullptr: none
// Solves `problem` and fills the Ceres fields and solve_seconds of `summary`.
void Solve(const PoseGraphOptimizerOptions& options, ceres::Problem* problem,
           PoseGraphSummary* summary);

// Sets `manifold` (which must outlive the problem) on every pose block of `params`, holds the
// blocks of `constant` ids constant, solves, and fills `summary`.
template <size_t kAmbient>
void SolveWithConstantBlocks(const PoseGraphOptimizerOptions& options, ceres::Manifold* manifold,
                             const std::vector<int>& constant,
                             std::map<int, std::array<double, kAmbient>>* params,
                             ceres::Problem* problem, PoseGraphSummary* summary) {
  for (auto& [id, p] : *params) {
    if (problem->HasParameterBlock(p.data())) problem->SetManifold(p.data(), manifold);
  }
  for (int id : constant) {
    double* block = (*params)[id].data();
    if (problem->HasParameterBlock(block)) problem->SetParameterBlockConstant(block);
  }
  Solve(options, problem, summary);
}

}  // namespace cairn::backend::internal
