// Relocalizer: the pose of a frame in the EXISTING map after tracking was lost (after ORB-SLAM's
// Tracking::Relocalization and KeyFrameDatabase::DetectRelocalizationCandidates; Mur-Artal et
// al., "ORB-SLAM: a Versatile and Accurate Monocular SLAM System", T-RO 2015, section V-B).
//
// Relocalize(frame), in named steps:
//  1. Describe: the frame's camera-0 features -> a PlaceDescription (PlaceRecognizer::Describe).
//     A frame without features (a black image) has no candidate.
//  2. Candidates: the recognizer's database is queried (keyframes sharing >= 1 word, then those
//     sharing >= min_shared_words_fraction of the best one's words, at most query_results). Each
//     candidate's group is itself plus its group_keyframes best covisible keyframes; the group's
//     score is the sum of the L1 scores of its members that are candidates too. The best keyframe
//     (highest own score) of every group scoring >= min_group_score_fraction * the best group's
//     score is kept, best group first; then the other members of those groups by score (in a
//     small map every group holds the same keyframes and has the same best one, which may not
//     be the right one); at most max_candidates in all.
//  3. Per candidate, until one is accepted:
//     a. matching: the frame's features against the candidate's stored features
//        (KeyframeFeatureStore) that carry a landmark (FeatureLandmarks, under the Map's read
//        lock), through the Matcher plugin (unguided); fewer than min_matches: next candidate;
//     b. P3P RANSAC (EstimateAbsolutePose, geometric_solvers.h) on the bearings of the frame's
//        features (camera 0 of the tracking rig, Camera::Unproject) and the landmarks' points:
//        an inlier's angular error is below AngleFromPixels(ransac_pixel_error, fx); the seed is
//        ransac_seed + frame.id (same input, same result); world_from_body = world_from_cam *
//        cam_from_body;
//     c. pose-only optimisation (OptimizePose, pose_optimizer.h) over the RANSAC inliers with
//        the frame's measurements (stereo / depth rows where the frame has them);
//     d. guided search: the landmarks of the candidate and its guided_keyframes best covisible
//        keyframes (their descriptor and octave from the observing keyframe's stored feature)
//        not matched yet are projected with the pose and matched within search_radius * the
//        predicted level's scale (Matcher, projection-guided); the pose is optimised again over
//        all associations;
//     e. accepted with >= min_inliers inliers of that last optimisation.
//
// Frames and units: world_from_body as in the Map (metres; map units in mono), pixels as in
// camera.h. The result's associations are the frame's camera-0 feature indices and the Map's
// landmark ids kept as inliers by the last optimisation.
//
// Threading: Relocalize runs on the tracking thread. It reads the recognizer's database and the
// feature store (both thread-safe) and the Map under its read lock (released before any solve);
// it calls the Matcher, which must not be used by another thread at the same time.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "cairn/backend/map.h"
#include "cairn/factors/camera_rig.h"
#include "cairn/factors/se3.h"
#include "cairn/frontend/frame.h"
#include "cairn/frontend/keyframe_features.h"
#include "cairn/frontend/matcher.h"
#include "cairn/frontend/place_recognizer.h"
#include "cairn/frontend/pose_optimizer.h"

namespace cairn::frontend {

// Config `relocalization: {...}` (docs/relocalization.md); ORB-SLAM's numbers by default.
struct RelocalizationOptions {
  bool enabled = true;  // with a place recognizer configured: relocalise when tracking is lost
  // Candidates (step 2).
  int query_results = 50;                  // most database answers considered, >= 1
  double min_shared_words_fraction = 0.8;  // of the best answer's shared words, in [0, 1]
  int group_keyframes = 10;                // covisible keyframes per candidate group, >= 0
  double min_group_score_fraction = 0.75;  // of the best group score, in [0, 1]
  int max_candidates = 10;                 // candidates verified per attempt, >= 1
  // Verification (step 3).
  int min_matches = 15;              // descriptor matches with the candidate, >= 4
  double ransac_pixel_error = 2.45;  // pixels (sqrt(5.991) at 1 px), > 0
  int ransac_iterations = 300;       // >= 1
  int min_ransac_inliers = 10;       // P3P inliers (and after the first optimisation), >= 4
  std::uint32_t ransac_seed = 0;     // plus the frame id
  int guided_keyframes = 10;         // covisible keyframes whose landmarks are searched, >= 0
  float search_radius = 10.0f;       // pixels at level 0 (times the level scale), > 0
  int min_inliers = 50;              // accepted with at least this many, >= min_ransac_inliers
  // Tracker (tracker.h): stereo / RGB-D re-initialise at the predicted pose (a new origin) after
  // this many seconds of failed relocalisation; 0 = never (frames stay lost). Mono never
  // restarts while relocalisation is on.
  double reinitialize_after_seconds = 0.0;  // >= 0

