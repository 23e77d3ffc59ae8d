// Tracker: per-frame visual tracking of mono, stereo and RGB-D frames (after ORB-SLAM's
// Tracking), the caller-thread stage of the pipeline. It owns the rooms of the tracking thread:
// the FrameBuilder (frame_builder.h: rectification, extraction, deferred stereo / RGB-D depth),
// the LocalMap (local_map.h), the MapBootstrapper (map_bootstrapper.h: the first keyframes) and
// the LocalMapper (local_mapper.h), whose InsertKeyframe half runs here and whose Process half the
// System runs on the mapping thread.
//
// Per frame (Track):
//  1. FrameBuilder::Build (camera-0 features; the extractor first receives the last frame's
//     matched count, FeatureExtractor::SetLastMatchCount). Stereo matching is deferred to where
//     depth is needed: initialisation, the keyframe decision's close-point test, a new keyframe,
//     a lost frame (stereo_every_frame = true matches every frame, ORB-SLAM).
//  2. not initialised: MapBootstrapper (stereo / RGB-D: one frame with depth; mono: two views).
//  3. motion prior: constant velocity, T_pred = T_last * (T_prev^-1 T_last); a MotionPriorHook
//     (IMU) may replace it.
//  4. association with the last frame: projection matching (its tracked landmarks projected with
//     the prior, search radius last_frame_radius * level scale, rotation-consistency check, twice
//     the radius when < min_last_frame_matches), or with frame_matching = kMatcher the plugin
//     Matcher between the last frame and this one (SL-SLAM's LightGlue tracking) -> pose-only
//     optimisation (pose_optimizer.h). When that leaves < min_last_frame_matches inliers: plain
//     descriptor matching through the plugin Matcher against the last keyframe, then pose
//     optimisation from the prior.
//  5. local map: the landmarks of the local map (those seen by the last local_keyframes
//     keyframes, plus map reuse: those of up to map_reuse_keyframes back-end keyframes most
//     covisible with the reference keyframe and as many that look at the same place from nearby,
//     which come back from the archive) not matched yet are projected (radius local_map_radius *
//     level scale, predicted octave window +-1) and matched; pose optimisation again. Tracking is
//     OK with >= min_inliers inliers, otherwise LOST (counted; the LostHook may give a pose; after
//     max_lost_frames stereo / RGB-D re-initialise at the predicted pose, mono starts over).
//     With a Relocalizer (EnableRelocalization, relocalizer.h; tracker_relocalization.cc): a
//     frame whose tracking fails, and every frame while LOST (before the motion-prior attempt),
//     is relocalised in the existing map; on success the local map is rebuilt around the
//     candidate keyframe (its covisible keyframes and their landmarks; the old local landmarks go
//     to the map-reuse archive), the candidate becomes the reference keyframe, the local map's
//     landmarks are projected and the pose optimised again (OK with >= min_inliers), the velocity
//     is dropped and FrameResult::relocalized is set. While relocalisation is on, mono never
//     starts over (frames stay LOST until it succeeds) and stereo / RGB-D re-initialise only
//     after RelocalizationOptions::reinitialize_after_seconds of loss (0: never).
//     With an IMU hook (visual-inertial), a frame whose tracking fails while the hook gives a
//     prediction is INERTIAL_ONLY (kInertialOnly, the predicted pose, no landmarks) for up to
//     max_inertial_only_seconds; the next frame tracks from the IMU prior as usual, without
//     relocalisation.
//  6. keyframe decision (keyframe_decision.h, keyframe_rule): eager (default): any of
//     max_frames_between_keyframes or max_keyframe_interval since the last one, tracked inliers <
//     keyframe_tracked_ratio * those of the last keyframe, or (stereo/RGB-D) fewer than 100 close
//     tracked points (measured depth, or the landmark's depth in the camera when the feature has
//     none) while > 70 close untracked points (measured depth) exist. orbslam (ORB-SLAM's
//     NeedNewKeyFrame): a tracking drop against the reference keyframe's well-observed landmarks
//     or the close-point rule, when the mapper is idle or the interval has passed or tracking is
//     weak. forced_keyframe_interval (inertial modes) makes one regardless.
//  7. a keyframe: LocalMapper::InsertKeyframe (new landmarks, landmark culling), then the
//     KeyframeUpdate goes to the KeyframeSink (System: inline, or the mapping thread's queue).
//     SyncFromMap() (called by the System after a window optimisation) copies the optimised
//     keyframe poses and landmark points into the local map; the last frame is moved with its
//     reference keyframe.
//
// Seams: MotionPriorHook (IMU preintegration), KeyframeCallback (place recognition), LostHook
// (relocalisation).
//
// Determinism: with the same inputs, the tracker's results depend only on the order of calls
// (the right extractor runs in one persistent thread with its own extractor instance, created
// with the tracker, so memory layouts repeat; RANSAC seeds are fixed).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/backend/map.h"
#include "cairn/factors/camera_rig.h"
#include "cairn/frontend/frame.h"
#include "cairn/frontend/frame_builder.h"
#include "cairn/frontend/keyframe_decision.h"
#include "cairn/frontend/local_map.h"
#include "cairn/frontend/local_mapper.h"
#include "cairn/frontend/map_bootstrapper.h"
#include "cairn/frontend/map_initializer.h"
#include "cairn/frontend/pose_optimizer.h"
#include "cairn/frontend/registry.h"
#include "cairn/frontend/relocalizer.h"
#include "cairn/frontend/stereo.h"

