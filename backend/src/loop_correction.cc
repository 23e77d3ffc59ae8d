#include "cairn/backend/loop_correction.h"

#include <algorithm>
#include <map>
#include <set>
#include <stdexcept>
#include <string>

#include "cairn/core/check.h"
#include "cairn/core/stopwatch.h"

namespace cairn::backend {
namespace {

using factors::SE3d;
using factors::Sim3d;
using Matrix7d = Eigen::Matrix<double, 7, 7>;

// What the solve needs, copied out of the Map under its lock.
struct EssentialGraph {
  std::map<KeyframeId, SE3d> before;    // poses before the correction
  std::map<KeyframeId, Sim3d> initial;  // propagated poses (the solve's initial values)
  std::vector<Sim3PoseGraphEdge> edges;
  std::map<LandmarkId, KeyframeId> reference;    // landmark -> reference keyframe
  std::map<LandmarkId, Eigen::Vector3d> points;  // world points before the correction
};

void CheckLoop(const LoopConstraint& loop, const Map& map, const char* what) {
  const std::string name = std::string(what) + " (" + std::to_string(loop.query) + " -> " +
                           std::to_string(loop.match) + ")";
  if (loop.query == loop.match) throw std::invalid_argument(name + ": query == match");
  map.keyframe(loop.query);
  map.keyframe(loop.match);
  const Sim3d& S = loop.match_S_query;
  if (!S.translation().allFinite() || !std::isfinite(S.scale()) || !(S.scale() > 0.0) ||
      !S.rotation().Matrix().allFinite() || !loop.information.allFinite()) {
    throw std::invalid_argument(name + ": measurement or information not finite");
  }
}

Sim3PoseGraphEdge Edge(KeyframeId from, KeyframeId to, const Sim3d& from_S_to,
                       const Matrix7d& information = Matrix7d::Identity()) {
  return {static_cast<int>(from), static_cast<int>(to), from_S_to, information};
}

// Step 1: the query's neighbourhood moved rigidly onto the loop.
std::set<KeyframeId> Propagate(const LoopConstraint& loop, const Map& map, EssentialGraph* g) {
  for (KeyframeId id : map.KeyframeIds()) {
    g->before[id] = map.keyframe(id).WorldFromBody();
    g->initial[id] = Sim3d(g->before[id]);
  }
  const Sim3d world_S_query = Sim3d(g->before.at(loop.match)) * loop.match_S_query;
  std::set<KeyframeId> neighbourhood{loop.query};
  for (const auto& [id, weight] : map.Covisible(loop.query)) neighbourhood.insert(id);
  neighbourhood.erase(loop.match);  // the fixed end of the loop keeps its pose
  const SE3d query_from_world = g->before.at(loop.query).Inverse();
  for (KeyframeId id : neighbourhood) {
    g->initial[id] = world_S_query * Sim3d(query_from_world * g->before.at(id));
  }
  return neighbourhood;
}

// Step 2: merges (keep, remove); returns how many were merged.
int Fuse(const std::vector<std::pair<LandmarkId, LandmarkId>>& fuse, Map* map) {
  int merged = 0;
  for (const auto& [keep, remove] : fuse) {
    if (keep == remove || !map->HasLandmark(keep) || !map->HasLandmark(remove)) continue;
    map->MergeLandmarks(keep, remove);
    ++merged;
  }
  return merged;
}

// Step 3: the edges, odometry measured before the correction, loop links after it.
void AddEdges(const LoopConstraint& loop, const std::vector<LoopConstraint>& previous,
              const std::set<KeyframeId>& neighbourhood,
              const std::map<KeyframeId, std::map<KeyframeId, int>>& weights_before,
              const LoopCorrectionOptions& options, const Map& map, EssentialGraph* g,
              LoopCorrectionSummary* summary) {
  std::set<std::pair<KeyframeId, KeyframeId>> linked;
  auto odometry = [&](KeyframeId a, KeyframeId b) {
    if (!linked.insert(std::minmax(a, b)).second) return false;
    g->edges.push_back(Edge(a, b, Sim3d(g->before.at(a).Inverse() * g->before.at(b))));
    return true;
  };
  for (const auto& [id, pose] : g->before) {
    const KeyframeId parent = map.Parent(id);
    if (parent >= 0 && odometry(parent, id)) ++summary->tree_edges;
  }
  for (const auto& [id, row] : weights_before) {
    for (const auto& [other, weight] : row) {
      if (other < id && weight >= options.min_covisibility_weight && odometry(other, id)) {
        ++summary->covisibility_edges;
      }
    }
  }
  auto loop_edge = [&](const LoopConstraint& l) {
    if (!g->before.count(l.query) || !g->before.count(l.match)) return;
    linked.insert(std::minmax(l.query, l.match));
    g->edges.push_back(Edge(l.match, l.query, l.match_S_query, l.information));
    ++summary->loop_edges;
  };
  loop_edge(loop);
  for (const LoopConstraint& l : previous) loop_edge(l);
  // Links fusion created between the neighbourhood and the rest, measured after propagation.
  for (KeyframeId id : neighbourhood) {
    for (const auto& [other, weight] : map.Covisible(id, options.min_loop_link_weight)) {
      if (neighbourhood.count(other) || !linked.insert(std::minmax(id, other)).second) continue;
      const auto row = weights_before.find(id);
      if (row != weights_before.end()) {
        const auto it = row->second.find(other);
        if (it != row->second.end() && it->second >= options.min_loop_link_weight) continue;
      }
      g->edges.push_back(Edge(other, id, g->initial.at(other).Inverse() * g->initial.at(id)));
      ++summary->loop_edges;
    }
  }
}

// The reference keyframe and the world point of every landmark.
void RecordLandmarks(const Map& map, EssentialGraph* g) {
  for (LandmarkId id : map.LandmarkIds()) {
    const Landmark& l = map.landmark(id);
    KeyframeId ref = l.host_keyframe_id;
    if (l.parameterization != LandmarkParameterization::kInverseDepth) {
      ref = -1;
      for (const ObservationRef& o : l.observations) {
        if (ref < 0 || o.keyframe_id < ref) ref = o.keyframe_id;
      }
    }
    if (ref < 0) continue;
    g->reference[id] = ref;
    g->points[id] = l.point_in_world;
  }
}

std::map<KeyframeId, Sim3d> Solve(const LoopConstraint& loop, const LoopCorrectionOptions& options,
                                  const EssentialGraph& g, PoseGraphSummary* summary) {
  PoseGraphOptimizerOptions solver = options.solver;
  solver.anchor_id = static_cast<int>(loop.match);
  solver.initialization = PoseGraphInitialization::kGiven;
  std::map<KeyframeId, Sim3d> out;
  if (!options.fix_scale) {
    Sim3PoseGraph graph;
    for (const auto& [id, S] : g.initial) graph.poses[static_cast<int>(id)] = S;
    graph.edges = g.edges;
    *summary = OptimizeSim3PoseGraph(solver, &graph);
    for (const auto& [id, S] : graph.poses) out[id] = S;
    return out;
  }
  PoseGraph graph;  // metric: the rigid part of every vertex and edge
  for (const auto& [id, S] : g.initial) {
    graph.poses[static_cast<int>(id)] = SE3d(S.rotation(), S.translation());
  }
  for (const Sim3PoseGraphEdge& e : g.edges) {
    graph.edges.push_back({e.from, e.to, SE3d(e.from_S_to.rotation(), e.from_S_to.translation()),
                           e.information.topLeftCorner<6, 6>()});
  }
  *summary = OptimizePoseGraph(solver, &graph);
  for (const auto& [id, T] : graph.poses) out[id] = Sim3d(T);
  return out;
}

// Step 4: poses, then every landmark with its reference keyframe.
int WriteBack(const EssentialGraph& g, const std::map<KeyframeId, Sim3d>& solved, Map* map) {
  for (const auto& [id, S] : solved) {
    if (map->HasKeyframe(id)) map->SetKeyframePose(id, SE3d(S.rotation(), S.translation()));
  }
  int moved = 0;
  for (const auto& [lid, ref] : g.reference) {
    if (!map->HasLandmark(lid) || !solved.count(ref)) continue;
    const Landmark& l = map->landmark(lid);
    const Sim3d& S = solved.at(ref);
    if (l.parameterization == LandmarkParameterization::kInverseDepth &&
        l.host_keyframe_id == ref) {
      // Moved with its host by SetKeyframePose; the scale stretches its depth.
      if (S.scale() != 1.0) map->SetLandmarkInverseDepth(lid, l.inverse_depth / S.scale());
    } else {
      map->SetLandmarkPoint(lid, S * (g.before.at(ref).Inverse() * g.points.at(lid)));
    }
    ++moved;
  }
  return moved;
}

}  // namespace

void LoopCorrectionOptions::Check() const {
  core::Checker check("LoopCorrectionOptions");
  if (min_covisibility_weight < 1) check.Fail("min_covisibility_weight must be >= 1");
  if (min_loop_link_weight < 1) check.Fail("min_loop_link_weight must be >= 1");
  solver.Check();
}

LoopCorrectionSummary CorrectLoop(const LoopConstraint& loop,
                                  const std::vector<LoopConstraint>& previous_loops,
                                  const std::vector<std::pair<LandmarkId, LandmarkId>>& fuse,
                                  const LoopCorrectionOptions& options, Map* map) {
  const core::SteadyClock::time_point start = core::SteadyClock::now();
  options.Check();
  LoopCorrectionSummary summary;
  EssentialGraph g;
  {
    auto lock = map->WriteLock();
    CheckLoop(loop, *map, "loop");
    for (const LoopConstraint& l : previous_loops) CheckLoop(l, *map, "previous loop");
    std::map<KeyframeId, std::map<KeyframeId, int>> weights_before;
    for (KeyframeId id : map->KeyframeIds()) {
      for (const auto& [other, w] : map->Covisible(id)) weights_before[id][other] = w;
    }
    const std::set<KeyframeId> neighbourhood = Propagate(loop, *map, &g);
    summary.propagated_keyframes = static_cast<int>(neighbourhood.size());
    summary.fused_landmarks = Fuse(fuse, map);
    AddEdges(loop, previous_loops, neighbourhood, weights_before, options, *map, &g, &summary);
    RecordLandmarks(*map, &g);
  }
  summary.keyframes = static_cast<int>(g.before.size());
  const std::map<KeyframeId, Sim3d> solved = Solve(loop, options, g, &summary.pose_graph);
  if (!summary.pose_graph.usable) {
    // A failed solve (non-finite cost): the keyframes and points stay where they were.
    summary.seconds = core::SecondsSince(start);
    return summary;
  }
  {
    auto lock = map->WriteLock();
    summary.landmarks_moved = WriteBack(g, solved, map);
  }
  for (const auto& [id, S] : solved) summary.corrections[id] = S * Sim3d(g.before.at(id)).Inverse();
  summary.seconds = core::SecondsSince(start);
  return summary;
}

}  // namespace cairn::backend