  // The frame's measurement model (not configuration keys: the Tracker copies its own,
  // WithTrackerMeasurements in tracker.h).
  SensorMode mode = SensorMode::kStereo;
  double pixel_sigma = 1.0;          // pixels at level 0, > 0
  double depth_sigma_factor = 0.01;  // RGB-D depth sigma = factor * z^2 (m), > 0
  PoseOptimizerOptions pose;

  // Throws std::invalid_argument naming the bad field ("relocalization.<field>").
  void Check() const;
};

// A landmark of the candidate's neighbourhood with what projection matching needs (the Tracker
// rebuilds its local map from these).
struct RelocalizationLandmark {
  backend::LandmarkId id = -1;
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
  cv::Mat descriptor;  // one row, from the observing keyframe's stored feature
  int octave = 0;
  float angle = 0.0f;
  double observed_distance = 1.0;  // from the observing keyframe's camera (m)
  backend::KeyframeId observed_by = -1;
};

// A keyframe of the candidate's neighbourhood: its stored features and their landmarks.
struct RelocalizationKeyframe {
  backend::KeyframeId id = -1;
  factors::SE3d world_from_body;
  std::shared_ptr<const FeatureSet> features;
  std::vector<backend::LandmarkId> landmarks;  // per feature, -1 where none
};

struct RelocalizationResult {
  factors::SE3d world_from_body;
  backend::KeyframeId keyframe_id = -1;  // the accepted candidate
  // (frame feature index, landmark id) of the inliers, by feature index.
  std::vector<std::pair<int, backend::LandmarkId>> associations;
  // The candidate's best covisible keyframes (guided_keyframes, increasing id), then the
  // candidate; and the landmarks they observe in camera 0 with a stored feature.
  std::vector<RelocalizationKeyframe> keyframes;
  std::vector<RelocalizationLandmark> landmarks;
};

// What one attempt did (also when it fails).
struct RelocalizationSummary {
  int num_candidates = 0;      // after the group filter
  int candidates_tried = 0;    // verified (step 3)
  int num_matches = 0;         // of the last candidate tried (step 3a)
  int num_ransac_inliers = 0;  // of the last candidate tried
  int num_inliers = 0;         // final inliers of the last candidate tried
  bool success = false;
  backend::KeyframeId keyframe_id = -1;  // the accepted candidate, -1 on failure
  double milliseconds = 0.0;             // wall-clock time of the attempt
  // "relocalised at keyframe 12: 148 inliers (3 candidates, 2 tried), 4.1 ms" or
  // "failed: 3 candidates, 3 tried, last 31 matches, 12 RANSAC inliers, 40 inliers, 4.1 ms".
  std::string BriefReport() const;
};

class Relocalizer {
 public:
  // Not owned; all must outlive the Relocalizer. `rig`: the tracking rig (camera 0 tracks).
  // Calls options.Check(); throws std::invalid_argument for a null pointer.
  Relocalizer(RelocalizationOptions options, const factors::CameraRig& rig,
              const PlaceRecognizer* recognizer, const KeyframeFeatureStore* features,
              const backend::Map* map, Matcher* matcher);

  // The pose of `frame` in the Map, or nullopt (no features, no candidate, none verified).
  // `frame` needs camera-0 features with associations sized to them (Frame::ResetAssociations);
  // its stereo / depth data are used when present. Never throws on an empty or black frame.
  std::optional<RelocalizationResult> Relocalize(const Frame& frame,
                                                 RelocalizationSummary* summary = nullptr) const;

  const RelocalizationOptions& options() const { return options_; }

 private:
  struct Verification;

  std::vector<backend::KeyframeId> Candidates(const PlaceDescription& description,
                                              RelocalizationSummary* summary) const;
  bool Verify(const Frame& frame, backend::KeyframeId candidate, Verification* v,
              RelocalizationSummary* summary) const;
  bool MatchCandidate(const Frame& frame, backend::KeyframeId candidate, Verification* v) const;
  bool EstimateInitialPose(const Frame& frame, Verification* v) const;
  // Pose optimisation over v's associations; drops the outliers; returns the inlier count.
  int OptimizeAssociations(const Frame& frame, Verification* v) const;
  void LoadNeighbourhood(backend::KeyframeId candidate, Verification* v) const;
  int SearchByProjection(const Frame& frame, Verification* v) const;

  RelocalizationOptions options_;
  const factors::CameraRig& rig_;
  const PlaceRecognizer* recognizer_;
  const KeyframeFeatureStore* features_;
  const backend::Map* map_;
  Matcher* matcher_;
};

}  // namespace cairn::frontend
