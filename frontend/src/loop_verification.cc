// LoopCloser::Verify: matching, Sim(3)/SE(3) RANSAC, refinement, projection matching
// (loop_closer.h, step 2).
#include <cmath>
#include <limits>
#include <map>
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

Sim3d BodyFrames(const Sim3d& cam1_from_cam2, const SE3d& body_from_cam) {
  return Sim3d(body_from_cam) * cam1_from_cam2 * Sim3d(body_from_cam.Inverse());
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
  {
    std::shared_ptr<const FeatureSet> fq = store_->Find(query), fc = store_->Find(candidate);
    auto lock = map_->ReadLock();
    if (!fq || !fc || !map_->HasKeyframe(query) || !map_->HasKeyframe(candidate)) {
      return reject("matching", "keyframe or its features no longer stored");
    }
    event->timestamp = map_->keyframe(query).timestamp;
    event->match_timestamp = map_->keyframe(candidate).timestamp;
    s.query = ViewOf(*map_, query, std::move(fq), body_from_cam);
    s.candidate = ViewOf(*map_, candidate, std::move(fc), body_from_cam);
    for (const KeyframeView* v : {&s.query, &s.candidate}) {
      for (backend::LandmarkId l : v->landmarks) {
        if (l >= 0) s.points[l] = map_->landmark(l).point_in_world;
      }
    }
    std::vector<backend::KeyframeId> group{candidate};
    for (backend::KeyframeId k : map_->BestCovisible(candidate, options_.projection_keyframes)) {
      group.push_back(k);
    }
    s.neighbourhood = NeighbourhoodLandmarks(*map_, *store_, group);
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

  // 2. RANSAC and refinement by two-way reprojection errors.
  const std::vector<KeyframeMatch> km = ToKeyframeMatches(s, matches, options_.pixel_sigma);
  const SimilarityEstimate ransac = EstimateSimilarity(km, camera, camera, options_.ransac);
  event->ransac_inliers = static_cast<int>(ransac.inliers.size());
  if (!ransac.success) return reject("ransac", ransac.reason);
  Sim3d cam1_from_cam2;
  std::vector<int> inliers;
  if (fix_scale_) {
    const PoseEstimate r = RefineRigid(
        km, camera, camera, SE3d(ransac.transform.rotation(), ransac.transform.translation()),
        options_.refinement);
    if (!r.success) return reject("refinement", r.reason);
    cam1_from_cam2 = Sim3d(r.transform);
    inliers = r.inliers;
  } else {
    const SimilarityEstimate r =
        RefineSimilarity(km, camera, camera, ransac.transform, options_.refinement);
    if (!r.success) return reject("refinement", r.reason);
    cam1_from_cam2 = r.transform;
    inliers = r.inliers;
  }
  event->match_S_query = BodyFrames(cam1_from_cam2, body_from_cam);

  // 3. Projection matching of the candidate's neighbourhood into the query keyframe.
  const Sim3d cam2_from_cam1 = cam1_from_cam2.Inverse();
  FeatureSet projected;
  projected.metric = s.query.features->metric;
  projected.descriptor_type = s.query.features->descriptor_type;
  projected.has_orientation = s.query.features->has_orientation;
  projected.image_size = s.query.features->image_size;
  projected.level_scales = s.query.features->level_scales;
  MatchOptions guided;
  std::vector<const ProjectedLandmark*> sources;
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
    projected.keypoints.push_back(kp);
    rows.push_back(l.descriptor);
    guided.predicted_in_b.emplace_back(kp.x, kp.y);
    guided.search_radii.push_back(options_.projection_radius * kp.scale);
    sources.push_back(&l);
  }
  if (projected.keypoints.empty())
    return reject("projection", "no landmark projects into the keyframe");
  cv::vconcat(rows, projected.descriptors);
  std::vector<std::pair<backend::LandmarkId, backend::LandmarkId>> fuse;
  std::set<backend::LandmarkId> removed;
  int loop_matches = 0;
  for (const FeatureMatch& m : matcher_->Match(projected, *s.query.features, guided)) {
    ++loop_matches;
    const backend::LandmarkId keep = sources[m.index_a]->id;
    const backend::LandmarkId old = s.query.landmarks[m.index_b];
    if (old >= 0 && old != keep && removed.insert(old).second) fuse.emplace_back(keep, old);
  }
  event->loop_matches = loop_matches;
  if (loop_matches < options_.min_loop_matches) {
    return reject("projection", std::to_string(loop_matches) + " projection matches < " +
                                    std::to_string(options_.min_loop_matches));
  }
  // The RANSAC inliers fuse too (candidate side kept) where projection did not pair them.
  for (int i : inliers) {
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
