#include "cairn/frontend/tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include "cairn/core/check.h"
#include "cairn/core/enum_names.h"
#include "cairn/core/stopwatch.h"
#include "cairn/frontend/keyframe_decision.h"

namespace cairn::frontend {

namespace {

using Clock = core::SteadyClock;

// Close points for the keyframe decision: fewer tracked than this ...
constexpr int kMinCloseTracked = 100;
// ... while more untracked ones than this exist.
constexpr int kMaxCloseUntracked = 70;

}  // namespace

constexpr core::EnumNames<FrameMatching, 2> kFrameMatchingNames(
    "frame_matching",
    {{{FrameMatching::kProjection, "projection"}, {FrameMatching::kMatcher, "matcher"}}});

const char* ToString(FrameMatching matching) { return kFrameMatchingNames.ToString(matching); }
FrameMatching FrameMatchingFromString(const std::string& name) {
  return kFrameMatchingNames.FromString(name);
}

void TrackerOptions::Check() const {
  const core::Checker check("tracker");
  if (features.empty()) check.Fail("features must name a plugin");
  if (!(pixel_sigma > 0)) check.Fail("pixel_sigma must be > 0");
  if (!(last_frame_radius > 0)) check.Fail("last_frame_radius must be > 0");
  if (!(local_map_radius > 0)) check.Fail("local_map_radius must be > 0");
  if (min_last_frame_matches < 3) check.Fail("min_last_frame_matches must be >= 3");
  if (min_inliers < 3) check.Fail("min_inliers must be >= 3");
  pose.Check();
  if (min_frames_between_keyframes < 0) check.Fail("min_frames_between_keyframes must be >= 0");
  if (max_frames_between_keyframes < 1 ||
      max_frames_between_keyframes < min_frames_between_keyframes) {
    check.Fail("max_frames_between_keyframes must be >= max(1, min_frames_between_keyframes)");
  }
  if (!(max_keyframe_interval > 0)) check.Fail("max_keyframe_interval must be > 0");
  if (!(keyframe_tracked_ratio > 0 && keyframe_tracked_ratio <= 1)) {
    check.Fail("keyframe_tracked_ratio must be in (0, 1]");
  }
  if (keyframe_reference_min_observations < 1) {
    check.Fail("keyframe_reference_min_observations must be >= 1");
  }
  if (!(keyframe_weak_ratio >= 0 && keyframe_weak_ratio <= keyframe_tracked_ratio)) {
    check.Fail("keyframe_weak_ratio must be in [0, keyframe_tracked_ratio]");
  }
  if (keyframe_min_tracked < 0) check.Fail("keyframe_min_tracked must be >= 0");
  if (!(forced_keyframe_interval >= 0)) check.Fail("forced_keyframe_interval must be >= 0");
  if (local_keyframes < 1) check.Fail("local_keyframes must be >= 1");
  if (triangulation_keyframes < 1) check.Fail("triangulation_keyframes must be >= 1");
  if (map_reuse_keyframes < 0) check.Fail("map_reuse_keyframes must be >= 0");
  stereo.Check();
  if (!(max_depth_baselines > 0)) check.Fail("max_depth_baselines must be > 0");
  if (!(min_depth >= 0)) check.Fail("min_depth must be >= 0");
  if (!(max_depth > min_depth)) check.Fail("max_depth must be > min_depth");
  if (!(depth_sigma_factor > 0)) check.Fail("depth_sigma_factor must be > 0");
  if (min_init_points < 3) check.Fail("min_init_points must be >= 3");
  if (max_new_landmarks < 1) check.Fail("max_new_landmarks must be >= 1");
  initializer.Check();
  if (!(min_parallax_degrees > 0)) check.Fail("min_parallax_degrees must be > 0");
  if (max_init_frames < 1) check.Fail("max_init_frames must be >= 1");
  if (!(min_found_ratio >= 0 && min_found_ratio <= 1))
    check.Fail("min_found_ratio must be in [0, 1]");
  if (!(redundant_keyframe_ratio > 0 && redundant_keyframe_ratio <= 1)) {
    check.Fail("redundant_keyframe_ratio must be in (0, 1]");
  }
  if (redundant_keyframe_observers < 1) check.Fail("redundant_keyframe_observers must be >= 1");
  if (max_lost_frames < 1) check.Fail("max_lost_frames must be >= 1");
  if (!(max_inertial_only_seconds >= 0)) check.Fail("max_inertial_only_seconds must be >= 0");
  dynamic.Check();
}

FrameBuilderOptions ToFrameBuilderOptions(const TrackerOptions& o) {
  FrameBuilderOptions b;
  b.mode = o.mode;
  b.features = o.features;
  b.extractor_options = o.extractor_options;
  b.stereo = o.stereo;
  b.min_depth = o.min_depth;
  b.max_depth = o.max_depth;
  b.stereo_every_frame = o.stereo_every_frame;
  b.parallel_extraction = o.parallel_extraction;
  b.dynamic = o.dynamic;
  return b;
}

LocalMapperOptions ToLocalMapperOptions(const TrackerOptions& o) {
  LocalMapperOptions m;
  m.mode = o.mode;
  m.pixel_sigma = o.pixel_sigma;
  m.max_depth_baselines = o.max_depth_baselines;
  m.max_depth = o.max_depth;
  m.depth_sigma_factor = o.depth_sigma_factor;
  m.max_new_landmarks = o.max_new_landmarks;
  m.min_parallax_degrees = o.min_parallax_degrees;
  m.triangulation_keyframes = o.triangulation_keyframes;
  m.local_keyframes = o.local_keyframes;
  m.min_found_ratio = o.min_found_ratio;
  m.archive_landmarks = o.map_reuse_keyframes > 0;
  m.cull_redundant_keyframes = o.cull_redundant_keyframes;
  m.redundant_keyframe_ratio = o.redundant_keyframe_ratio;
  m.redundant_keyframe_observers = o.redundant_keyframe_observers;
  return m;
}

MapBootstrapperOptions ToMapBootstrapperOptions(const TrackerOptions& o) {
  MapBootstrapperOptions b;
  b.mode = o.mode;
  b.pixel_sigma = o.pixel_sigma;
  b.min_init_points = o.min_init_points;
  b.initializer = o.initializer;
  b.max_init_frames = o.max_init_frames;
  b.initial_world_from_body = o.initial_world_from_body;
  return b;
}

RelocalizationOptions WithTrackerMeasurements(RelocalizationOptions r, const TrackerOptions& o) {
  r.mode = o.mode;
  r.pixel_sigma = o.pixel_sigma;
  r.depth_sigma_factor = o.depth_sigma_factor;
  r.pose = o.pose;
  return r;
}

Tracker::Tracker(TrackerOptions options, const factors::CameraRig& rig,
                 const PluginRegistry& plugins)
    : options_(std::move(options)) {
  options_.Check();
  frame_builder_ = std::make_unique<FrameBuilder>(ToFrameBuilderOptions(options_), rig, plugins);
  matcher_ = plugins.CreateMatcher(options_.features, options_.matcher_options);
  local_mapper_ = std::make_unique<LocalMapper>(ToLocalMapperOptions(options_), tracking_rig(),
                                                frame_builder_->baseline(), matcher_.get());
  bootstrapper_ = std::make_unique<MapBootstrapper>(
      ToMapBootstrapperOptions(options_), tracking_rig(), matcher_.get(), local_mapper_.get());
}

Tracker::~Tracker() = default;

// ---- one frame --------------------------------------------------------------------------------

FrameResult Tracker::Track(double timestamp, const std::vector<cv::Mat>& images,
                           const cv::Mat& depth) {
  // The image count and sizes are checked by FrameBuilder::Build.
  if (!std::isfinite(timestamp)) throw std::invalid_argument("Tracker: non-finite timestamp");
  const Clock::time_point t0 = Clock::now();
  frame_builder_->SetLastMatchCount(last_match_count_);
  Frame frame = frame_builder_->Build(timestamp, images, depth, std::exchange(dataset_masks_, {}));
  FrameResult result;
  result.frame_id = frame.id;
  result.timestamp = timestamp;
  result.num_features = frame.num_features();
  result.timing.extraction = core::MillisecondsBetween(t0, Clock::now());
  if (const DynamicFrameReport& d = frame_builder_->last_dynamic_report(); d.ran) {
    result.dynamic_rejected = d.rejected();
    result.timing.dynamic = d.mask_ms + d.filter_ms;
    result.moving_landmarks = CullMovingLandmarks(d);
  }
  if (state_ == TrackingState::kNotInitialized) {
    Initialize(&frame, &result);
  } else {
    TrackInitialized(&frame, &result);
  }
  UpdateMotionModel(frame);
  if (result.relocalized) velocity_.reset();  // no velocity across the jump
  FinishResult(&frame, &result);
  last_match_count_ = result.state == TrackingState::kOk ? result.num_inliers : 0;
  result.timing.total = core::MillisecondsBetween(t0, Clock::now());
  return result;
}

void Tracker::Initialize(Frame* frame, FrameResult* result) {
  frame_builder_->CompleteStereo(frame, &result->timing.extraction);
  const Clock::time_point tm = Clock::now();
  const bool ok =
      options_.mode == SensorMode::kMono ? InitializeMono(frame) : InitializeStereoRgbd(frame);
  result->timing.mapping = core::MillisecondsBetween(tm, Clock::now());
  if (ok) {
    state_ = TrackingState::kOk;
    last_tracked_timestamp_ = frame->timestamp;
    result->is_keyframe = true;
  }
}

void Tracker::TrackInitialized(Frame* frame, FrameResult* result) {
  int num_matches = 0;
  // While lost, relocalisation comes first (ORB-SLAM); then the motion prior.
  const bool was_lost = state_ == TrackingState::kLost;
  bool ok = was_lost && TryRelocalize(frame, result, &num_matches);
  if (!ok) ok = TrackFrame(frame, &result->timing, &num_matches);
  if (!ok) frame_builder_->CompleteStereo(frame, &result->timing.extraction);
  if (!ok && lost_hook_) {
    if (std::optional<factors::SE3d> pose = lost_hook_(*frame)) {
      frame->world_from_body = *pose;
      // Drop the failed attempt's associations; the stereo/depth data stay.
      frame->ClearLandmarks();
      ok = TrackFrame(frame, &result->timing, &num_matches);
    }
  }
  if (!ok && CarryByInertia(frame)) {
    result->num_matches = num_matches;
    return;
  }
  if (!ok && !was_lost) ok = TryRelocalize(frame, result, &num_matches);
  result->num_matches = num_matches;
  if (!ok) {
    HandleLost(frame, result);
    return;
  }
  state_ = TrackingState::kOk;
  consecutive_lost_ = 0;
  last_tracked_timestamp_ = frame->timestamp;
  for (int i = 0; i < frame->num_features(); ++i) {
    if (frame->landmarks[i] < 0 || frame->outliers[i]) continue;
    if (LocalLandmark* l = local_map_.FindLandmark(frame->landmarks[i])) ++l->found;
  }
  if (NeedKeyframe(frame, &result->timing.extraction)) {
    frame_builder_->CompleteStereo(frame, &result->timing.extraction);
    const Clock::time_point tm = Clock::now();
    MakeKeyframe(frame);
    result->is_keyframe = true;
    result->timing.mapping = core::MillisecondsBetween(tm, Clock::now());
  }
}

void Tracker::HandleLost(Frame* frame, FrameResult* result) {
  if (state_ != TrackingState::kLost) lost_since_ = frame->timestamp;
  state_ = TrackingState::kLost;
  ++num_lost_frames_;
  ++consecutive_lost_;
  if (consecutive_lost_ < options_.max_lost_frames) return;
  if (WaitForRelocalization(frame->timestamp)) return;
  const Clock::time_point tm = Clock::now();
  if (options_.mode == SensorMode::kMono) {
    ResetMap();
  } else if (InitializeStereoRgbd(frame)) {
    // Re-initialised at the predicted pose: tracking continues from a fresh local map.
    state_ = TrackingState::kOk;
    consecutive_lost_ = 0;
    last_tracked_timestamp_ = frame->timestamp;
    result->is_keyframe = true;
  }
  result->timing.mapping = core::MillisecondsBetween(tm, Clock::now());
}

bool Tracker::CarryByInertia(Frame* frame) {
  if (!motion_prior_hook_ || !last_frame_.has_pose ||
      frame->timestamp - last_tracked_timestamp_ > options_.max_inertial_only_seconds) {
    return false;
  }
  const std::optional<factors::SE3d> predicted =
      motion_prior_hook_(last_frame_.timestamp, last_frame_.world_from_body, frame->timestamp);
  if (!predicted) return false;
  frame->world_from_body = *predicted;
  frame->has_pose = true;
  frame->ClearLandmarks();
  state_ = TrackingState::kInertialOnly;
  return true;
}

void Tracker::UpdateMotionModel(const Frame& frame) {
  if (state_ != TrackingState::kOk && frame.has_pose) {
    // Keep the predicted pose but drop the velocity, so a failure does not extrapolate forever.
    velocity_.reset();
  } else if (frame.has_pose && last_frame_.has_pose) {
    velocity_ = last_frame_.world_from_body.Inverse() * frame.world_from_body;
  }
}

void Tracker::FinishResult(Frame* frame, FrameResult* result) {
  result->state = state_;
  result->has_pose = frame->has_pose;
  result->world_from_body = frame->world_from_body;
  result->num_inliers = frame->NumTracked();
  result->reference_keyframe = frame->reference_keyframe;
  if (frame->reference_keyframe >= 0) {
    if (const LocalKeyframe* kf = local_map_.FindKeyframe(frame->reference_keyframe)) {
      result->reference_from_body = kf->world_from_body.Inverse() * frame->world_from_body;
    }
    last_reference_from_body_ = result->reference_from_body;
  }
  if (frame->has_pose || state_ == TrackingState::kNotInitialized) {
    frame->images.clear();
    frame->pending_right.release();
    last_frame_ = std::move(*frame);
  }
}

// ---- initialisation and keyframes -------------------------------------------------------------

bool Tracker::InitializeStereoRgbd(Frame* frame) {
  frame_builder_->CompleteStereo(frame);
  std::optional<Bootstrap> b = bootstrapper_->TryStereoRgbd(frame, &local_map_);
  if (!b) return false;
  PublishKeyframe(std::move(b->inserted), *frame);
  return true;
}

bool Tracker::InitializeMono(Frame* frame) {
  std::optional<Bootstrap> b = bootstrapper_->TryMono(frame, &local_map_);
  if (!b) return false;
  velocity_.reset();
  last_keyframe_frame_id_ = frame->id;
  last_keyframe_timestamp_ = frame->timestamp;
  last_keyframe_tracked_ = b->inserted.tracked;
  if (keyframe_callback_) {
    keyframe_callback_(local_map_.FindKeyframe(b->first_id)->frame, b->first_id);
    keyframe_callback_(*frame, b->inserted.id);
  }
  if (sink_) sink_(std::move(b->inserted.update));
  return true;
}

void Tracker::MakeKeyframe(Frame* frame) {
  PublishKeyframe(local_mapper_->InsertKeyframe(frame, &local_map_), *frame);
}

void Tracker::PublishKeyframe(InsertedKeyframe inserted, const Frame& frame) {
  last_keyframe_frame_id_ = frame.id;
  last_keyframe_timestamp_ = frame.timestamp;
  last_keyframe_tracked_ = inserted.tracked;
  if (keyframe_callback_) keyframe_callback_(frame, inserted.id);
  if (sink_) sink_(std::move(inserted.update));
}

void Tracker::ResetMap() {
  local_map_.Clear();
  last_revival_keyframe_ = -1;
  velocity_.reset();
  bootstrapper_->Reset();
  state_ = TrackingState::kNotInitialized;
  consecutive_lost_ = 0;
  last_frame_ = Frame();
}

bool Tracker::NeedKeyframe(Frame* frame, double* extraction_ms) {
  KeyframeRules rules;
  rules.min_frames = options_.min_frames_between_keyframes;
  rules.max_frames = options_.max_frames_between_keyframes;
  rules.max_interval = options_.max_keyframe_interval;
  rules.forced_interval = options_.forced_keyframe_interval;
  rules.tracked_ratio = options_.keyframe_tracked_ratio;
  rules.weak_ratio = options_.keyframe_weak_ratio;
  rules.min_tracked = options_.keyframe_min_tracked;
  rules.rule = options_.keyframe_rule;
  KeyframeEvidence e;
  e.frames_since_keyframe = frame->id - last_keyframe_frame_id_;
  e.seconds_since_keyframe = frame->timestamp - last_keyframe_timestamp_;
  e.tracked = frame->NumTracked();
  e.reference_tracked =
      rules.rule == KeyframeRule::kOrbSlam ? ReferenceTracked(*frame) : last_keyframe_tracked_;
  e.mapper_idle = !mapper_idle_hook_ || mapper_idle_hook_();
  if (options_.mode != SensorMode::kMono) {
    e.need_close_points = [&] { return NeedCloseKeyframe(frame, extraction_ms); };
  }
  return frontend::NeedKeyframe(rules, e);
}

int Tracker::ReferenceTracked(const Frame& frame) const {
  const LocalKeyframe* kf = local_map_.FindKeyframe(frame.reference_keyframe);
  if (kf == nullptr) return last_keyframe_tracked_;
  const int min_observations = local_map_.keyframe_count() < 3
                                   ? std::min(2, options_.keyframe_reference_min_observations)
                                   : options_.keyframe_reference_min_observations;
  // ORB-SLAM counts a stereo / RGB-D keyframe observation twice.
  const int per_keyframe = options_.mode == SensorMode::kMono ? 1 : 2;
  int n = 0;
  for (int i = 0; i < kf->frame.num_features(); ++i) {
    if (kf->frame.landmarks[i] < 0 || kf->frame.outliers[i]) continue;
    const LocalLandmark* l = local_map_.FindLandmark(kf->frame.landmarks[i]);
    if (l != nullptr && l->keyframe_observations * per_keyframe >= min_observations) ++n;
  }
  return n;
}

bool Tracker::NeedCloseKeyframe(Frame* frame, double* extraction_ms) {
  const double max_depth = options_.mode == SensorMode::kStereo
                               ? options_.max_depth_baselines * frame_builder_->baseline()
                               : options_.max_depth;
  const factors::SE3d cam_from_world =
      (frame->world_from_body * tracking_rig().body_from_cam(0)).Inverse();
  int close_tracked = 0;
  for (int i = 0; i < frame->num_features(); ++i) {
    if (frame->landmarks[i] < 0 || frame->outliers[i]) continue;
    double z = frame->depth[i];
    if (z <= 0) {
      const LocalLandmark* l = local_map_.FindLandmark(frame->landmarks[i]);
      if (l == nullptr) continue;
      z = (cam_from_world * l->point).z();
    }
    if (z > 0 && z <= max_depth) ++close_tracked;
  }
  if (close_tracked >= kMinCloseTracked) return false;
  frame_builder_->CompleteStereo(frame, extraction_ms);
  int close_untracked = 0;
  for (int i = 0; i < frame->num_features(); ++i) {
    const bool tracked = frame->landmarks[i] >= 0 && !frame->outliers[i];
    if (!tracked && frame->depth[i] > 0 && frame->depth[i] <= max_depth) ++close_untracked;
  }
  return close_untracked > kMaxCloseUntracked;
}

// ---- back-end results --------------------------------------------------------------------------

void Tracker::SyncFromMap() {
  if (map_ == nullptr) return;
  const std::vector<backend::LandmarkId> removed = local_map_.SyncFromMap(*map_);
  if (!removed.empty()) {
    const std::set<backend::LandmarkId> removed_set(removed.begin(), removed.end());
    for (auto& lid : last_frame_.landmarks) {
      if (lid >= 0 && removed_set.count(lid)) lid = -1;
    }
  }
  if (last_frame_.has_pose && last_frame_.reference_keyframe >= 0) {
    if (const LocalKeyframe* kf = local_map_.FindKeyframe(last_frame_.reference_keyframe)) {
      last_frame_.world_from_body = kf->world_from_body * last_reference_from_body_;
    }
  }
}

}  // namespace cairn::frontend
