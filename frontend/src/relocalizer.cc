#include "cairn/frontend/relocalizer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <stdexcept>

#include "cairn/core/check.h"
#include "cairn/core/stopwatch.h"
#include "cairn/frontend/geometric_solvers.h"

namespace cairn::frontend {

namespace {

using Clock = core::SteadyClock;

// Landmarks closer than this to the camera (m, along its axis) are not projected.
constexpr double kMinProjectionDepth = 0.05;

}  // namespace

void RelocalizationOptions::Check() const {
  const core::Checker check("relocalization");
  check(query_results >= 1, "query_results must be >= 1");
  check(min_shared_words_fraction >= 0 && min_shared_words_fraction <= 1,
        "min_shared_words_fraction must be in [0, 1]");
  check(group_keyframes >= 0, "group_keyframes must be >= 0");
  check(min_group_score_fraction >= 0 && min_group_score_fraction <= 1,
        "min_group_score_fraction must be in [0, 1]");
  check(max_candidates >= 1, "max_candidates must be >= 1");
  check(min_matches >= 4, "min_matches must be >= 4");
  check(std::isfinite(ransac_pixel_error) && ransac_pixel_error > 0,
        "ransac_pixel_error must be > 0");
  check(ransac_iterations >= 1, "ransac_iterations must be >= 1");
  check(min_ransac_inliers >= 4, "min_ransac_inliers must be >= 4");
  check(guided_keyframes >= 0, "guided_keyframes must be >= 0");
  check(std::isfinite(search_radius) && search_radius > 0, "search_radius must be > 0");
  check(min_inliers >= min_ransac_inliers, "min_inliers must be >= min_ransac_inliers");
  check(std::isfinite(reinitialize_after_seconds) && reinitialize_after_seconds >= 0,
        "reinitialize_after_seconds must be >= 0");
  check(pixel_sigma > 0, "pixel_sigma must be > 0");
  check(depth_sigma_factor > 0, "depth_sigma_factor must be > 0");
  pose.Check();
}

std::string RelocalizationSummary::BriefReport() const {
  char buffer[200];
  if (success) {
    std::snprintf(buffer, sizeof(buffer),
                  "relocalised at keyframe %lld: %d inliers (%d candidates, %d tried), %.1f ms",
                  static_cast<long long>(keyframe_id), num_inliers, num_candidates,
                  candidates_tried, milliseconds);
  } else {
    std::snprintf(buffer, sizeof(buffer),
                  "failed: %d candidates, %d tried, last %d matches, %d RANSAC inliers, %d "
                  "inliers, %.1f ms",
                  num_candidates, candidates_tried, num_matches, num_ransac_inliers, num_inliers,
                  milliseconds);
  }
  return buffer;
}

// The associations of one candidate's verification, and its neighbourhood once loaded.
struct Relocalizer::Verification {
  std::vector<int> features;             // frame feature index per association
  std::vector<backend::LandmarkId> ids;  // landmark per association
  std::vector<Eigen::Vector3d> points;   // point_in_world per association
  factors::SE3d world_from_body;         // current estimate
  std::vector<RelocalizationKeyframe> keyframes;
  std::vector<RelocalizationLandmark> landmarks;

