#include "pose_graph_internal.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include <Eigen/SparseCholesky>

#include "cairn/core/stopwatch.h"

namespace cairn::backend::internal {

std::unordered_map<int, int> IndexVertices(const std::vector<int>& ids, int anchor) {
  std::unordered_map<int, int> index;
  int next = 0;
  for (int id : ids) index[id] = id == anchor ? -1 : next++;
  return index;
}

void CheckConnected(const std::vector<std::pair<int, int>>& links, const std::vector<int>& ids,
                    int anchor) {
  std::unordered_map<int, std::vector<int>> adjacency;
  for (const auto& [from, to] : links) {
    adjacency[from].push_back(to);
    adjacency[to].push_back(from);
  }
  std::unordered_map<int, bool> seen;
  std::queue<int> queue;
  queue.push(anchor);
  seen[anchor] = true;
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop();
    for (int w : adjacency[v]) {
      if (!seen[w]) {
        seen[w] = true;
        queue.push(w);
      }
    }
  }
  for (int id : ids) {
    if (!seen[id]) {
      throw std::invalid_argument("chordal initialisation: vertex " + std::to_string(id) +
                                  " is not connected to the anchor vertex " +
                                  std::to_string(anchor));
    }
  }
}

Eigen::MatrixXd SolveLeastSquares(int rows, int cols, const Triplets& a, const Eigen::MatrixXd& b) {
  using SparseMatrix = Eigen::SparseMatrix<double>;
  SparseMatrix A(rows, cols);
  A.setFromTriplets(a.begin(), a.end());
  const SparseMatrix At = A.transpose();
  const SparseMatrix H = At * A;
  Eigen::SimplicialLDLT<SparseMatrix> solver(H);
  if (solver.info() != Eigen::Success) {
    throw std::invalid_argument("chordal initialisation: normal equations are singular");
  }
  return solver.solve(At * b);
}

int AnchorId(const PoseGraphOptimizerOptions& options, const std::vector<int>& ids) {
  if (options.anchor_id < 0) return ids.front();
  if (!std::binary_search(ids.begin(), ids.end(), options.anchor_id)) {
    throw std::invalid_argument("pose graph: anchor_id " + std::to_string(options.anchor_id) +
                                " is not a vertex of the graph");
  }
  return options.anchor_id;
}

ceres::Solver::Options ToCeresOptions(const PoseGraphOptimizerOptions& o) {
  ceres::Solver::Options s;
  s.trust_region_strategy_type = o.strategy;
  s.linear_solver_type = o.linear_solver;
  s.max_num_iterations = o.max_iterations;
  s.function_tolerance = o.function_tolerance;
  s.gradient_tolerance = o.gradient_tolerance;
  s.parameter_tolerance = o.parameter_tolerance;
  s.num_threads = o.num_threads;
  s.logging_type = ceres::SILENT;
  return s;
}

ceres::Problem::Options ProblemOptions() {
  ceres::Problem::Options o;
  o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return o;
}

ceres::LossFunction* EdgeLoss(const PoseGraphOptimizerOptions& options) {
  return options.huber_delta > 0.0 ? new ceres::HuberLoss(options.huber_delta) : nullptr;
}

void Solve(const PoseGraphOptimizerOptions& options, ceres::Problem* problem,
           PoseGraphSummary* summary) {
  const auto t_solve = core::SteadyClock::now();
  ceres::Solver::Summary s;
  ceres::Solve(ToCeresOptions(options), problem, &s);
  summary->solve_seconds = core::SecondsSince(t_solve);
  summary->initial_cost = s.initial_cost;
  summary->final_cost = s.final_cost;
  summary->iterations = static_cast<int>(s.iterations.size()) - 1;
  summary->converged = s.termination_type == ceres::CONVERGENCE;
  summary->usable = s.IsSolutionUsable() && std::isfinite(s.initial_cost) &&
                    std::isfinite(s.final_cost) && s.final_cost >= 0.0;
  summary->ceres_report = s.BriefReport();
}

}  // namespace cairn::backend::internal