namespace cairn::frontend {

// How a frame is associated with the last frame's tracked landmarks (step 4 of Track).
//  kProjection: ORB-SLAM's constant-velocity projection search (last_frame_radius, then twice
//    that when < min_last_frame_matches).
//  kMatcher: SL-SLAM's frame-to-frame matching: the plugin Matcher (e.g. LightGlue, ALIKE's
//    mutual nearest neighbours), unguided, between the last frame's features that carry a tracked
//    landmark and all features of the new frame; the motion prior only seeds the pose
//    optimisation. The fallback (last keyframe) and the local-map search are the same for both.
enum class FrameMatching { kProjection, kMatcher };
const char* ToString(FrameMatching matching);
// "projection" or "matcher"; anything else throws std::invalid_argument.
FrameMatching FrameMatchingFromString(const std::string& name);

struct TrackerOptions {
  SensorMode mode = SensorMode::kStereo;
  std::string features = "orb";     // plugin name (extractor and matcher)
  PluginOptions extractor_options;  // the plugin's extractor options
  PluginOptions matcher_options;    // the plugin's matcher options
  double pixel_sigma = 1.0;         // pixels at level 0 (times the level scale), > 0
  // Last-frame association (config `frame_matching: projection|matcher`).
  FrameMatching frame_matching = FrameMatching::kProjection;
  // Projection matching.
  float last_frame_radius = 10.0f;  // pixels at level 0, > 0
  float local_map_radius = 4.0f;    // pixels at level 0, > 0
  int min_last_frame_matches = 20;  // below: descriptor matching against the last keyframe
  int min_inliers = 20;             // tracking OK with at least this many inliers (>= 3)
  PoseOptimizerOptions pose;
  // Keyframes.
  // Keyframe decision (keyframe_decision.h: c0, c1a, c2, c1c, c3); the reference-count, weak and
  // min-tracked fields serve the kOrbSlam rule.
  KeyframeRule keyframe_rule = KeyframeRule::kEager;
  int min_frames_between_keyframes = 0;
  int max_frames_between_keyframes = 20;
  double max_keyframe_interval = 1.0;    // seconds, > 0
  double keyframe_tracked_ratio = 0.75;  // in (0, 1]
  // >= 1 (2 while the map has < 3 keyframes); a stereo / RGB-D keyframe counts two (ORB-SLAM).
  int keyframe_reference_min_observations = 3;
  double keyframe_weak_ratio = 0.25;      // in [0, keyframe_tracked_ratio]
  int keyframe_min_tracked = 15;          // >= 0
  double forced_keyframe_interval = 0.0;  // seconds, >= 0 (0 = off)
  int local_keyframes = 8;                // keyframes whose landmarks form the local map (>= 1)
  // Map reuse: the local map also takes the landmarks of up to this many Map keyframes most
  // covisible with the reference keyframe that left the local window (ORB-SLAM's local map:
  // revisited places are matched to their old landmarks, which bounds drift); 0 = off.
  int map_reuse_keyframes = 10;
  // Stereo / RGB-D.
  StereoMatchingOptions stereo;
  double max_depth_baselines = 40.0;  // stereo: close points (landmark creation), > 0
  double min_depth = 0.1;             // RGB-D: metres, >= 0
  double max_depth = 6.0;             // RGB-D: metres, > min_depth
  double depth_sigma_factor = 0.01;   // RGB-D depth sigma = factor * z^2 (m), > 0
  int min_init_points = 100;          // stereo / RGB-D initialisation
  int max_new_landmarks = 300;        // per keyframe (>= 1)
  // Mono.
  MapInitializerOptions initializer;
  double min_parallax_degrees = 1.0;  // triangulation between keyframes, > 0
  int triangulation_keyframes = 3;    // last keyframes a new mono keyframe triangulates with (>= 1)
  int max_init_frames = 30;           // a mono reference older than this is replaced
  // Culling.
  double min_found_ratio = 0.25;  // in [0, 1]
  // Redundant keyframe culling (local_mapper.h, ORB-SLAM's KeyFrameCulling): a keyframe that left
  // the optimised window whose landmarks are >= redundant_keyframe_ratio observed by >=
  // redundant_keyframe_observers other keyframes is removed from the Map. Off by default
  // (docs/pipeline.md has the figures with it on).
  bool cull_redundant_keyframes = false;
  double redundant_keyframe_ratio = 0.9;  // in (0, 1]
  int redundant_keyframe_observers = 3;   // >= 1
  // Visual-inertial (a MotionPriorHook that predicts from the IMU): a frame whose visual tracking
  // fails takes the hook's prediction and is reported kInertialOnly, neither lost nor
  // relocalised, for up to this many seconds [s] since the last tracked frame (>= 0).
  double max_inertial_only_seconds = 2.0;
  // Frames of LOST tracking after which stereo/RGB-D re-initialises at the predicted pose
  // (>= 1); mono resets its initialisation.
  int max_lost_frames = 5;
  // Stereo: rectify, extract and match the right image on every frame instead of only where
  // depth is needed (step 1 above).
  bool stereo_every_frame = false;
  // Stereo with stereo_every_frame: extract the right image in a second, persistent thread (its
  // own extractor instance; results stay bit-identical run to run).
  bool parallel_extraction = true;
  // Pose of the first keyframe (world_from_body).
  factors::SE3d initial_world_from_body;
  // Dynamic scenes (config `dynamic:` at the top level, docs/dynamic.md): masks and the geometric
  // filter in the FrameBuilder; landmarks whose features it rejects are culled.
  DynamicSceneOptions dynamic;
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

// Per-frame timing in milliseconds.
struct FrameTiming {
  double extraction = 0.0;         // rectification + extraction + stereo / depth
  double matching = 0.0;           // projection and descriptor matching
  double pose_optimization = 0.0;  // pose-only solves
  double mapping = 0.0;            // keyframe creation, triangulation, culling (not the smoother)
  double relocalization = 0.0;     // relocalisation attempts (Relocalizer::Relocalize)
  double dynamic = 0.0;            // mask provider + dynamic filter (part of extraction)
  double total = 0.0;
};

struct FrameResult {
  std::int64_t frame_id = -1;
  double timestamp = 0.0;
  TrackingState state = TrackingState::kNotInitialized;
  factors::SE3d world_from_body;  // estimate (predicted when lost)
  bool has_pose = false;
  backend::KeyframeId reference_keyframe = -1;  // -1 before the first keyframe
  factors::SE3d reference_from_body;            // pose relative to the reference keyframe
  bool is_keyframe = false;
  int num_features = 0;
  int num_matches = 0;  // associated before the last pose optimisation
  int num_inliers = 0;
  // The pose comes from relocalisation in the existing map (at keyframe relocalized_keyframe).
  bool relocalized = false;
  backend::KeyframeId relocalized_keyframe = -1;
  // Dynamic scenes: features the dynamic filter removed, and landmarks culled as seen moving.
  int dynamic_rejected = 0;
  int moving_landmarks = 0;
  FrameTiming timing;
};

// The options of the rooms, taken from the tracker's (one `tracker:` block in the config).
FrameBuilderOptions ToFrameBuilderOptions(const TrackerOptions& options);
LocalMapperOptions ToLocalMapperOptions(const TrackerOptions& options);
MapBootstrapperOptions ToMapBootstrapperOptions(const TrackerOptions& options);
// `relocalization` with the tracker's measurement model (mode, pixel and depth sigmas, pose
// optimiser).
RelocalizationOptions WithTrackerMeasurements(RelocalizationOptions relocalization,
                                              const TrackerOptions& options);

class Tracker {
 public:
  using KeyframeSink = std::function<void(KeyframeUpdate update)>;
  // An IMU prior: world_from_body at `timestamp` from the last frame's pose, or nullopt to use the
  // constant-velocity prior.
  using MotionPriorHook = std::function<std::optional<factors::SE3d>(
      double last_timestamp, const factors::SE3d& last_world_from_body, double timestamp)>;
  // Called after every keyframe (place recognition), with the keyframe's frame.
  using KeyframeCallback = std::function<void(const Frame& frame, backend::KeyframeId id)>;
  // Called when tracking fails on a frame; a returned pose (relocalisation) is used as the prior
  // of a second tracking attempt.
  using LostHook = std::function<std::optional<factors::SE3d>(const Frame& frame)>;

