// Tracker: association of a frame with the local map and its pose-only optimisation (steps 3-5
// of tracker.h).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <utility>

#include <opencv2/core.hpp>

#include "cairn/core/stopwatch.h"
#include "cairn/frontend/tracker.h"

namespace cairn::frontend {

namespace {

using Clock = core::SteadyClock;

// Map reuse: keyframes looking at the same place are within this fraction of the frame's median
// scene depth and their optical axes within kNearbyAxisAngle.
constexpr double kNearbyDepthFraction = 0.5;
constexpr double kNearbyAxisAngle = M_PI / 6;

}  // namespace

factors::SE3d Tracker::PredictPose(const Frame& frame) const {
  std::optional<factors::SE3d> hooked;
  if (motion_prior_hook_) {
    hooked =
        motion_prior_hook_(last_frame_.timestamp, last_frame_.world_from_body, frame.timestamp);
  }
  if (hooked) return *hooked;
  if (velocity_) return last_frame_.world_from_body * *velocity_;
  return last_frame_.world_from_body;
}

bool Tracker::TrackFrame(Frame* frame, FrameTiming* timing, int* num_matches) {
  if (!last_frame_.has_pose) return false;
  const factors::SE3d prior = PredictPose(*frame);
  frame->world_from_body = prior;
  frame->has_pose = true;
  frame->reference_keyframe = local_map_.newest_keyframe();
  if (frame->features[0].empty()) return false;

  // 1. Against the last frame; 2. fallback: descriptor matching against the last keyframe.
  int inliers = TrackLastFrame(prior, frame, timing);
  if (inliers < options_.min_last_frame_matches) {
    Clock::time_point t = Clock::now();
    frame->ClearLandmarks();
    frame->world_from_body = prior;
    const int matched = MatchLastKeyframe(frame);
    timing->matching += core::MillisecondsBetween(t, Clock::now());
    if (matched < 3) return false;
    t = Clock::now();
    inliers = OptimizeFramePose(frame);
    timing->pose_optimization += core::MillisecondsBetween(t, Clock::now());
    if (inliers < 3) return false;
  }
  // 3. Local map.
  Clock::time_point t = Clock::now();
  const std::vector<backend::LandmarkId> local = LocalLandmarkIds(*frame);
  MatchByProjection(local, frame->world_from_body, options_.local_map_radius, false, frame);
  *num_matches = 0;
  for (backend::LandmarkId id : frame->landmarks) *num_matches += id >= 0 ? 1 : 0;
  timing->matching += core::MillisecondsBetween(t, Clock::now());
  t = Clock::now();
  inliers = OptimizeFramePose(frame);
  timing->pose_optimization += core::MillisecondsBetween(t, Clock::now());
  return inliers >= options_.min_inliers;
}

int Tracker::TrackLastFrame(const factors::SE3d& prior, Frame* frame, FrameTiming* timing) {
  Clock::time_point t = Clock::now();
  std::vector<backend::LandmarkId> last_ids;
  for (int i = 0; i < last_frame_.num_features(); ++i) {
    if (last_frame_.landmarks[i] >= 0 && !last_frame_.outliers[i]) {
      last_ids.push_back(last_frame_.landmarks[i]);
    }
  }
  int matched = 0;
  if (options_.frame_matching == FrameMatching::kMatcher) {
    matched = MatchTrackedLandmarks(last_frame_, frame);
  } else {
    matched = MatchByProjection(last_ids, prior, options_.last_frame_radius, true, frame);
    if (matched < options_.min_last_frame_matches) {
      frame->landmarks.assign(frame->num_features(), -1);
      matched = MatchByProjection(last_ids, prior, 2.0f * options_.last_frame_radius, true, frame);
    }
  }
  timing->matching += core::MillisecondsBetween(t, Clock::now());
  if (matched < options_.min_last_frame_matches) return 0;
  t = Clock::now();
  const int inliers = OptimizeFramePose(frame);
  timing->pose_optimization += core::MillisecondsBetween(t, Clock::now());
  return inliers;
}

int Tracker::MatchByProjection(const std::vector<backend::LandmarkId>& ids,
                               const factors::SE3d& pose, float radius, bool check_orientation,
                               Frame* frame) {
  const FeatureSet& features = frame->features[0];
  if (ids.empty() || features.empty()) return 0;
  const factors::Camera& camera = tracking_rig().camera(0);
  const factors::SE3d cam_from_world = (pose * tracking_rig().body_from_cam(0)).Inverse();
  const float log_scale =
      features.level_scales.size() > 1 ? std::log(features.level_scales[1]) : std::log(1.2f);
  const int num_levels = static_cast<int>(features.level_scales.size());
  std::set<backend::LandmarkId> present;
  for (backend::LandmarkId id : frame->landmarks) {
    if (id >= 0) present.insert(id);
  }
  // The landmarks predicted in view, as features of a set `a` with a search region each.
  std::vector<backend::LandmarkId> candidates;
  FeatureSet a = FeatureSubset(features, {});
  MatchOptions options;
  std::vector<cv::Mat> descriptor_rows;
  for (backend::LandmarkId id : ids) {
    if (present.count(id)) continue;
    LocalLandmark* l = local_map_.FindLandmark(id);
    if (l == nullptr) continue;
    const Eigen::Vector3d p = cam_from_world * l->point;
    if (p.z() <= 0.05) continue;
    Eigen::Vector2d uv;
    if (!camera.Project(p, &uv) || !camera.IsInImage(uv, 1.0)) continue;
    const double distance = p.norm();
    int octave =
        l->octave +
        static_cast<int>(std::lround(std::log(l->creation_distance / distance) / log_scale));
    octave = std::clamp(octave, 0, std::max(0, num_levels - 1));
    ++l->visible;
    Keypoint kp;
    kp.x = static_cast<float>(uv.x());
    kp.y = static_cast<float>(uv.y());
    kp.octave = octave;
    kp.scale = LevelScale(features, octave);
    kp.angle = l->angle;
    a.keypoints.push_back(kp);
    descriptor_rows.push_back(l->descriptor);
    options.predicted_in_b.emplace_back(kp.x, kp.y);
    options.search_radii.push_back(radius * kp.scale);
    options.predicted_octaves.push_back(octave);
    candidates.push_back(id);
  }
  if (candidates.empty()) return 0;
  cv::vconcat(descriptor_rows, a.descriptors);
  options.octave_window = 1;
  options.check_orientation = check_orientation && features.has_orientation;
  int added = 0;
  for (const FeatureMatch& m : matcher_->Match(a, features, options)) {
    if (frame->landmarks[m.index_b] >= 0) continue;
    frame->landmarks[m.index_b] = candidates[m.index_a];
    frame->outliers[m.index_b] = false;
    ++added;
  }
  return added;
}

int Tracker::MatchLastKeyframe(Frame* frame) {
  const LocalKeyframe* kf = local_map_.FindKeyframe(local_map_.newest_keyframe());
  if (kf == nullptr) return 0;
  return MatchTrackedLandmarks(kf->frame, frame);
}

int Tracker::MatchTrackedLandmarks(const Frame& reference, Frame* frame) {
  std::vector<int> with_landmark;
  for (int i = 0; i < reference.num_features(); ++i) {
    const backend::LandmarkId id = reference.landmarks[i];
    if (id >= 0 && !reference.outliers[i] && local_map_.FindLandmark(id)) {
      with_landmark.push_back(i);
    }
  }
  if (with_landmark.empty() || frame->features[0].empty()) return 0;
  const FeatureSet a = FeatureSubset(reference.features[0], with_landmark);
  int added = 0;
  for (const FeatureMatch& m : matcher_->Match(a, frame->features[0])) {
    if (frame->landmarks[m.index_b] >= 0) continue;
    frame->landmarks[m.index_b] = reference.landmarks[with_landmark[m.index_a]];
    frame->outliers[m.index_b] = false;
    ++added;
  }
  return added;
}

int Tracker::OptimizeFramePose(Frame* frame) {
  std::vector<PoseObservation> observations;
  std::vector<int> feature_of;
  for (int i = 0; i < frame->num_features(); ++i) {
    if (frame->landmarks[i] < 0) continue;
    const LocalLandmark* l = local_map_.FindLandmark(frame->landmarks[i]);
    if (l == nullptr) {
      frame->landmarks[i] = -1;
      continue;
    }
    observations.push_back({FeatureMeasurement(*frame, i, options_.mode, options_.pixel_sigma,
                                               options_.depth_sigma_factor),
                            l->point});
    feature_of.push_back(i);
  }
  if (static_cast<int>(observations.size()) < 3) return 0;
  std::vector<bool> inliers;
  factors::SE3d pose = frame->world_from_body;
  const PoseOptimizerSummary summary =
      OptimizePose(tracking_rig(), observations, options_.pose, &pose, &inliers);
  if (!summary.success) return 0;
  frame->world_from_body = pose;
  int n = 0;
  for (std::size_t k = 0; k < feature_of.size(); ++k) {
    const int i = feature_of[k];
    if (inliers[k]) {
      ++n;
    } else {
      frame->landmarks[i] = -1;  // drop the association (ORB-SLAM discards outliers)
    }
    frame->outliers[i] = false;
  }
  return n;
}

// ---- local map and map reuse ------------------------------------------------------------------

std::vector<backend::LandmarkId> Tracker::LocalLandmarkIds(const Frame& frame) {
  ReviveCovisibleLandmarks(frame);
  return local_map_.LandmarkIds();
}

void Tracker::ReviveCovisibleLandmarks(const Frame& frame) {
  if (map_ == nullptr || options_.map_reuse_keyframes <= 0 || local_map_.archive_empty() ||
      frame.reference_keyframe < 0) {
    return;
  }
  // Once per reference keyframe: revived landmarks stay in the local map until it moves on.
  if (frame.reference_keyframe == last_revival_keyframe_) return;
  auto lock = map_->ReadLock();
  if (!map_->HasKeyframe(frame.reference_keyframe)) return;
  last_revival_keyframe_ = frame.reference_keyframe;
  // ORB-SLAM's local map reaches the keyframes covisible with the reference one; those that left
  // the tracker's window bring their landmarks back, at the back-end's latest positions.
  std::vector<backend::KeyframeId> sources =
      map_->BestCovisible(frame.reference_keyframe, options_.map_reuse_keyframes);
  for (backend::KeyframeId k : NearbyMapKeyframes(frame)) sources.push_back(k);
  for (backend::KeyframeId k : sources) {
    if (local_map_.FindKeyframe(k) != nullptr) continue;
    for (const backend::Observation& o : map_->keyframe(k).observations) {
      if (!local_map_.IsArchived(o.landmark_id)) continue;
      const bool in_map = map_->HasLandmark(o.landmark_id);
      local_map_.Revive(o.landmark_id,
                        in_map ? &map_->landmark(o.landmark_id).point_in_world : nullptr,
                        local_map_.newest_keyframe());
    }
  }
}

std::vector<backend::KeyframeId> Tracker::NearbyMapKeyframes(const Frame& frame) const {
  // A place seen long ago shares no landmark with the window: the keyframes that look at it
  // from nearby (camera centres within half the frame's median scene depth, optical axes within
  // 30 degrees), nearest first. The caller holds the Map's read lock.
  std::vector<backend::KeyframeId> out;
  std::vector<double> depths;
  const factors::SE3d cam_from_world =
      (frame.world_from_body * tracking_rig().body_from_cam(0)).Inverse();
  for (backend::LandmarkId lid : frame.landmarks) {
    const LocalLandmark* l = lid >= 0 ? local_map_.FindLandmark(lid) : nullptr;
    if (l != nullptr) depths.push_back((cam_from_world * l->point).z());
  }
  if (depths.empty()) return out;
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  const double radius = kNearbyDepthFraction * depths[depths.size() / 2];
  const factors::SE3d world_from_cam = cam_from_world.Inverse();
  const Eigen::Vector3d axis = world_from_cam.rotation() * Eigen::Vector3d::UnitZ();
  std::vector<std::pair<double, backend::KeyframeId>> nearby;
  for (backend::KeyframeId k : map_->KeyframeIds()) {
    if (local_map_.FindKeyframe(k) != nullptr) continue;
    const factors::SE3d kf_world_from_cam =
        map_->keyframe(k).WorldFromBody() * tracking_rig().body_from_cam(0);
    const double distance = (kf_world_from_cam.translation() - world_from_cam.translation()).norm();
    const Eigen::Vector3d kf_axis = kf_world_from_cam.rotation() * Eigen::Vector3d::UnitZ();
    if (distance < radius && kf_axis.dot(axis) > std::cos(kNearbyAxisAngle)) {
      nearby.emplace_back(distance, k);
    }
  }
  std::sort(nearby.begin(), nearby.end());
  for (std::size_t i = 0; i < nearby.size() && static_cast<int>(i) < options_.map_reuse_keyframes;
       ++i) {
    out.push_back(nearby[i].second);
  }
  return out;
}

}  // namespace cairn::frontend
