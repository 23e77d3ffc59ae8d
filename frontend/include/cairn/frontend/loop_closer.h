// LoopCloser: the loop-closer stage (a KeyframeConsumer, keyframe_consumer.h). For every keyframe
// the LocalMapper has finished it
//  1. describes it with the place recognizer (place_recognizer.h) and DETECTS loop candidates
//     (ORB-SLAM2's DetectLoop, Mur-Artal & Tardos T-RO 2017, sec. VI-A; SL-SLAM sec. III-E):
//     - min_score: the lowest score between the keyframe and its covisible keyframes;
//     - database query: keyframes sharing words with it, scoring >= min_score, with at least
//       0.8 x the best candidate's shared words, excluding its covisible keyframes and the
//       min_keyframe_gap keyframes before it;
//     - covisibility groups: each candidate's score accumulated with the scores of its
//       group_size best covisible keyframes that are candidates too; groups scoring >=
//       group_score_ratio x the best group propose their best keyframe;
//     - temporal consistency: a proposal is kept when its group (it and its covisible
//       keyframes) shares a keyframe with a group proposed for each of the previous
//       consistent_keyframes - 1 keyframes (consistent_keyframes consecutive keyframes);
//     then adds the keyframe to the recognizer's database;
//  2. VERIFIES each consistent candidate (loop_verification.cc):
//     - matches the two keyframes' features through the configured Matcher plugin (LightGlue
//       for SuperPoint, as SL-SLAM; ORB's descriptor matcher otherwise), keeping pairs whose
//       features both have landmarks (keyframe_features.h) - at least min_matches;
//     - RANSAC with the 3-point similarity and ORB-SLAM's two-way reprojection test
//       (geometric_solvers.h: EstimateSimilarity; scale fixed for metric maps), then the
//       refinement by two-way reprojection errors (RefineSimilarity / RefineRigid);
//     - guided projection matching: the landmarks of the candidate and its covisible keyframes
//       projected into the keyframe with the estimate, matched by descriptor within
//       projection_radius (Matcher plugin, projection-guided), then refined again on all
//       matches; accepted with >= min_loop_matches inliers, which also shows the loop is
//       consistent with the candidate's covisible keyframes;
//  3. hands the accepted loop (backend::LoopConstraint in body frames, and the landmark pairs
//     to fuse: each matched keyframe landmark replaced by the candidate side's) to the
//     LoopSink, which corrects the map on the mapping thread (backend::CorrectLoop).
// After an accepted loop no detection runs for min_keyframe_gap keyframes.
//
// Frames: camera 1 of verification is the candidate's camera 0, camera 2 the keyframe's;
// cam1_from_cam2 = S. The loop measurement is match_S_query = body_from_cam * S * cam_from_body.
//
// Threading: Consume runs on the loop-closer thread (or inline in deterministic mode). It reads
// the Map under its read lock, the KeyframeFeatureStore and the recognizer (both thread-safe),
// and uses its own Matcher instance. events() is thread-safe.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "cairn/backend/loop_constraint.h"
#include "cairn/backend/map.h"
#include "cairn/factors/camera_rig.h"
#include "cairn/frontend/geometric_solvers.h"
#include "cairn/frontend/keyframe_consumer.h"
#include "cairn/frontend/keyframe_features.h"
#include "cairn/frontend/matcher.h"
#include "cairn/frontend/place_recognizer.h"