  // `rig`: the dataset's cameras (mono/RGB-D: camera 0; stereo: cameras 0 and 1). Calls
  // options.Check(); creates the plugins (unknown names throw std::invalid_argument listing the
  // known ones).
  Tracker(TrackerOptions options, const factors::CameraRig& rig, const PluginRegistry& plugins);
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  // The rig the back-end must use: stereo: the rectified pair; otherwise camera 0 of the input.
  // Mono: its body frame sits at the camera centre (body_from_cam keeps its rotation, loses its
  // translation): the lever arm's metric length has no meaning at the map's unknown scale, and
  // a metric offset in a map of another unit bends the trajectory (V1_02 mono ATE 0.11 m -> 0.005
  // m against camera centres). Mono poses are of that frame.
  const factors::CameraRig& tracking_rig() const { return frame_builder_->tracking_rig(); }
  // Where SyncFromMap and map reuse read (may be set after construction; null: no sync).
  void SetMap(const backend::Map* map) { map_ = map; }
  void SetKeyframeSink(KeyframeSink sink) { sink_ = std::move(sink); }
  void SetMotionPriorHook(MotionPriorHook hook) { motion_prior_hook_ = std::move(hook); }
  void SetKeyframeCallback(KeyframeCallback callback) { keyframe_callback_ = std::move(callback); }
  void SetLostHook(LostHook hook) { lost_hook_ = std::move(hook); }
  // Whether the mapper is idle (the keyframe decision's c1b); unset: always idle.
  void SetMapperIdleHook(std::function<bool()> hook) { mapper_idle_hook_ = std::move(hook); }
  // Relocalisation in the Map set by SetMap (required first) through the tracker's matcher;
  // `recognizer` (its database: the Map's keyframes) and `features` are not owned and must
  // outlive the tracker. `options` get the tracker's measurement model
  // (WithTrackerMeasurements). Throws std::invalid_argument for bad options or null pointers.
  void EnableRelocalization(RelocalizationOptions options, const PlaceRecognizer* recognizer,
                            const KeyframeFeatureStore* features);
  const Relocalizer* relocalizer() const { return relocalizer_.get(); }

