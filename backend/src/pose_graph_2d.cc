#include "cairn/backend/pose_graph_2d.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "cairn/core/stopwatch.h"
#include "pose_graph_internal.h"

namespace cairn::backend {
namespace {

using factors::SE2d;

// Step 1 of the chordal initialisation: headings from the relaxed problem on (cos, sin).
std::unordered_map<int, double> ChordalHeadings(const PoseGraph2d& graph,
                                                const std::vector<int>& ids,
                                                const std::unordered_map<int, int>& index) {
  const int n = static_cast<int>(ids.size()) - 1;
  const int m = static_cast<int>(graph.edges.size());
  // Per edge: sqrt(kappa) (z_j - M_ij z_i) = 0, two rows; the anchor's z = (1, 0) moves right.
  internal::Triplets a;
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(2 * m, 1);
  for (int k = 0; k < m; ++k) {
    const PoseGraph2dEdge& e = graph.edges[k];
    const double w = std::sqrt(SeSyncWeights(e).kappa);
    const Eigen::Matrix2d M = e.from_T_to.Rotation();
    const int i = index.at(e.from);
    const int j = index.at(e.to);
    for (int r = 0; r < 2; ++r) {
      if (j >= 0) {
        a.emplace_back(2 * k + r, 2 * j + r, w);
      } else if (r == 0) {
        b(2 * k + r, 0) -= w;
      }
      for (int c = 0; c < 2; ++c) {
        if (i >= 0) {
          a.emplace_back(2 * k + r, 2 * i + c, -w * M(r, c));
        } else if (c == 0) {
          b(2 * k + r, 0) += w * M(r, 0);
        }
      }
    }
  }
  const Eigen::MatrixXd z = internal::SolveLeastSquares(2 * m, 2 * n, a, b);
  std::unordered_map<int, double> headings;
  for (int id : ids) {
    const int i = index.at(id);
    headings[id] = i < 0 ? 0.0 : std::atan2(z(2 * i + 1, 0), z(2 * i, 0));
  }
  return headings;
}

// Sets the chordal start on graph->poses (the anchor keeps its pose; other fixed vertices with a
// pose keep theirs).
void InitializeChordal(int anchor, PoseGraph2d* graph) {
  ChordalInitializationOptions chordal;
  chordal.anchor_id = anchor;
  const std::map<int, SE2d> poses = ChordalInitialization(*graph, chordal);
  const SE2d world_from_anchor = graph->poses.count(anchor) ? graph->poses.at(anchor) : SE2d();
  for (const auto& [id, T] : poses) {
    if (id != anchor && graph->fixed.count(id) && graph->poses.count(id)) continue;
    graph->poses[id] = world_from_anchor * T;
  }
}

}  // namespace

std::vector<int> PoseGraph2d::VertexIds() const {
  std::set<int> ids(fixed.begin(), fixed.end());
  for (const auto& [id, pose] : poses) ids.insert(id);
  for (const PoseGraph2dEdge& e : edges) {
    ids.insert(e.from);
    ids.insert(e.to);
  }
  return {ids.begin(), ids.end()};
}

void PoseGraph2d::Check() const {
  for (size_t k = 0; k < edges.size(); ++k) {
    const PoseGraph2dEdge& e = edges[k];
    std::ostringstream where;
    where << "pose graph edge " << k << " (" << e.from << " -> " << e.to << "): ";
    if (e.from == e.to) throw std::invalid_argument(where.str() + "self-loop");
    if (!e.information.allFinite() || !e.from_T_to.translation.allFinite() ||
        !std::isfinite(e.from_T_to.angle)) {
      throw std::invalid_argument(where.str() + "measurement or information is not finite");
    }
    if ((e.information - e.information.transpose()).cwiseAbs().maxCoeff() >
        1e-9 * std::max(1.0, e.information.cwiseAbs().maxCoeff())) {
      throw std::invalid_argument(where.str() + "information matrix is not symmetric");
    }
    if (Eigen::LLT<Eigen::Matrix3d>(e.information).info() != Eigen::Success) {
      throw std::invalid_argument(where.str() + "information matrix is not positive definite");
    }
    if (!poses.empty() && (poses.count(e.from) == 0 || poses.count(e.to) == 0)) {
      throw std::invalid_argument(where.str() + "refers to a vertex without a pose");
    }
  }
}

IsotropicWeights SeSyncWeights(const PoseGraph2dEdge& edge) {
  const Eigen::Matrix2d info_t = edge.information.topLeftCorner<2, 2>();
  return {2.0 / info_t.inverse().trace(), edge.information(2, 2)};
}

std::map<int, SE2d> ChordalInitialization(const PoseGraph2d& graph,
                                          const ChordalInitializationOptions& options) {
  const std::vector<int> ids = graph.VertexIds();
  const int anchor = internal::ChordalAnchor(ids, graph.edges, options.anchor_id);
  if (ids.size() == 1) return {{anchor, SE2d()}};
  const std::unordered_map<int, int> index = internal::IndexVertices(ids, anchor);
  const std::unordered_map<int, double> headings = ChordalHeadings(graph, ids, index);

  // 2. Translations: sqrt(tau) (t_j - t_i) = sqrt(tau) R_i t_ij.
  const int n = static_cast<int>(ids.size()) - 1;
  const int m = static_cast<int>(graph.edges.size());
  internal::Triplets a;
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(2 * m, 1);
  for (int k = 0; k < m; ++k) {
    const PoseGraph2dEdge& e = graph.edges[k];
    const double w = std::sqrt(SeSyncWeights(e).tau);
    const int i = index.at(e.from);
    const int j = index.at(e.to);
    b.block<2, 1>(2 * k, 0) =
        w * (factors::Rotation2(headings.at(e.from)) * e.from_T_to.translation);
    for (int r = 0; r < 2; ++r) {
      if (j >= 0) a.emplace_back(2 * k + r, 2 * j + r, w);
      if (i >= 0) a.emplace_back(2 * k + r, 2 * i + r, -w);
    }
  }
  const Eigen::MatrixXd t = internal::SolveLeastSquares(2 * m, 2 * n, a, b);
  std::map<int, SE2d> poses;
  for (int id : ids) {
    const int i = index.at(id);
    const double x = i < 0 ? 0.0 : t(2 * i, 0);
    const double y = i < 0 ? 0.0 : t(2 * i + 1, 0);
    poses.emplace(id, SE2d(x, y, headings.at(id)));
  }
  return poses;
}

double SeSyncObjective(const PoseGraph2d& graph, const std::map<int, SE2d>& poses) {
  double f = 0.0;
  for (const PoseGraph2dEdge& e : graph.edges) {
    const auto [pi, pj] = internal::EdgePoses(poses, e, "SeSyncObjective");
    const IsotropicWeights w = SeSyncWeights(e);
    const Eigen::Matrix2d Ri = pi->Rotation();
    const Eigen::Matrix2d Rj = pj->Rotation();
    f += w.kappa * (Rj - Ri * e.from_T_to.Rotation()).squaredNorm();
    f += w.tau * (pj->translation - pi->translation - Ri * e.from_T_to.translation).squaredNorm();
  }
  return f;
}

PoseGraphSummary OptimizePoseGraph(const PoseGraphOptimizerOptions& options, PoseGraph2d* graph) {
  options.Check();
  graph->Check();
  const std::vector<int> ids = graph->VertexIds();
  if (ids.empty()) throw std::invalid_argument("pose graph is empty");
  PoseGraphOptimizerOptions anchored = options;
  if (anchored.anchor_id < 0 && !graph->fixed.empty()) anchored.anchor_id = *graph->fixed.begin();
  const int anchor = internal::AnchorId(anchored, ids);
  PoseGraphSummary summary;

  const auto t_init = core::SteadyClock::now();
  const bool all_given = graph->poses.size() == ids.size();
  if (options.initialization == PoseGraphInitialization::kGiven && !all_given) {
    throw std::invalid_argument(
        "pose graph: initialization 'given' but some vertices have no pose");
  }
  const bool use_chordal =
      options.initialization == PoseGraphInitialization::kChordal ||
      (options.initialization == PoseGraphInitialization::kGivenOrChordal && !all_given);
  if (use_chordal) InitializeChordal(anchor, graph);
  summary.initialization = use_chordal ? "chordal" : "given";
  summary.initialization_seconds = core::SecondsSince(t_init);

  std::map<int, std::array<double, 3>> params;
  for (const auto& [id, T] : graph->poses) T.ToData(params[id].data());
  factors::SE2Manifold manifold;  // outlives the problem
  ceres::Problem problem(internal::ProblemOptions());
  for (const PoseGraph2dEdge& e : graph->edges) {
    std::unique_ptr<ceres::CostFunction> cost;
    if (options.cost == PoseGraphCost::kGeodesic) {
      cost = factors::RelativeSE2CostWithInformation(e.from_T_to, e.information);
    } else {
      const IsotropicWeights w = SeSyncWeights(e);
      cost = factors::ChordalSE2CostWithWeights(e.from_T_to, w.tau, w.kappa);
    }
    problem.AddResidualBlock(cost.release(), internal::EdgeLoss(options), params[e.from].data(),
                             params[e.to].data());
  }
  std::vector<int> constant(graph->fixed.begin(), graph->fixed.end());
  constant.push_back(anchor);
  internal::SolveWithConstantBlocks(options, &manifold, constant, &params, &problem, &summary);
  if (!summary.usable) return summary;  // the given (or chordal) poses stay
  for (const auto& [id, p] : params) graph->poses[id] = SE2d::FromData(p.data());
  return summary;
}

}  // namespace cairn::backend