namespace cairn::frontend {

struct LoopClosingOptions {
  bool enabled = true;          // with a place recognizer configured
  int min_keyframe_gap = 10;    // recent keyframes never candidates; pause after a loop (>= 1)
  int min_map_keyframes = 10;   // no detection before the Map holds this many (>= 1)
  int covisibility_weight = 1;  // covisible keyframes (excluded; min_score) share >= this
  double min_shared_words_fraction = 0.8;  // of the best candidate's, in [0, 1]
  int group_size = 10;                     // best covisible keyframes per group (>= 0)
  double group_score_ratio = 0.75;         // in (0, 1]
  int consistent_keyframes = 3;            // consecutive keyframes agreeing (>= 1)
  int max_candidates = 5;                  // verified per keyframe at most (>= 1)
  int min_matches = 20;                    // feature matches with landmarks on both sides
  SimilarityRansacOptions ransac;          // fix_scale is set from the map kind
  TwoViewRefinementOptions refinement;
  float projection_radius = 10.0f;  // pixels at level 0 (times the level scale), > 0
  int projection_keyframes = 10;    // candidate + this many best covisible keyframes (>= 0)
  int min_loop_matches = 40;        // inliers after projection matching and refinement
  double pixel_sigma = 1.0;         // pixels at level 0 (times the level scale), > 0
  // Throws std::invalid_argument naming the bad field ("LoopClosingOptions.<field>").
  void Check() const;
};

// One verified candidate, accepted or rejected (loops.csv).
struct LoopEvent {
  double timestamp = 0.0;        // of the query keyframe (s)
  double match_timestamp = 0.0;  // of the match keyframe (s)
  backend::KeyframeId query = -1;
  backend::KeyframeId match = -1;
  bool accepted = false;
  std::string stage;   // where it ended: "matching", "ransac", "refinement",
                       // "projection", "accepted"
  std::string reason;  // why a rejected candidate failed
  int matches = 0;     // feature matches with landmarks
  int ransac_inliers = 0;
  int loop_matches = 0;          // inliers after projection matching and refinement
  factors::Sim3d match_S_query;  // body frames (accepted and refined candidates)
  double seconds = 0.0;          // verification time
};

// An accepted loop: the measurement and the landmarks to fuse (keep, remove).
struct LoopClosure {
  backend::LoopConstraint constraint;
  std::vector<std::pair<backend::LandmarkId, backend::LandmarkId>> fuse;
  LoopEvent event;
};

// Receives accepted loops (the System: CorrectLoop on the mapping thread).
using LoopSink = std::function<void(LoopClosure)>;

struct LoopCloserSummary {
  int keyframes = 0;  // consumed
  int detected = 0;   // consistent candidates verified
  int accepted = 0;
  int rejected = 0;
};

class LoopCloser final : public KeyframeConsumer {
 public:
  // `fix_scale`: metric map (stereo, RGB-D, inertial): SE(3) loops; false: Sim(3) (mono). The
  // pointers must outlive the LoopCloser; `recognizer`, `store` and `map` are shared with other
  // stages, `matcher` is its own.
  LoopCloser(LoopClosingOptions options, bool fix_scale, const factors::CameraRig& tracking_rig,
             PlaceRecognizer* recognizer, const KeyframeFeatureStore* store,
             const backend::Map* map, std::unique_ptr<Matcher> matcher, LoopSink sink);

  void Consume(backend::KeyframeId id) override;

  std::vector<LoopEvent> events() const;
  LoopCloserSummary summary() const;

  // ---- steps (public for tests) ----
  // Step 1 without the database insert: the consistent candidates for keyframe `id`.
  std::vector<backend::KeyframeId> DetectCandidates(backend::KeyframeId id,
                                                    const PlaceDescription& description);
  // Step 2: verification of `candidate` for keyframe `query`; the closure when accepted.
  std::optional<LoopClosure> Verify(backend::KeyframeId query, backend::KeyframeId candidate,
                                    LoopEvent* event);

 private:
  struct ConsistentGroup {
    std::set<backend::KeyframeId> keyframes;
    int consistency = 0;  // consecutive keyframes it was proposed in
  };
  std::vector<backend::KeyframeId> GroupCandidates(const std::vector<PlaceCandidate>& candidates);
  std::vector<backend::KeyframeId> ConsistentCandidates(
      const std::vector<backend::KeyframeId>& proposals);

  LoopClosingOptions options_;
  bool fix_scale_;
  const factors::CameraRig& rig_;
  PlaceRecognizer* recognizer_;
  const KeyframeFeatureStore* store_;
  const backend::Map* map_;
  std::unique_ptr<Matcher> matcher_;
  LoopSink sink_;

  std::vector<ConsistentGroup> consistent_groups_;
  backend::KeyframeId last_loop_keyframe_ = -1;

  mutable std::mutex mutex_;  // guards events_ and summary_
  std::vector<LoopEvent> events_;
  LoopCloserSummary summary_;
};

}  // namespace cairn::frontend
