// Tracker: relocalisation in the existing map when tracking is lost (step 5 of tracker.h).
#include <memory>
#include <optional>
#include <utility>

#include "cairn/core/check.h"
#include "cairn/core/stopwatch.h"
#include "cairn/frontend/tracker.h"

namespace cairn::frontend {

namespace {

using Clock = core::SteadyClock;

}  // namespace

void Tracker::EnableRelocalization(RelocalizationOptions options, const PlaceRecognizer* recognizer,
                                   const KeyframeFeatureStore* features) {
  core::Require(map_ != nullptr, "Tracker::EnableRelocalization: SetMap must come first");
  relocalizer_ =
      std::make_unique<Relocalizer>(WithTrackerMeasurements(options, options_), tracking_rig(),
                                    recognizer, features, map_, matcher_.get());
}

bool Tracker::WaitForRelocalization(double timestamp) const {
  if (!relocalizer_) return false;
  if (options_.mode == SensorMode::kMono) return true;
  const double after = relocalizer_->options().reinitialize_after_seconds;
  return after <= 0 || timestamp - lost_since_ < after;
}

bool Tracker::TryRelocalize(Frame* frame, FrameResult* result, int* num_matches) {
  if (!relocalizer_ || frame->num_features() == 0) return false;
  frame_builder_->CompleteStereo(frame, &result->timing.extraction);
  const Clock::time_point t0 = Clock::now();
  frame->ClearLandmarks();
  const std::optional<RelocalizationResult> found = relocalizer_->Relocalize(*frame);
  bool ok = false;
  if (found) {
    RebuildLocalMap(*found, frame);
    // ORB-SLAM's TrackLocalMap after relocalisation: the rebuilt local map, then the pose.
    MatchByProjection(local_map_.LandmarkIds(), frame->world_from_body, options_.local_map_radius,
                      false, frame);
    *num_matches = 0;
    for (backend::LandmarkId id : frame->landmarks) *num_matches += id >= 0 ? 1 : 0;
    ok = OptimizeFramePose(frame) >= options_.min_inliers;
  }
  result->timing.relocalization += core::MillisecondsBetween(t0, Clock::now());
  if (!ok) {
    frame->ClearLandmarks();
    return false;
  }
  result->relocalized = true;
  result->relocalized_keyframe = found->keyframe_id;
  ++num_relocalizations_;
  return true;
}

void Tracker::RebuildLocalMap(const RelocalizationResult& r, Frame* frame) {
  local_map_.ForgetAll(options_.map_reuse_keyframes > 0);
  last_revival_keyframe_ = -1;
  for (const RelocalizationLandmark& l : r.landmarks) {
    if (local_map_.IsArchived(l.id)) {
      local_map_.Revive(l.id, &l.point_in_world, r.keyframe_id);
      continue;
    }
    auto landmark = std::make_unique<LocalLandmark>();
    landmark->point = l.point_in_world;
    landmark->descriptor = l.descriptor.clone();
    landmark->octave = l.octave;
    landmark->angle = l.angle;
    landmark->creation_distance = l.observed_distance;
    landmark->created_by = l.observed_by;
    landmark->created_at_keyframe_count = 0;
    landmark->keyframe_observations = 2;
    landmark->last_keyframe = r.keyframe_id;
    landmark->revived = true;  // from the Map: never culled by the tracker
    local_map_.AddLandmark(l.id, std::move(landmark));
  }
  for (const RelocalizationKeyframe& k : r.keyframes) {
    auto kf = std::make_unique<LocalKeyframe>();
    kf->id = k.id;
    kf->world_from_body = k.world_from_body;
    kf->frame.features = {*k.features};
    kf->frame.ResetAssociations();
    kf->frame.world_from_body = k.world_from_body;
    kf->frame.has_pose = true;
    kf->frame.reference_keyframe = k.id;
    for (std::size_t i = 0; i < k.landmarks.size(); ++i) {
      if (k.landmarks[i] >= 0 && local_map_.FindLandmark(k.landmarks[i]) != nullptr) {
        kf->frame.landmarks[i] = k.landmarks[i];
        ++kf->tracked;
      }
    }
    local_map_.AddKeyframe(std::move(kf), options_.local_keyframes);
  }
  frame->world_from_body = r.world_from_body;
  frame->has_pose = true;
  frame->reference_keyframe = r.keyframe_id;
  frame->ClearLandmarks();
  for (const auto& [feature, id] : r.associations) {
    if (local_map_.FindLandmark(id) != nullptr) frame->landmarks[feature] = id;
  }
}

}  // namespace cairn::frontend
