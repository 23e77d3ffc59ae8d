// Tracker: visual tracking and local mapping of mono, stereo and RGB-D frames (after ORB-SLAM's
// Tracking + the point-creation part of LocalMapping), feeding keyframes to the back-end.
//
// Per frame (Track):
//  1. features: the extractor plugin on camera 0 (and, stereo, on the right rectified image);
//     stereo pairs are rectified first (StereoRectifier), RGB-D depths are read at the keypoints;
//     stereo depth = fx b / disparity (ComputeStereoMatches). Stereo matching is deferred: by
//     default the right image is rectified, extracted and matched only when depth is needed
//     (initialisation, the keyframe decision's close-point test, a new keyframe, a lost frame),
//     so ordinary frames are tracked with left-image observations of known landmarks (their
//     poses come from the map's 3D points; stereo adds little there, and the left image gets
//     both extraction threads). stereo_every_frame = true matches every frame (ORB-SLAM), in
//     parallel with the left image when parallel_extraction.
//  2. initialisation: stereo / RGB-D: the first frame with >= min_init_points points with depth
//     becomes keyframe 0 at initial_world_from_body, its points the first landmarks. Mono: the
//     first frame with enough features is the reference; every later frame is matched to it with
//     the plugin Matcher and InitializeTwoView (map_initializer.h) is tried; on success keyframes
//     0 and 1 and the triangulated landmarks (median depth 1) start the map.
//  3. motion prior: constant velocity, T_pred = T_last * (T_prev^-1 T_last); a MotionPriorHook
//     (IMU) may replace it.
//  4. projection matching against the last frame (its tracked landmarks projected with the prior,
//     search radius last_frame_radius * level scale, rotation-consistency check), or with
//     frame_matching = kMatcher the plugin Matcher between the last frame and this one (SL-SLAM's
//     LightGlue tracking) -> pose-only optimisation (pose_optimizer.h). When that leaves <
//     min_last_frame_matches inliers: plain descriptor matching through the plugin Matcher against
//     the last keyframe, then pose optimisation from the prior.
//  5. local map: the landmarks of the tracker's local map (those seen by the last
//     local_keyframes keyframes, plus map reuse: those of up to map_reuse_keyframes back-end
//     keyframes most covisible with the reference keyframe and as many that look at the same
//     place from nearby, which come back from the archive) not matched yet are projected (radius
//     local_map_radius * level scale, predicted octave window +-1) and matched; pose
//     optimisation again. Tracking is OK
//     with >= min_inliers inliers, otherwise LOST (counted; the LostHook may give a pose).
//  6. keyframe decision (ORB-SLAM's NeedNewKeyFrame, simplified): a keyframe is made when
//     min_frames_between_keyframes have passed and any of: max_frames_between_keyframes or
//     max_keyframe_interval seconds since the last one; tracked inliers < keyframe_tracked_ratio *
//     those of the last keyframe; (stereo/RGB-D) fewer than 100 close tracked points (measured
//     depth, or the landmark's depth in the camera when the feature has none) while >= 70 close
//     untracked points (measured depth) exist.
//  7. new landmarks: stereo / RGB-D: the unassociated features with a depth <= max_depth
//     (max_depth_baselines * baseline for stereo), closest first, at most max_new_landmarks;
//     mono: features of the new keyframe matched (plugin Matcher, unguided) with the unassociated
//     features of each of the last triangulation_keyframes keyframes, triangulated
//     (triangulation.h) when the parallax exceeds min_parallax_degrees, both depths are positive
//     and both reprojection errors pass chi2(2, 0.95).
//  8. landmark culling (ORB-SLAM's MapPointCulling): a landmark created >= 2 keyframes ago that
//     was found in fewer than min_found_ratio of the frames where it was predicted visible, or
//     (mono) that has fewer than 2 keyframe observations 3 keyframes after its creation, leaves
//     the local map and is listed in the next KeyframeMessage for removal from the back-end Map.
//  9. the keyframe goes to the KeyframeSink (System inserts it into backend::Smoother inline, or
//     queues it for its worker thread). SyncFromMap() (called by System after a smoother update)
//     reads the back-end Map under its read lock and copies the optimised keyframe poses and
//     landmark points into the local map; the last frame is moved with its reference keyframe.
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
#include "cairn/frontend/map_initializer.h"
#include "cairn/frontend/pose_optimizer.h"
#include "cairn/frontend/registry.h"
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