  // Tracks one frame. images: mono / RGB-D one image (CV_8UC1 or BGR CV_8UC3), stereo two.
  // depth: RGB-D CV_32FC1 metres (0 = none) registered to the image. Throws
  // std::invalid_argument for a wrong number of images or sizes that differ from the rig.
  FrameResult Track(double timestamp, const std::vector<cv::Mat>& images,
                    const cv::Mat& depth = cv::Mat());
  // The dataset's dynamic masks (one per input camera, CV_8UC1, non-zero on moving objects) of
  // the NEXT Track call only (docs/dynamic.md): the ground_truth_mask provider and the dynamic
  // report's ground-truth counts use them.
  void SetDatasetMasks(std::vector<cv::Mat> masks) { dataset_masks_ = std::move(masks); }
  // What the dynamic stage did to the last frame (FrameBuilder::last_dynamic_report()).
  const DynamicFrameReport& last_dynamic_report() const {
    return frame_builder_->last_dynamic_report();
  }
  bool NeedsDatasetMasks() const { return frame_builder_->NeedsDatasetMasks(); }

  // Copies keyframe poses and landmark points from the Map (read lock), drops landmarks the
  // back-end removed, and moves the last frame with its reference keyframe.
  void SyncFromMap();

  // The LocalMapper whose InsertKeyframe the tracker calls; the System runs its Process.
  LocalMapper& local_mapper() { return *local_mapper_; }
  const LocalMap& local_map() const { return local_map_; }

  TrackingState state() const { return state_; }
  int num_lost_frames() const { return num_lost_frames_; }
  int num_relocalizations() const { return num_relocalizations_; }
  int num_keyframes() const { return local_map_.keyframe_count(); }
  int num_local_landmarks() const { return local_map_.num_landmarks(); }
  const Frame& last_frame() const { return last_frame_; }
  const TrackerOptions& options() const { return options_; }

