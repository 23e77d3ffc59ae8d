// Loop correction over the Map: an accepted loop (keyframe `query` recognised in the older keyframe
// `match`) closes the drift of the keyframes in between (ORB-SLAM's LoopClosing::CorrectLoop).
//
// Frames: poses are world_from_body (Map convention). The loop measurement is match_S_query, the
// query body frame in the match body frame, a similarity (s, R, t): p_match = s R p_query + t.
// Metric maps (stereo, RGB-D, inertial) have s = 1 and are corrected in SE(3); monocular maps in
// Sim(3), where s absorbs the scale drift.
//
// CorrectLoop does (taking the Map's locks itself: steps 1-3 under the write lock, the solve
// under none, 4 under the write lock; the caller must be the Map's only writer meanwhile, e.g.
// the mapping thread):
//  1. propagation: the query keyframe gets world_S_query' = world_T_match * match_S_query, and
//     each keyframe i of its covisible neighbourhood (covisibility weight >= 1 with query) the
//     same rigid correction, world_S_i' = world_S_query' * query_T_i (relative poses before the
//     correction are kept);
//  2. fusion: the landmark pairs (keep, remove) found by the caller's guided matching are merged
//     (Map::MergeLandmarks; `keep` is usually the match side's older landmark);
//  3. essential graph (Mur-Artal & Tardos, ORB-SLAM2 T-RO 2017, sec. VI-E): vertices all Map
//     keyframes, initial values the propagated poses; edges: the spanning tree, covisibility
//     with weight >= min_covisibility_weight, the loop links that fusion created between the
//     query neighbourhood and the rest, this loop and `previous_loops`. Measurements of tree and
//     covisibility edges are the relative poses BEFORE the correction (odometry); loop links are
//     measured from the propagated poses. Solved with OptimizeSim3PoseGraph (mono) or
//     OptimizePoseGraph (metric), the match keyframe held fixed;
//  4. write-back: every keyframe gets its optimised pose (Sim(3): rotation and translation; the
//     scale is applied to the points it carries), every landmark moves with its reference
//     keyframe r (inverse-depth host, else its smallest-id observer):
//     p' = world_S_r' * world_T_r^-1 * p, the pose of r before the correction. Inverse-depth
//     landmarks keep their bearing; their inverse depth is divided by the reference's scale.
#pragma once

#include <map>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "cairn/backend/loop_constraint.h"
#include "cairn/backend/map.h"
#include "cairn/backend/pose_graph_optimizer.h"
#include "cairn/factors/sim3.h"

namespace cairn::backend {

struct LoopCorrectionOptions {
  bool fix_scale = true;              // metric map: SE(3); false: Sim(3) (monocular)
  int min_covisibility_weight = 100;  // strong covisibility edges of the essential graph (>= 1)
  int min_loop_link_weight = 15;      // new links after fusion that become loop edges (>= 1)
  PoseGraphOptimizerOptions solver = EssentialGraphSolverDefaults();
  // Throws std::invalid_argument naming the bad field ("LoopCorrectionOptions.<field>").
  void Check() const;

  static PoseGraphOptimizerOptions EssentialGraphSolverDefaults() {
    PoseGraphOptimizerOptions s;
    s.initialization = PoseGraphInitialization::kGiven;
    s.max_iterations = 20;  // ORB-SLAM: 20 Levenberg-Marquardt iterations
    s.function_tolerance = 1e-8;
    s.gradient_tolerance = 1e-10;
    s.parameter_tolerance = 1e-8;
    return s;
  }
};

struct LoopCorrectionSummary {
  int propagated_keyframes = 0;  // query and its neighbourhood
  int fused_landmarks = 0;
  int tree_edges = 0;
  int covisibility_edges = 0;
  int loop_edges = 0;  // this loop, previous loops and the links fusion created
  int keyframes = 0;   // vertices
  int landmarks_moved = 0;
  // The correction of every keyframe, world_S_i' * world_T_i^-1 (its points move by it; scale 1
  // for metric maps): what moves anything expressed in the old map near keyframe i.
  std::map<KeyframeId, factors::Sim3d> corrections;
  // pose_graph.usable false: the solve failed (a non-finite cost); the keyframes and points were
  // left where they were (fused landmarks stay fused) and `corrections` is empty.
  PoseGraphSummary pose_graph;
  double seconds = 0.0;
};

// Corrects `map` for `loop` (see the header comment). `fuse` lists (keep, remove) landmark pairs;
// pairs naming a landmark no longer in the Map, or already merged, are skipped. Throws
// std::invalid_argument for bad options, unknown keyframes, query == match or a non-finite loop
// measurement, before anything is changed.
LoopCorrectionSummary CorrectLoop(const LoopConstraint& loop,
                                  const std::vector<LoopConstraint>& previous_loops,
                                  const std::vector<std::pair<LandmarkId, LandmarkId>>& fuse,
                                  const LoopCorrectionOptions& options, Map* map);

}  // namespace cairn::backend