// The tracker's body frame in the dataset's (camera 0 of `rig`): identity, except mono, whose body
// frame sits at the camera centre, SE3(I, body_from_cam0.translation()) (see tracking_rig()).
// Ground truth in the tracker's frame is world_from_body * TrackedBodyOffset(mode, rig).
factors::SE3d TrackedBodyOffset(SensorMode mode, const factors::CameraRig& rig);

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
  int min_frames_between_keyframes = 0;
  int max_frames_between_keyframes = 20;
  double max_keyframe_interval = 1.0;    // seconds, > 0
  double keyframe_tracked_ratio = 0.75;  // in (0, 1]
  int local_keyframes = 8;               // keyframes whose landmarks form the local map (>= 1)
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
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

// Per-frame timing in milliseconds.
struct FrameTiming {
  double extraction = 0.0;         // rectification + extraction + stereo / depth
  double matching = 0.0;           // projection and descriptor matching
  double pose_optimization = 0.0;  // pose-only solves
  double mapping = 0.0;            // keyframe creation, triangulation, culling (not the smoother)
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
  FrameTiming timing;
};

// What the tracker hands to the back-end for one keyframe.
struct KeyframeMessage {
  backend::Keyframe keyframe;                    // with its observations
  std::vector<backend::Landmark> new_landmarks;  // created by this keyframe
  // Observations of the new landmarks by EARLIER keyframes (mono triangulation, initialisation).
  std::vector<backend::Observation> earlier_observations;
  // Landmarks culled by the tracker, to remove from the Map before inserting the keyframe.
  std::vector<backend::LandmarkId> culled_landmarks;
  // Mono initialisation: the first keyframe, inserted before `keyframe` (id -1 when absent).
  std::optional<backend::Keyframe> previous_keyframe;
};

class Tracker {
 public:
  using KeyframeSink = std::function<void(KeyframeMessage message)>;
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

  // The rig the back-end must use: stereo: the rectified pair; otherwise camera 0 of the input.
  // Mono: its body frame sits at the camera centre (body_from_cam keeps its rotation, loses its
  // translation): the lever arm's metric length has no meaning at the map's unknown scale, and
  // a metric offset in a map of another unit bends the trajectory (V1_02 mono ATE 0.11 m -> 0.005
  // m against camera centres). Mono poses are of that frame.
  const factors::CameraRig& tracking_rig() const { return tracking_rig_; }
  // Where SyncFromMap reads (may be set after construction; null: no sync).
  void SetMap(const backend::Map* map) { map_ = map; }
  void SetKeyframeSink(KeyframeSink sink) { sink_ = std::move(sink); }
  void SetMotionPriorHook(MotionPriorHook hook) { motion_prior_hook_ = std::move(hook); }
  void SetKeyframeCallback(KeyframeCallback callback) { keyframe_callback_ = std::move(callback); }
  void SetLostHook(LostHook hook) { lost_hook_ = std::move(hook); }

  // Tracks one frame. images: mono / RGB-D one image (CV_8UC1 or BGR CV_8UC3), stereo two.
  // depth: RGB-D CV_32FC1 metres (0 = none) registered to the image. Throws
  // std::invalid_argument for a wrong number of images or sizes that differ from the rig.
  FrameResult Track(double timestamp, const std::vector<cv::Mat>& images,
                    const cv::Mat& depth = cv::Mat());

  // Copies keyframe poses and landmark points from the Map (read lock), drops landmarks the
  // back-end removed, and moves the last frame with its reference keyframe.
  void SyncFromMap();

  TrackingState state() const { return state_; }
  int num_lost_frames() const { return num_lost_frames_; }
  int num_keyframes() const { return static_cast<int>(keyframe_order_.size()); }
  int num_local_landmarks() const { return static_cast<int>(landmarks_.size()); }
  const Frame& last_frame() const { return last_frame_; }
  const TrackerOptions& options() const { return options_; }

