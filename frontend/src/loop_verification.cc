// LoopCloser::Verify: matching, Sim(3)/SE(3) RANSAC, refinement, projection matching
// (loop_closer.h, step 2).
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>

#include "cairn/core/stopwatch.h"
#include "cairn/frontend/loop_closer.h"

namespace cairn::frontend {
namespace {

using factors::SE3d;
using factors::Sim3d;

// What verification needs of one keyframe, copied under the Map's read lock.
struct KeyframeView {
  std::shared_ptr<const FeatureSet> features;
  SE3d cam_from_world;
  std::vector<backend::LandmarkId> landmarks;  // per feature, -1 where none
};

// A landmark of the candidate's neighbourhood, with the keypoint and descriptor that saw it.
struct ProjectedLandmark {
  backend::LandmarkId id = -1;
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
  Keypoint keypoint;
  cv::Mat descriptor;  // one row
};

struct Snapshot {
  KeyframeView query;
  KeyframeView candidate;
  SE3d world_from_query, world_from_match;                // body frames
  double path_length = 0.0;                               // keyframe path from match to query
  std::map<backend::LandmarkId, Eigen::Vector3d> points;  // landmarks of both keyframes
  std::vector<ProjectedLandmark> neighbourhood;           // for projection matching
};

KeyframeView ViewOf(const backend::Map& map, backend::KeyframeId id,
                    std::shared_ptr<const FeatureSet> features, const SE3d& body_from_cam) {
  KeyframeView v;
  v.cam_from_world = (map.keyframe(id).WorldFromBody() * body_from_cam).Inverse();
  v.landmarks = FeatureLandmarks(map, id, features->size());
  v.features = std::move(features);
  return v;
}

// The landmarks observed (camera 0, with a stored feature) by `keyframes`, each once.
std::vector<ProjectedLandmark> NeighbourhoodLandmarks(
    const backend::Map& map, const KeyframeFeatureStore& store,
    const std::vector<backend::KeyframeId>& keyframes) {
  std::vector<ProjectedLandmark> out;
  std::set<backend::LandmarkId> seen;
  for (backend::KeyframeId k : keyframes) {
    const std::shared_ptr<const FeatureSet> f = store.Find(k);
    if (!f) continue;
    for (const backend::Observation& o : map.keyframe(k).observations) {
      if (o.camera_index != 0 || o.feature_index < 0 || o.feature_index >= f->size()) continue;
      if (!seen.insert(o.landmark_id).second) continue;
      ProjectedLandmark p;
      p.id = o.landmark_id;
      p.point_in_world = map.landmark(o.landmark_id).point_in_world;
      p.keypoint = f->keypoints[o.feature_index];
      p.descriptor = f->descriptors.row(o.feature_index);
      out.push_back(std::move(p));
    }
  }
  return out;
}

std::vector<KeyframeMatch> ToKeyframeMatches(const Snapshot& s, const std::vector<FeatureMatch>& m,
                                             double pixel_sigma) {
  std::vector<KeyframeMatch> out;
  out.reserve(m.size());
  for (const FeatureMatch& fm : m) {
    const Keypoint& k1 = s.candidate.features->keypoints[fm.index_a];
    const Keypoint& k2 = s.query.features->keypoints[fm.index_b];
    KeyframeMatch km;
    km.point_in_cam1 = s.candidate.cam_from_world * s.points.at(s.candidate.landmarks[fm.index_a]);
    km.point_in_cam2 = s.query.cam_from_world * s.points.at(s.query.landmarks[fm.index_b]);
    km.uv1 = Eigen::Vector2d(k1.x, k1.y);
    km.uv2 = Eigen::Vector2d(k2.x, k2.y);
    km.sigma1 = pixel_sigma * k1.scale;
    km.sigma2 = pixel_sigma * k2.scale;
    out.push_back(km);
  }
  return out;
}

// The length of the keyframe path between keyframes a and b (map units).
double PathLength(const backend::Map& map, backend::KeyframeId a, backend::KeyframeId b) {
  double length = 0.0;
  std::optional<Eigen::Vector3d> previous;
  for (backend::KeyframeId id : map.KeyframeIds()) {
    if (id < std::min(a, b) || id > std::max(a, b)) continue;
    const Eigen::Vector3d t = map.keyframe(id).WorldFromBody().translation();
    if (previous) length += (t - *previous).norm();
    previous = t;
  }
  return length;
}

// Drift plausibility (loop_closer.h): the jump the loop implies for the query keyframe, against
// what odometry may have drifted over the path; fills the event's figures.
bool PlausibleDrift(const LoopClosingOptions& o, const Snapshot& s, LoopEvent* event) {
  const Sim3d implied = Sim3d(s.world_from_match) * event->match_S_query;
  event->path_length = s.path_length;
  event->implied_correction = (implied.translation() - s.world_from_query.translation()).norm();
  event->implied_rotation_deg =
      (s.world_from_query.rotation().Inverse() * implied.rotation()).Log().norm() * 180.0 / M_PI;
  return event->implied_correction <= o.max_drift_ratio * s.path_length + o.max_drift_offset &&
         event->implied_rotation_deg <=
             o.max_drift_degrees_per_unit * s.path_length + o.max_drift_degrees;
}

Sim3d BodyFrames(const Sim3d& cam1_from_cam2, const SE3d& body_from_cam) {
  return Sim3d(body_from_cam) * cam1_from_cam2 * Sim3d(body_from_cam.Inverse());
}

}  // namespace

namespace {

// Copies what verification needs under the Map's read lock; false when a keyframe or its
// features are gone.
bool TakeSnapshot(const backend::Map& map, const KeyframeFeatureStore& store,
                  backend::KeyframeId query, backend::KeyframeId candidate,
                  const SE3d& body_from_cam, int projection_keyframes, Snapshot* s,
                  LoopEvent* event) {
  std::shared_ptr<const FeatureSet> fq = store.Find(query), fc = store.Find(candidate);
  auto lock = map.ReadLock();
  if (!fq || !fc || !map.HasKeyframe(query) || !map.HasKeyframe(candidate)) return false;
  event->timestamp = map.keyframe(query).timestamp;
  event->match_timestamp = map.keyframe(candidate).timestamp;
  s->world_from_query = map.keyframe(query).WorldFromBody();
  s->world_from_match = map.keyframe(candidate).WorldFromBody();
  s->path_length = PathLength(map, candidate, query);
  s->query = ViewOf(map, query, std::move(fq), body_from_cam);
  s->candidate = ViewOf(map, candidate, std::move(fc), body_from_cam);
  for (const KeyframeView* v : {&s->query, &s->candidate}) {
    for (backend::LandmarkId l : v->landmarks) {
      if (l >= 0) s->points[l] = map.landmark(l).point_in_world;
    }
  }
  std::vector<backend::KeyframeId> group{candidate};
  for (backend::KeyframeId k : map.BestCovisible(candidate, projection_keyframes)) {
    group.push_back(k);
  }
  s->neighbourhood = NeighbourhoodLandmarks(map, store, group);
  return true;
}

// RANSAC then two-way refinement: cam1_from_cam2 and its inliers, or the failed stage.
struct TwoViewResult {
  bool success = false;
  const char* stage = "";
  std::string reason;
  Sim3d cam1_from_cam2;
  std::vector<int> inliers;
};

TwoViewResult EstimateTwoView(const std::vector<KeyframeMatch>& km, const factors::Camera& camera,
                              bool fix_scale, const LoopClosingOptions& o, LoopEvent* event) {
  TwoViewResult out;
  const SimilarityEstimate ransac = EstimateSimilarity(km, camera, camera, o.ransac);
  event->ransac_inliers = static_cast<int>(ransac.inliers.size());
  if (!ransac.success) {
    out.stage = "ransac";
    out.reason = ransac.reason;
    return out;
  }
  out.stage = "refinement";
  if (fix_scale) {
    const PoseEstimate r = RefineRigid(
        km, camera, camera, SE3d(ransac.transform.rotation(), ransac.transform.translation()),
        o.refinement);
    out.success = r.success;
    out.reason = r.reason;
    out.cam1_from_cam2 = Sim3d(r.transform);
    out.inliers = r.inliers;
  } else {
    const SimilarityEstimate r =
        RefineSimilarity(km, camera, camera, ransac.transform, o.refinement);
    out.success = r.success;
    out.reason = r.reason;
    out.cam1_from_cam2 = r.transform;
    out.inliers = r.inliers;
  }
  return out;
}

// The candidate's neighbourhood projected into the query keyframe with cam1_from_cam2: a feature
// set of the projected landmarks (their observing descriptors) and the guided-search options.
struct Projection {
  FeatureSet features;
  MatchOptions guided;
  std::vector<const ProjectedLandmark*> sources;  // per projected feature
};

Projection Project(const Snapshot& s, const Sim3d& cam1_from_cam2, const factors::Camera& camera,
                   float radius) {
  const Sim3d cam2_from_cam1 = cam1_from_cam2.Inverse();
  Projection p;
  const FeatureSet& q = *s.query.features;
  p.features.metric = q.metric;
  p.features.descriptor_type = q.descriptor_type;
  p.features.has_orientation = q.has_orientation;
  p.features.image_size = q.image_size;
  p.features.level_scales = q.level_scales;
  std::vector<cv::Mat> rows;
  for (const ProjectedLandmark& l : s.neighbourhood) {
    Eigen::Vector2d uv;
    const Eigen::Vector3d p2 = cam2_from_cam1 * (s.candidate.cam_from_world * l.point_in_world);
    if (p2.z() <= 0.0 || !camera.Project(p2, &uv) || uv.x() < 0 || uv.y() < 0 ||
        uv.x() > camera.width() - 1 || uv.y() > camera.height() - 1) {
      continue;
    }
    Keypoint kp = l.keypoint;
    kp.x = static_cast<float>(uv.x());
    kp.y = static_cast<float>(uv.y());
    p.features.keypoints.push_back(kp);
    rows.push_back(l.descriptor);
    p.guided.predicted_in_b.emplace_back(kp.x, kp.y);
    p.guided.search_radii.push_back(radius * kp.scale);
    p.sources.push_back(&l);
  }
  if (!rows.empty()) cv::vconcat(rows, p.features.descriptors);
  return p;
}

}  // namespace

std::optional<LoopClosure> LoopCloser::Verify(backend::KeyframeId query,
                                              backend::KeyframeId candidate, LoopEvent* event) {
  const core::SteadyClock::time_point start = core::SteadyClock::now();
  event->query = query;
  event->match = candidate;
  auto reject = [&](const char* stage, const std::string& reason) -> std::optional<LoopClosure> {
    event->stage = stage;
    event->reason = reason;
    event->seconds = core::SecondsSince(start);
    return std::nullopt;
  };
  const SE3d& body_from_cam = rig_.body_from_cam(0);
  const factors::Camera& camera = rig_.camera(0);
  Snapshot s;
  if (!TakeSnapshot(*map_, *store_, query, candidate, body_from_cam, options_.projection_keyframes,
                    &s, event)) {
    return reject("matching", "keyframe or its features no longer stored");
  }

  // 1. Feature matches whose features both have (different) landmarks.
  std::vector<FeatureMatch> matches;
  for (const FeatureMatch& m : matcher_->Match(*s.candidate.features, *s.query.features)) {
    const backend::LandmarkId a = s.candidate.landmarks[m.index_a];
    const backend::LandmarkId b = s.query.landmarks[m.index_b];
    if (a >= 0 && b >= 0 && a != b) matches.push_back(m);
  }
  event->matches = static_cast<int>(matches.size());
  if (event->matches < options_.min_matches) {
    return reject("matching", std::to_string(event->matches) + " matches with landmarks < " +
                                  std::to_string(options_.min_matches));
  }

  // 2. RANSAC, refinement by two-way reprojection errors, drift plausibility.
  const TwoViewResult two_view = EstimateTwoView(
      ToKeyframeMatches(s, matches, options_.pixel_sigma), camera, fix_scale_, options_, event);
  if (!two_view.success) return reject(two_view.stage, two_view.reason);
  event->match_S_query = BodyFrames(two_view.cam1_from_cam2, body_from_cam);
  if (!PlausibleDrift(options_, s, event)) {
    return reject("drift",
                  "the loop implies a jump of " + std::to_string(event->implied_correction) +
                      " and " + std::to_string(event->implied_rotation_deg) +
                      " deg, more than drift over a path of " + std::to_string(event->path_length));
  }

  // 3. Projection matching of the candidate's neighbourhood into the query keyframe.
  const Projection projection =
      Project(s, two_view.cam1_from_cam2, camera, options_.projection_radius);
  if (projection.sources.empty()) {
    return reject("projection", "no landmark projects into the keyframe");
  }
  std::vector<std::pair<backend::LandmarkId, backend::LandmarkId>> fuse;
  std::set<backend::LandmarkId> removed;
  const std::vector<FeatureMatch> projected =
      matcher_->Match(projection.features, *s.query.features, projection.guided);
  for (const FeatureMatch& m : projected) {
    const backend::LandmarkId keep = projection.sources[m.index_a]->id;
    const backend::LandmarkId old = s.query.landmarks[m.index_b];
    if (old >= 0 && old != keep && removed.insert(old).second) fuse.emplace_back(keep, old);
  }
  event->loop_matches = static_cast<int>(projected.size());
  if (event->loop_matches < options_.min_loop_matches) {
    return reject("projection", std::to_string(event->loop_matches) + " projection matches < " +
                                    std::to_string(options_.min_loop_matches));
  }
  // The RANSAC inliers fuse too (candidate side kept) where projection did not pair them.
  for (int i : two_view.inliers) {
    const backend::LandmarkId keep = s.candidate.landmarks[matches[i].index_a];
    const backend::LandmarkId old = s.query.landmarks[matches[i].index_b];
    if (removed.insert(old).second) fuse.emplace_back(keep, old);
  }
  event->accepted = true;
  event->stage = "accepted";
  event->seconds = core::SecondsSince(start);
  LoopClosure closure;
  closure.constraint.query = query;
  closure.constraint.match = candidate;
  closure.constraint.match_S_query = event->match_S_query;
  closure.fuse = std::move(fuse);
  closure.event = *event;
  return closure;
}

}  // namespace cairn::frontend
