#include "cairn/backend/pose_graph_optimizer.h"

#include <chrono>
#include <memory>
#include <stdexcept>

#include <ceres/autodiff_cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include "cairn/core/enum_names.h"
#include "cairn/core/stopwatch.h"
#include "cairn/factors/pose_manifold.h"
#include "cairn/factors/relative_pose_factors.h"
#include "pose_graph_internal.h"

namespace cairn::backend {
namespace {

using Clock = core::SteadyClock;

// SE-Sync's chordal edge cost: r = [sqrt(tau) (t_j - t_i - R_i t_ij); sqrt(kappa) vec(R_j - R_i
// R_ij)], so that |r|^2 is the edge's term of SeSyncObjective.
struct ChordalEdgeCost {
  ChordalEdgeCost(const factors::SE3d& from_T_to, const IsotropicWeights& w)
      : R_ij(from_T_to.rotation().Matrix()),
        t_ij(from_T_to.translation()),
        sqrt_tau(std::sqrt(w.tau)),
        sqrt_kappa(std::sqrt(w.kappa)) {}

  template <typename T>
  bool operator()(const T* pose_i, const T* pose_j, T* residuals) const {
    const factors::SE3<T> Ti = factors::SE3<T>::FromData(pose_i);
    const factors::SE3<T> Tj = factors::SE3<T>::FromData(pose_j);
    const Eigen::Matrix<T, 3, 3> Ri = Ti.rotation().Matrix();
    Eigen::Map<Eigen::Matrix<T, 12, 1>> r(residuals);
    r.template head<3>() =
        T(sqrt_tau) * (Tj.translation() - Ti.translation() - Ri * t_ij.template cast<T>());
    const Eigen::Matrix<T, 3, 3> D = Tj.rotation().Matrix() - Ri * R_ij.template cast<T>();
    for (int c = 0; c < 3; ++c) r.template segment<3>(3 + 3 * c) = T(sqrt_kappa) * D.col(c);
    return true;
  }

