// Pose-graph optimisation over SE(3) (odometry + loop closures) and Sim(3) (monocular loop
// closure, where the scale drifts), solved with Ceres.
//
// SE(3) costs (PoseGraphOptimizerOptions::cost):
//  - kGeodesic: factors::RelativeSE3 residual [t_E; Log(R_E)] whitened with each edge's full
//    information matrix (PoseGraph stores it on that residual): the usual g2o-style objective.
//  - kChordal: SE-Sync's isotropic objective sum kappa |R_j - R_i R_ij|_F^2 + tau |t_j - t_i -
//    R_i t_ij|^2 (weights from SeSyncWeights), for comparison with SE-Sync's published optima.
// The anchor vertex is held constant (gauge freedom). Every solve returns a PoseGraphSummary.
#pragma once

#include <map>
#include <string>

#include <ceres/types.h>

#include "cairn/backend/chordal_initialization.h"
#include "cairn/backend/pose_graph.h"
#include "cairn/factors/sim3.h"

namespace cairn::backend {

enum class PoseGraphCost { kGeodesic, kChordal };
const char* ToString(PoseGraphCost cost);
// Throws std::invalid_argument listing the known names ("geodesic", "chordal").
PoseGraphCost PoseGraphCostFromString(const std::string& name);

enum class PoseGraphInitialization {
  kGiven,          // the graph's vertex poses (all vertices must have one)
  kChordal,        // ChordalInitialization, whatever the graph holds
  kGivenOrChordal  // the given poses when every vertex has one, else chordal
};
const char* ToString(PoseGraphInitialization init);
PoseGraphInitialization PoseGraphInitializationFromString(const std::string& name);

struct PoseGraphOptimizerOptions {
  PoseGraphCost cost = PoseGraphCost::kGeodesic;  // objective
  PoseGraphInitialization initialization = PoseGraphInitialization::kGivenOrChordal;
  ceres::TrustRegionStrategyType strategy = ceres::LEVENBERG_MARQUARDT;   // or DOGLEG
  ceres::LinearSolverType linear_solver = ceres::SPARSE_NORMAL_CHOLESKY;  // SuiteSparse
  int max_iterations = 200;                                               // trust-region iterations
  double function_tolerance = 1e-12;   // relative cost decrease to stop
  double gradient_tolerance = 1e-12;   // max-norm of the gradient to stop
  double parameter_tolerance = 1e-12;  // relative step size to stop
  int anchor_id = -1;                  // vertex held fixed; -1: the smallest id
  double huber_delta = 0.0;            // > 0: Huber loss on each edge (whitened units)
  int num_threads = 1;                 // Ceres threads
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

struct PoseGraphSummary {
  std::string initialization;  // "given" or "chordal"
  double initial_cost = 0.0;   // Ceres cost (1/2 sum |r|^2) at the start
  double final_cost = 0.0;     // Ceres cost at the end
  int iterations = 0;          // trust-region iterations
  bool converged = false;      // Ceres reported convergence
  // The solve finished (converged or ran out of iterations) with finite initial and final costs,
  // so the poses may be used. False (a non-finite cost, an overflowing measurement or
  // information, a failed linear solve): the graph keeps the poses it was given (after the
  // chordal initialisation when one ran) and ceres_report says why. Check it before using them.
  bool usable = false;
  double initialization_seconds = 0.0;
  double solve_seconds = 0.0;
  std::string ceres_report;  // Ceres' one-line summary
};

// Optimises the poses of `graph` in place (graph->poses gets every vertex).
PoseGraphSummary OptimizePoseGraph(const PoseGraphOptimizerOptions& options, PoseGraph* graph);

// Sim(3) pose graph: vertices world_from_body similarities, edges relative Sim(3) measurements
// with 7x7 information on [t_E; Log(R_E); log s_E] (factors::RelativeSim3).
struct Sim3PoseGraphEdge {
  int from = 0;
  int to = 0;
  factors::Sim3d from_S_to;
  Eigen::Matrix<double, 7, 7> information = Eigen::Matrix<double, 7, 7>::Identity();
};
struct Sim3PoseGraph {
  std::map<int, factors::Sim3d> poses;  // every vertex must have an initial pose
  std::vector<Sim3PoseGraphEdge> edges;
};
// Optimises in place with the anchor fixed; only kGeodesic cost and kGiven initialisation apply.
PoseGraphSummary OptimizeSim3PoseGraph(const PoseGraphOptimizerOptions& options,
                                       Sim3PoseGraph* graph);

}  // namespace cairn::backend