 private:
  struct LocalLandmark;
  struct LocalKeyframe;
  class ExtractionWorker;  // one persistent thread (deterministic memory layout)

  FrameResult TrackInternal(double timestamp, const std::vector<cv::Mat>& images,
                            const cv::Mat& depth);
  void BuildFrame(double timestamp, const std::vector<cv::Mat>& images, const cv::Mat& depth,
                  Frame* frame);
  bool InitializeStereoRgbd(Frame* frame);
  bool InitializeMono(Frame* frame);
  int MatchByProjection(const std::vector<backend::LandmarkId>& ids, const factors::SE3d& pose,
                        float radius, bool check_orientation, Frame* frame);
  int MatchLastKeyframe(Frame* frame);
  // Unguided plugin-Matcher association of `frame` with the landmarks tracked in `reference`
  // (its features with a live, non-outlier landmark); returns the number of features associated.
  int MatchTrackedLandmarks(const Frame& reference, Frame* frame);
  int OptimizeFramePose(Frame* frame);
  bool TrackFrame(Frame* frame, FrameTiming* timing, int* num_matches);
  // Stereo: the deferred right-image rectification, extraction and matching (no-op when done);
  // adds its time to *extraction_ms when given.
  void CompleteStereo(Frame* frame, double* extraction_ms = nullptr);
  // Stereo: takes the right rectified image and its features into `frame`, fills right_u/depth.
  void MatchStereo(const cv::Mat& right_rect, FeatureSet right_features, Frame* frame);
  // May complete the frame's stereo matching (the close-point test).
  bool NeedKeyframe(Frame* frame, double* extraction_ms);
  void CreateKeyframe(Frame* frame);
  std::vector<backend::LandmarkId> LocalLandmarkIds(const Frame& frame);
  // Moves archived landmarks observed by Map keyframes covisible with frame's reference keyframe
  // back into the local map (map_reuse_keyframes).
  void ReviveCovisibleLandmarks(const Frame& frame);
  std::vector<backend::LandmarkId> CullLandmarks();
  void ResetMap();

  TrackerOptions options_;
  factors::CameraRig input_rig_;
  factors::CameraRig tracking_rig_;
  std::unique_ptr<StereoRectifier> rectifier_;
  std::unique_ptr<FeatureExtractor> extractor_;
  std::unique_ptr<FeatureExtractor> right_extractor_;
  std::unique_ptr<ExtractionWorker> right_worker_;
  std::unique_ptr<Matcher> matcher_;
  const backend::Map* map_ = nullptr;
  KeyframeSink sink_;
  MotionPriorHook motion_prior_hook_;
  KeyframeCallback keyframe_callback_;
  LostHook lost_hook_;

  TrackingState state_ = TrackingState::kNotInitialized;
  int num_lost_frames_ = 0;
  int consecutive_lost_ = 0;
  std::int64_t next_frame_id_ = 0;
  backend::KeyframeId next_keyframe_id_ = 0;
  backend::LandmarkId next_landmark_id_ = 0;
  Frame last_frame_;
  factors::SE3d last_reference_from_body_;  // last frame relative to its reference keyframe
  std::optional<factors::SE3d> velocity_;   // T_prev^-1 T_last
  Frame mono_reference_;                    // mono initialisation reference
  std::map<backend::LandmarkId, std::unique_ptr<LocalLandmark>> landmarks_;
  // Landmarks that left the local window (still in the Map), for map reuse.
  std::map<backend::LandmarkId, std::unique_ptr<LocalLandmark>> archived_landmarks_;
  backend::KeyframeId last_revival_keyframe_ = -1;  // reference keyframe of the last revival
  std::map<backend::KeyframeId, std::unique_ptr<LocalKeyframe>> keyframes_;
  std::vector<backend::KeyframeId> keyframe_order_;
  std::int64_t last_keyframe_frame_id_ = -1;
  double last_keyframe_timestamp_ = 0.0;
  int last_keyframe_tracked_ = 0;
  std::vector<backend::LandmarkId> pending_culled_;
};

}  // namespace cairn::frontend