  Eigen::Matrix3d R_ij;
  Eigen::Vector3d t_ij;
  double sqrt_tau;
  double sqrt_kappa;
};

// Sets `manifold` on every pose block, holds the anchor constant, solves, and fills `summary`.
template <size_t kAmbient>
void SolveAnchored(const PoseGraphOptimizerOptions& options, ceres::Manifold* manifold, int anchor,
                   std::map<int, std::array<double, kAmbient>>* params, ceres::Problem* problem,
                   PoseGraphSummary* summary) {
  internal::SolveWithConstantBlocks(options, manifold, {anchor}, params, problem, summary);
}

}  // namespace

namespace {
constexpr core::EnumNames<PoseGraphCost, 2> kCostNames("pose graph cost",
                                                       {{{PoseGraphCost::kGeodesic, "geodesic"},
                                                         {PoseGraphCost::kChordal, "chordal"}}});
}  // namespace

const char* ToString(PoseGraphCost cost) { return kCostNames.ToString(cost); }

PoseGraphCost PoseGraphCostFromString(const std::string& name) {
  return kCostNames.FromString(name);
}

namespace {
constexpr core::EnumNames<PoseGraphInitialization, 3> kInitializationNames(
    "pose graph initialisation",
    {{{PoseGraphInitialization::kGiven, "given"},
      {PoseGraphInitialization::kChordal, "chordal"},
      {PoseGraphInitialization::kGivenOrChordal, "given-or-chordal"}}});
}  // namespace

const char* ToString(PoseGraphInitialization init) { return kInitializationNames.ToString(init); }

PoseGraphInitialization PoseGraphInitializationFromString(const std::string& name) {
  return kInitializationNames.FromString(name);
}

void PoseGraphOptimizerOptions::Check() const {
  if (max_iterations < 0) throw std::invalid_argument("max_iterations must be >= 0");
  if (!(function_tolerance >= 0.0)) throw std::invalid_argument("function_tolerance must be >= 0");
  if (!(gradient_tolerance >= 0.0)) throw std::invalid_argument("gradient_tolerance must be >= 0");
  if (!(parameter_tolerance >= 0.0)) {
    throw std::invalid_argument("parameter_tolerance must be >= 0");
  }
  if (!(huber_delta >= 0.0)) throw std::invalid_argument("huber_delta must be >= 0");
  if (num_threads < 1) throw std::invalid_argument("num_threads must be >= 1");
}

PoseGraphSummary OptimizePoseGraph(const PoseGraphOptimizerOptions& options, PoseGraph* graph) {
  options.Check();
  graph->Check();
  const std::vector<int> ids = graph->VertexIds();
  if (ids.empty()) throw std::invalid_argument("pose graph is empty");
  const int anchor = internal::AnchorId(options, ids);
  PoseGraphSummary summary;

  const auto t_init = Clock::now();
  const bool all_given = graph->poses.size() == ids.size();
  bool use_chordal =
      options.initialization == PoseGraphInitialization::kChordal ||
      (options.initialization == PoseGraphInitialization::kGivenOrChordal && !all_given);
  if (options.initialization == PoseGraphInitialization::kGiven && !all_given) {
    throw std::invalid_argument(
        "pose graph: initialization 'given' but some vertices have no pose");
  }
  if (use_chordal) {
    ChordalInitializationOptions chordal;
    chordal.anchor_id = anchor;
    const auto poses = ChordalInitialization(*graph, chordal);
    // Keep the anchor where the graph had it, if it had one.
    const factors::SE3d world_from_anchor =
        graph->poses.count(anchor) ? graph->poses.at(anchor) : factors::SE3d();
    for (const auto& [id, T] : poses) graph->poses[id] = world_from_anchor * T;
  }
  summary.initialization = use_chordal ? "chordal" : "given";
  summary.initialization_seconds = core::SecondsSince(t_init);

  std::map<int, std::array<double, 7>> params;
  for (const auto& [id, T] : graph->poses) T.ToData(params[id].data());

  factors::SE3Manifold manifold;  // outlives the problem
  ceres::Problem problem(internal::ProblemOptions());
  for (const PoseGraphEdge& e : graph->edges) {
    std::unique_ptr<ceres::CostFunction> cost;
    if (options.cost == PoseGraphCost::kGeodesic) {
      cost = factors::RelativeSE3CostWithInformation(e.from_T_to, e.information);
    } else {
      cost = std::make_unique<ceres::AutoDiffCostFunction<ChordalEdgeCost, 12, 7, 7>>(
          new ChordalEdgeCost(e.from_T_to, SeSyncWeights(e)));
    }
    problem.AddResidualBlock(cost.release(), internal::EdgeLoss(options), params[e.from].data(),
                             params[e.to].data());
  }
  SolveAnchored(options, &manifold, anchor, &params, &problem, &summary);
  if (!summary.usable) return summary;  // the given (or chordal) poses stay
  for (const auto& [id, p] : params) graph->poses[id] = factors::SE3d::FromData(p.data());
  return summary;
}

PoseGraphSummary OptimizeSim3PoseGraph(const PoseGraphOptimizerOptions& options,
                                       Sim3PoseGraph* graph) {
  options.Check();
  if (options.cost != PoseGraphCost::kGeodesic) {
    throw std::invalid_argument("Sim(3) pose graph: only the geodesic cost is available");
  }
  if (graph->poses.empty()) throw std::invalid_argument("Sim(3) pose graph has no vertices");
  std::vector<int> ids;
  for (const auto& [id, S] : graph->poses) ids.push_back(id);
  const int anchor = internal::AnchorId(options, ids);
  PoseGraphSummary summary;
  summary.initialization = "given";

  std::map<int, std::array<double, 8>> params;
  for (const auto& [id, S] : graph->poses) S.ToData(params[id].data());
  factors::Sim3Manifold manifold;  // outlives the problem
  ceres::Problem problem(internal::ProblemOptions());
  for (size_t k = 0; k < graph->edges.size(); ++k) {
    const Sim3PoseGraphEdge& e = graph->edges[k];
    if (params.count(e.from) == 0 || params.count(e.to) == 0) {
      throw std::invalid_argument("Sim(3) pose graph edge " + std::to_string(k) +
                                  " refers to a vertex without a pose");
    }
    problem.AddResidualBlock(
        factors::RelativeSim3CostWithInformation(e.from_S_to, e.information).release(),
        internal::EdgeLoss(options), params[e.from].data(), params[e.to].data());
  }
  SolveAnchored(options, &manifold, anchor, &params, &problem, &summary);
  if (!summary.usable) return summary;  // the given poses stay
  for (const auto& [id, p] : params) graph->poses[id] = factors::Sim3d::FromData(p.data());
  return summary;
}

}  // namespace cairn::backend