 private:
  // Steps of Track.
  void Initialize(Frame* frame, FrameResult* result);
  void TrackInitialized(Frame* frame, FrameResult* result);
  void HandleLost(Frame* frame, FrameResult* result);
  // The IMU carries `frame` (kInertialOnly); false when there is no prediction or it is too late.
  bool CarryByInertia(Frame* frame);
  void UpdateMotionModel(const Frame& frame);
  void FinishResult(Frame* frame, FrameResult* result);
  // Association and pose.
  factors::SE3d PredictPose(const Frame& frame) const;
  bool TrackFrame(Frame* frame, FrameTiming* timing, int* num_matches);
  int TrackLastFrame(const factors::SE3d& prior, Frame* frame, FrameTiming* timing);
  int MatchByProjection(const std::vector<backend::LandmarkId>& ids, const factors::SE3d& pose,
                        float radius, bool check_orientation, Frame* frame);
  int MatchLastKeyframe(Frame* frame);
  // Unguided plugin-Matcher association of `frame` with the landmarks tracked in `reference`
  // (its features with a live, non-outlier landmark); returns the number of features associated.
  int MatchTrackedLandmarks(const Frame& reference, Frame* frame);
  int OptimizeFramePose(Frame* frame);
  // Local map and map reuse.
  std::vector<backend::LandmarkId> LocalLandmarkIds(const Frame& frame);
  // Moves archived landmarks observed by Map keyframes covisible with frame's reference keyframe
  // back into the local map (map_reuse_keyframes).
  void ReviveCovisibleLandmarks(const Frame& frame);
  std::vector<backend::KeyframeId> NearbyMapKeyframes(const Frame& frame) const;
  // Keyframes. NeedKeyframe may complete the frame's stereo matching (the close-point test).
  bool NeedKeyframe(Frame* frame, double* extraction_ms);
  // The reference keyframe's landmarks with >= keyframe_reference_min_observations observations,
  // a stereo / RGB-D keyframe counting two as in ORB-SLAM (the last keyframe's tracked count when
  // it left the local map).
  int ReferenceTracked(const Frame& frame) const;
  bool NeedCloseKeyframe(Frame* frame, double* extraction_ms);
  void MakeKeyframe(Frame* frame);
  // Relocalisation (tracker_relocalization.cc). TryRelocalize: true when the frame is tracked
  // again in the existing map.
  bool TryRelocalize(Frame* frame, FrameResult* result, int* num_matches);
  void RebuildLocalMap(const RelocalizationResult& relocalization, Frame* frame);
  // Whether a lost tracker keeps waiting for relocalisation instead of re-initialising.
  bool WaitForRelocalization(double timestamp) const;
  void PublishKeyframe(InsertedKeyframe inserted, const Frame& frame);
  bool InitializeStereoRgbd(Frame* frame);
  bool InitializeMono(Frame* frame);
  void ResetMap();
  // Dynamic scenes (tracker_dynamic.cc): marks the landmarks of the last frame's features that
  // the dynamic filter saw move (their LK tracks end within 2 px of them) seen_moving, drops them
  // from the last frame; returns how many.
  int CullMovingLandmarks(const DynamicFrameReport& report);

  TrackerOptions options_;
  std::unique_ptr<FrameBuilder> frame_builder_;
  std::unique_ptr<Matcher> matcher_;
  std::unique_ptr<LocalMapper> local_mapper_;
  std::unique_ptr<MapBootstrapper> bootstrapper_;
  LocalMap local_map_;
  const backend::Map* map_ = nullptr;
  KeyframeSink sink_;
  MotionPriorHook motion_prior_hook_;
  KeyframeCallback keyframe_callback_;
  LostHook lost_hook_;
  std::function<bool()> mapper_idle_hook_;
  std::unique_ptr<Relocalizer> relocalizer_;

  TrackingState state_ = TrackingState::kNotInitialized;
  int num_lost_frames_ = 0;
  int consecutive_lost_ = 0;
  double lost_since_ = 0.0;              // timestamp of the first frame of the current loss
  double last_tracked_timestamp_ = 0.0;  // the last frame tracked OK
  int num_relocalizations_ = 0;
  int last_match_count_ = 0;            // fed to the extractor (FrameBuilder::SetLastMatchCount)
  std::vector<cv::Mat> dataset_masks_;  // SetDatasetMasks, for the next Track only
  Frame last_frame_;
  factors::SE3d last_reference_from_body_;          // last frame relative to its reference keyframe
  std::optional<factors::SE3d> velocity_;           // T_prev^-1 T_last
  backend::KeyframeId last_revival_keyframe_ = -1;  // reference keyframe of the last revival
  std::int64_t last_keyframe_frame_id_ = -1;
  double last_keyframe_timestamp_ = 0.0;
  int last_keyframe_tracked_ = 0;
};

}  // namespace cairn::frontend