  void Add(int feature, backend::LandmarkId id, const Eigen::Vector3d& point) {
    features.push_back(feature);
    ids.push_back(id);
    points.push_back(point);
  }
  // Keeps the associations k with keep[k].
  void Keep(const std::vector<bool>& keep) {
    std::size_t n = 0;
    for (std::size_t k = 0; k < features.size(); ++k) {
      if (!keep[k]) continue;
      features[n] = features[k];
      ids[n] = ids[k];
      points[n] = points[k];
      ++n;
    }
    features.resize(n);
    ids.resize(n);
    points.resize(n);
  }
};

Relocalizer::Relocalizer(RelocalizationOptions options, const factors::CameraRig& rig,
                         const PlaceRecognizer* recognizer, const KeyframeFeatureStore* features,
                         const backend::Map* map, Matcher* matcher)
    : options_(options),
      rig_(rig),
      recognizer_(recognizer),
      features_(features),
      map_(map),
      matcher_(matcher) {
  options_.Check();
  core::Require(
      recognizer_ != nullptr && features_ != nullptr && map_ != nullptr && matcher_ != nullptr,
      "Relocalizer: the recognizer, feature store, map and matcher must not be null");
  core::Require(rig_.num_cameras() >= 1, "Relocalizer: the tracking rig has no camera");
}

std::optional<RelocalizationResult> Relocalizer::Relocalize(const Frame& frame,
                                                            RelocalizationSummary* summary) const {
  const Clock::time_point t0 = Clock::now();
  RelocalizationSummary local;
  RelocalizationSummary& s = summary != nullptr ? *summary : local;
  s = RelocalizationSummary();
  std::optional<RelocalizationResult> result;
  const int n = frame.num_features();
  if (n > 0) {
    core::Require(static_cast<int>(frame.landmarks.size()) == n &&
                      static_cast<int>(frame.right_u.size()) == n &&
                      static_cast<int>(frame.depth.size()) == n,
                  "Relocalizer: frame ", frame.id, " has ", n,
                  " features but associations of another size (Frame::ResetAssociations)");
    const PlaceDescription description = recognizer_->Describe(frame.features[0]);
    for (backend::KeyframeId candidate : Candidates(description, &s)) {
      Verification v;
      ++s.candidates_tried;
      if (!Verify(frame, candidate, &v, &s)) continue;
      result.emplace();
      result->world_from_body = v.world_from_body;
      result->keyframe_id = candidate;
      for (std::size_t k = 0; k < v.features.size(); ++k) {
        result->associations.emplace_back(v.features[k], v.ids[k]);
      }
      std::sort(result->associations.begin(), result->associations.end());
      result->keyframes = std::move(v.keyframes);
      result->landmarks = std::move(v.landmarks);
      s.success = true;
      s.keyframe_id = candidate;
      break;
    }
  }
  s.milliseconds = core::MillisecondsBetween(t0, Clock::now());
  return result;
}

// ---- step 2: candidates ------------------------------------------------------------------------

std::vector<backend::KeyframeId> Relocalizer::Candidates(const PlaceDescription& description,
                                                         RelocalizationSummary* summary) const {
  if (description.empty()) return {};
  PlaceQueryOptions query;
  query.max_results = options_.query_results;
  query.min_shared_words_fraction = options_.min_shared_words_fraction;
  const std::vector<PlaceCandidate> answers = recognizer_->Query(description, query);
  std::map<backend::KeyframeId, double> score;
  for (const PlaceCandidate& c : answers) score[c.keyframe_id] = c.score;

  // ORB-SLAM's covisibility groups: own score + the scores of covisible answers.
  struct Group {
    double score = 0.0;
    backend::KeyframeId best = -1;
    std::vector<backend::KeyframeId> members;  // answers, the candidate first
  };
  std::vector<Group> groups;
  {
    auto lock = map_->ReadLock();
    for (const PlaceCandidate& c : answers) {
      if (!map_->HasKeyframe(c.keyframe_id)) continue;  // culled since it was added
      Group g{c.score, c.keyframe_id, {c.keyframe_id}};
      double best_score = c.score;
      for (backend::KeyframeId k : map_->BestCovisible(c.keyframe_id, options_.group_keyframes)) {
        const auto it = score.find(k);
        if (it == score.end()) continue;
        g.score += it->second;
        g.members.push_back(k);
        if (it->second > best_score) {
          best_score = it->second;
          g.best = k;
        }
      }
      groups.push_back(std::move(g));
    }
  }
  double best_group = 0.0;
  for (const Group& g : groups) best_group = std::max(best_group, g.score);
  std::stable_sort(groups.begin(), groups.end(),
                   [](const Group& a, const Group& b) { return a.score > b.score; });
  while (!groups.empty() && groups.back().score < options_.min_group_score_fraction * best_group) {
    groups.pop_back();
  }
  // The groups' best keyframes, then (a small map, where the groups overlap) their other
  // members by score.
  std::vector<backend::KeyframeId> out;
  std::set<backend::KeyframeId> seen;
  const auto take = [&](backend::KeyframeId k) {
    if (static_cast<int>(out.size()) < options_.max_candidates && seen.insert(k).second) {
      out.push_back(k);
    }
  };
  for (const Group& g : groups) take(g.best);
  std::vector<std::pair<double, backend::KeyframeId>> members;
  for (const Group& g : groups) {
    for (backend::KeyframeId k : g.members) members.emplace_back(-score[k], k);
  }
  std::sort(members.begin(), members.end());
  for (const auto& [negative_score, k] : members) take(k);
  summary->num_candidates = static_cast<int>(out.size());
  return out;
}

// ---- step 3: verification ----------------------------------------------------------------------

bool Relocalizer::Verify(const Frame& frame, backend::KeyframeId candidate, Verification* v,
                         RelocalizationSummary* summary) const {
  summary->num_matches = summary->num_ransac_inliers = summary->num_inliers = 0;
  if (!MatchCandidate(frame, candidate, v)) return false;
  summary->num_matches = static_cast<int>(v->features.size());
  if (!EstimateInitialPose(frame, v)) return false;
  summary->num_ransac_inliers = static_cast<int>(v->features.size());
  if (OptimizeAssociations(frame, v) < options_.min_ransac_inliers) return false;
  LoadNeighbourhood(candidate, v);
  SearchByProjection(frame, v);
  summary->num_inliers = OptimizeAssociations(frame, v);
  return summary->num_inliers >= options_.min_inliers;
}

bool Relocalizer::MatchCandidate(const Frame& frame, backend::KeyframeId candidate,
                                 Verification* v) const {
  const std::shared_ptr<const FeatureSet> stored = features_->Find(candidate);
  if (!stored || stored->empty()) return false;
  std::vector<int> with_landmark;
  std::vector<backend::LandmarkId> ids;
  std::vector<Eigen::Vector3d> points;
  {
    auto lock = map_->ReadLock();
    if (!map_->HasKeyframe(candidate)) return false;
    const std::vector<backend::LandmarkId> landmarks =
        FeatureLandmarks(*map_, candidate, stored->size());
    for (int i = 0; i < stored->size(); ++i) {
      if (landmarks[i] < 0 || !map_->HasLandmark(landmarks[i])) continue;
      with_landmark.push_back(i);
      ids.push_back(landmarks[i]);
      points.push_back(map_->landmark(landmarks[i]).point_in_world);
    }
  }
  if (static_cast<int>(with_landmark.size()) < options_.min_matches) return false;
  const FeatureSet a = FeatureSubset(*stored, with_landmark);
  for (const FeatureMatch& m : matcher_->Match(a, frame.features[0])) {
    v->Add(m.index_b, ids[m.index_a], points[m.index_a]);
  }
  return static_cast<int>(v->features.size()) >= options_.min_matches;
}

bool Relocalizer::EstimateInitialPose(const Frame& frame, Verification* v) const {
  const factors::Camera& camera = rig_.camera(0);
  std::vector<Eigen::Vector3d> bearings;
  std::vector<bool> keep(v->features.size(), false);
  for (std::size_t k = 0; k < v->features.size(); ++k) {
    const Keypoint& kp = frame.features[0].keypoints[v->features[k]];
    Eigen::Vector3d bearing;
    keep[k] = camera.Unproject(Eigen::Vector2d(kp.x, kp.y), &bearing);
    if (keep[k]) bearings.push_back(bearing);
  }
  v->Keep(keep);
  if (static_cast<int>(v->features.size()) < options_.min_ransac_inliers) return false;
  AbsolutePoseOptions o;
  o.max_angle_error = AngleFromPixels(options_.ransac_pixel_error, camera.params()[0]);
  o.ransac.max_iterations = options_.ransac_iterations;
  o.ransac.min_inliers = options_.min_ransac_inliers;
  o.ransac.seed = options_.ransac_seed + static_cast<std::uint32_t>(frame.id);
  const PoseEstimate e = EstimateAbsolutePose(bearings, v->points, o);
  if (!e.success) return false;
  std::vector<bool> inlier(v->features.size(), false);
  for (int k : e.inliers) inlier[k] = true;
  v->Keep(inlier);
  v->world_from_body = e.transform * rig_.body_from_cam(0).Inverse();
  return true;
}

int Relocalizer::OptimizeAssociations(const Frame& frame, Verification* v) const {
  if (v->features.size() < 3) return 0;
  std::vector<PoseObservation> observations;
  observations.reserve(v->features.size());
  for (std::size_t k = 0; k < v->features.size(); ++k) {
    observations.push_back({FeatureMeasurement(frame, v->features[k], options_.mode,
                                               options_.pixel_sigma, options_.depth_sigma_factor),
                            v->points[k]});
  }
  factors::SE3d pose = v->world_from_body;
  std::vector<bool> inliers;
  const PoseOptimizerSummary s = OptimizePose(rig_, observations, options_.pose, &pose, &inliers);
  if (!s.success) return 0;
  v->world_from_body = pose;
  v->Keep(inliers);
  return static_cast<int>(v->features.size());
}

// ---- guided search -----------------------------------------------------------------------------

void Relocalizer::LoadNeighbourhood(backend::KeyframeId candidate, Verification* v) const {
  auto lock = map_->ReadLock();
  if (!map_->HasKeyframe(candidate)) return;
  std::vector<backend::KeyframeId> ids = map_->BestCovisible(candidate, options_.guided_keyframes);
  std::sort(ids.begin(), ids.end());
  ids.push_back(candidate);
  std::set<backend::LandmarkId> seen;
  // The candidate's observations first: its features describe the place the frame sees.
  for (auto it = ids.rbegin(); it != ids.rend(); ++it) {
    std::shared_ptr<const FeatureSet> stored = features_->Find(*it);
    if (!stored) continue;
    RelocalizationKeyframe kf;
    kf.id = *it;
    kf.world_from_body = map_->keyframe(*it).WorldFromBody();
    kf.landmarks = FeatureLandmarks(*map_, *it, stored->size());
    const Eigen::Vector3d center = (kf.world_from_body * rig_.body_from_cam(0)).translation();
    for (int i = 0; i < stored->size(); ++i) {
      const backend::LandmarkId id = kf.landmarks[i];
      if (id < 0 || !map_->HasLandmark(id)) {
        kf.landmarks[i] = -1;
        continue;
      }
      if (!seen.insert(id).second) continue;
      RelocalizationLandmark l;
      l.id = id;
      l.point_in_world = map_->landmark(id).point_in_world;
      l.descriptor = stored->descriptors.row(i);
      l.octave = stored->keypoints[i].octave;
      l.angle = stored->keypoints[i].angle;
      l.observed_distance = std::max(1e-6, (l.point_in_world - center).norm());
      l.observed_by = *it;
      v->landmarks.push_back(std::move(l));
    }
    kf.features = std::move(stored);
    v->keyframes.push_back(std::move(kf));
  }
  std::reverse(v->keyframes.begin(), v->keyframes.end());  // increasing id, candidate last
}

int Relocalizer::SearchByProjection(const Frame& frame, Verification* v) const {
  const FeatureSet& features = frame.features[0];
  const factors::Camera& camera = rig_.camera(0);
  const factors::SE3d cam_from_world = (v->world_from_body * rig_.body_from_cam(0)).Inverse();
  const float log_scale =
      features.level_scales.size() > 1 ? std::log(features.level_scales[1]) : std::log(1.2f);
  const int max_level = std::max(0, static_cast<int>(features.level_scales.size()) - 1);
  const std::set<backend::LandmarkId> matched(v->ids.begin(), v->ids.end());
  std::vector<bool> taken(features.size(), false);
  for (int i : v->features) taken[i] = true;

  FeatureSet a = FeatureSubset(features, {});
  MatchOptions options;
  std::vector<cv::Mat> rows;
  std::vector<const RelocalizationLandmark*> projected;
  for (const RelocalizationLandmark& l : v->landmarks) {
    if (matched.count(l.id)) continue;
    const Eigen::Vector3d p = cam_from_world * l.point_in_world;
    Eigen::Vector2d uv;
    if (p.z() <= kMinProjectionDepth || !camera.Project(p, &uv) || !camera.IsInImage(uv, 1.0)) {
      continue;
    }
    const int octave = std::clamp(
        l.octave +
            static_cast<int>(std::lround(std::log(l.observed_distance / p.norm()) / log_scale)),
        0, max_level);
    Keypoint kp;
    kp.x = static_cast<float>(uv.x());
    kp.y = static_cast<float>(uv.y());
    kp.octave = octave;
    kp.scale = LevelScale(features, octave);
    kp.angle = l.angle;
    a.keypoints.push_back(kp);
    rows.push_back(l.descriptor);
    options.predicted_in_b.emplace_back(kp.x, kp.y);
    options.search_radii.push_back(options_.search_radius * kp.scale);
    options.predicted_octaves.push_back(octave);
    projected.push_back(&l);
  }
  if (projected.empty()) return 0;
  cv::vconcat(rows, a.descriptors);
  options.octave_window = 1;
  options.check_orientation = features.has_orientation;
  int added = 0;
  for (const FeatureMatch& m : matcher_->Match(a, features, options)) {
    if (taken[m.index_b]) continue;
    taken[m.index_b] = true;
    v->Add(m.index_b, projected[m.index_a]->id, projected[m.index_a]->point_in_world);
    ++added;
  }
  return added;
}

}  // namespace cairn::frontend
