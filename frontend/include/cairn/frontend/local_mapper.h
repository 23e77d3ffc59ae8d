// LocalMapper: the room that turns a keyframe decision into map content (after ORB-SLAM's
// LocalMapping, with the point creation of its Tracking::CreateNewKeyFrame).
//
// It has two halves that touch disjoint state, one per thread:
//
// InsertKeyframe(frame, local_map) -- on the TRACKING thread, right when the Tracker decides on a
// keyframe, because the next frame tracks the new landmarks:
//  1. observations: one per tracked landmark of the frame (the first feature per landmark);
//     stereo observations carry u_right (right camera index 1), RGB-D ones the depth with sigma
//     depth_sigma_factor * z^2 (m); pixel sigma = pixel_sigma * the keypoint's level scale;
//  2. new landmarks: stereo / RGB-D: the unassociated features with a depth <= max depth
//     (max_depth_baselines * baseline for stereo, max_depth for RGB-D), closest first, at most
//     max_new_landmarks, at p_world = world_from_cam * (z * [x/z, y/z, 1]) from the unprojected
//     bearing; mono: the free features of the keyframe matched (plugin Matcher, unguided) with the
//     free features of each of the last triangulation_keyframes keyframes, newest first,
//     triangulated (TriangulateDlt) when the parallax exceeds min_parallax_degrees, both depths
//     are positive and both reprojection errors pass chi2(2, 0.95) = 5.991 (sigma^2 units);
//  3. the keyframe joins the local map (the oldest leaves beyond local_keyframes);
//  4. landmark culling (ORB-SLAM's MapPointCulling): a landmark created >= 2 local-window
//     keyframes ago that was found in fewer than min_found_ratio of the frames where it was
//     predicted visible, or that has fewer than 2 keyframe observations, leaves the local map and
//     is listed for removal from the back-end Map; one out of the local window is archived for
//     map reuse (map_reuse_keyframes > 0). Known limitation, kept from the tracker so the
//     figures do not move: the age counts keyframes of the LOCAL window, which stops growing at
//     local_keyframes, so once the window is full a new landmark's age stays < 2 and these two
//     rules no longer fire (only the smoother's outlier rejection removes landmarks then).
// It returns a KeyframeUpdate: the keyframe(s) with observations and the Map upkeep.
//
// Process(update) -- on the MAPPING thread (real-time mode) or inline (deterministic mode):
//  1. Map upkeep under the Map's write lock: culled landmarks removed, new ones added
//     (backend::Map::ApplyLandmarkUpdate);
//  2. per keyframe, oldest first: the observations of landmarks no longer in the Map and repeats
//     of a landmark are dropped (Map::KeepKnownUniqueObservations); the earlier keyframes'
//     observations of new landmarks (mono triangulation) are added before the last keyframe
//     (Map::AddMissingObservations); the KeyframeOptimizer inserts the keyframe and optimises
//     the window around it (System: backend::Smoother);
//  3. redundant keyframe culling (cull_redundant_keyframes, ORB-SLAM's KeyFrameCulling): a
//     keyframe covisible with the new one that has left the optimised window, is not the first
//     keyframe, and whose landmarks are >= redundant_keyframe_ratio (90 %) observed by
//     >= redundant_keyframe_observers (3) OTHER keyframes at the same or a finer scale
//     (observation sigma <= 1.2 x its own, i.e. at most one ORB pyramid level coarser), is
//     removed from the Map (Map::RemoveKeyframe: its observations go, landmarks left without
//     any too, its children are re-parented). Its pose relative to its spanning-tree parent is
//     reported so trajectories expressed relative to it stay valid.
//
// Threading: InsertKeyframe reads and writes only the LocalMap and the Matcher (tracking thread);
// Process only the back-end Map and the optimizer (one mapping thread). Both read the const
// options and rig.
#pragma once

#include <memory>
#include <set>
#include <vector>

#include "cairn/backend/map.h"
#include "cairn/factors/camera_rig.h"
#include "cairn/frontend/frame.h"
#include "cairn/frontend/local_map.h"
#include "cairn/frontend/matcher.h"

namespace cairn::frontend {

struct LocalMapperOptions {
  SensorMode mode = SensorMode::kStereo;
  double pixel_sigma = 1.0;           // pixels at level 0 (times the level scale), > 0
  double max_depth_baselines = 40.0;  // stereo: new landmarks up to this many baselines, > 0
  double max_depth = 6.0;             // RGB-D: new landmarks up to this depth (m), > 0
  double depth_sigma_factor = 0.01;   // RGB-D depth sigma = factor * z^2 (m), > 0
  int max_new_landmarks = 300;        // per keyframe (>= 1)
  double min_parallax_degrees = 1.0;  // mono triangulation, > 0
  int triangulation_keyframes = 3;    // mono: partner keyframes, newest first (>= 1)
  int local_keyframes = 8;            // keyframes of the local map (>= 1)
  double min_found_ratio = 0.25;      // landmark culling, in [0, 1]
  bool archive_landmarks = true;      // keep landmarks leaving the window for map reuse
  // Redundant keyframe culling (Process step 3). Off by default: see docs/pipeline.md for the
  // figures with it on.
  bool cull_redundant_keyframes = false;
  double redundant_keyframe_ratio = 0.9;  // in (0, 1]
  int redundant_keyframe_observers = 3;   // other keyframes (>= 1)
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

// What the back-end receives for one keyframe decision.
struct KeyframeUpdate {
  // The keyframes to insert, oldest first, each with its observations (two at mono
  // initialisation, otherwise one).
  std::vector<backend::Keyframe> keyframes;
  // Culled landmarks to remove and new landmarks to add before the keyframes are inserted.
  backend::LandmarkUpdate landmarks;
  // Observations of new landmarks by EARLIER keyframes (mono triangulation), added before the
  // last keyframe is inserted.
  std::vector<backend::Observation> earlier_observations;
  // The camera-0 features of each keyframe (parallel to `keyframes`), for the
  // KeyframeFeatureStore (keyframe_features.h) of the later stages.
  std::vector<std::shared_ptr<const FeatureSet>> features;
};

// The result of one keyframe insertion into the back-end window.
struct KeyframeOptimizerSummary {
  backend::KeyframeId keyframe_id = -1;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int outliers_removed = 0;  // observations rejected (and removed from the Map)
  // Keyframes that left the optimised window in this update (never optimised again).
  std::vector<backend::KeyframeId> left_window;
  double seconds = 0.0;
};

// The window optimisation behind the LocalMapper (implemented by the System with
// backend::Smoother, so the front-end does not depend on the solvers).
class KeyframeOptimizer {
 public:
  virtual ~KeyframeOptimizer() = default;
  // Inserts `keyframe` (its observations reference landmarks of the Map) into the Map and
  // optimises the window around it. Throws on bad input or a solver failure.
  virtual KeyframeOptimizerSummary InsertAndOptimize(backend::Keyframe keyframe) = 0;
};

// A keyframe removed by redundant keyframe culling.
struct RemovedKeyframe {
  backend::KeyframeId id = -1;
  backend::KeyframeId parent = -1;    // its spanning-tree parent when it was removed
  factors::SE3d parent_from_removed;  // body frames, at removal
};

struct LocalMapperSummary {
  std::vector<KeyframeOptimizerSummary> optimizations;  // one per inserted keyframe, in order
  std::vector<RemovedKeyframe> removed_keyframes;
  // The keyframes inserted by this update, in order.
  std::vector<backend::KeyframeId> KeyframeIds() const;
};

// The tracking-thread result of InsertKeyframe.
struct InsertedKeyframe {
  backend::KeyframeId id = -1;
  KeyframeUpdate update;
  // Features of the frame tracked as landmarks once the keyframe is made (new ones included),
  // for the keyframe decision's tracked-ratio test.
  int tracked = 0;
};

class LocalMapper {
 public:
  // `rig`: the tracking rig (camera 0 tracks; stereo: the rectified pair, baseline `baseline`);
  // `matcher`: mono triangulation (not owned; may be null outside mono). Calls options.Check().
  LocalMapper(LocalMapperOptions options, const factors::CameraRig& rig, double baseline,
              Matcher* matcher);

  // Where Process writes (not owned; both must outlive the LocalMapper's use).
  void SetBackend(backend::Map* map, KeyframeOptimizer* optimizer);

  // Tracking thread (see the header comment). `frame` must have a pose and (stereo) completed
  // matching; its landmark associations are updated (new landmarks set, culled ones cleared).
  InsertedKeyframe InsertKeyframe(Frame* frame, LocalMap* local_map) const;

  // Mapping thread (see the header comment). Throws std::logic_error without a backend.
  LocalMapperSummary Process(KeyframeUpdate update);

  // Step 3 of Process without removing anything: the keyframes among `candidates` that the rule
  // finds redundant in `map` (the caller holds a lock or is the only writer).
  std::vector<backend::KeyframeId> FindRedundantKeyframes(
      const backend::Map& map, const std::vector<backend::KeyframeId>& candidates) const;

  const LocalMapperOptions& options() const { return options_; }

 private:
  struct KeyframeContext;

  void AddTrackedObservations(const KeyframeContext& c, Frame* frame, LocalMap* local_map,
                              backend::Keyframe* kf, int* tracked) const;
  void CreateDepthLandmarks(const KeyframeContext& c, Frame* frame, LocalMap* local_map,
                            KeyframeUpdate* update) const;
  void TriangulateMono(const KeyframeContext& c, Frame* frame, LocalMap* local_map,
                       KeyframeUpdate* update) const;
  int TriangulateWith(const KeyframeContext& c, LocalKeyframe* partner, int budget, Frame* frame,
                      LocalMap* local_map, KeyframeUpdate* update) const;
  backend::LandmarkId AddLandmark(const KeyframeContext& c, int feature,
                                  const Eigen::Vector3d& point, Frame* frame, LocalMap* local_map,
                                  KeyframeUpdate* update) const;
  backend::Observation MakeObservation(const KeyframeContext& c, const Frame& frame, int feature,
                                       backend::LandmarkId landmark) const;
  std::vector<backend::LandmarkId> CullLandmarks(LocalMap* local_map) const;
  void DropCulled(const std::vector<backend::LandmarkId>& culled, backend::Keyframe* kf,
                  Frame* frame, LocalKeyframe* local_kf) const;
  void InsertIntoBackend(KeyframeUpdate update, LocalMapperSummary* summary);
  void CullRedundantKeyframes(backend::KeyframeId newest, LocalMapperSummary* summary);

  LocalMapperOptions options_;
  factors::CameraRig rig_;
  double baseline_ = 0.0;
  Matcher* matcher_ = nullptr;
  backend::Map* map_ = nullptr;
  KeyframeOptimizer* optimizer_ = nullptr;
  // Process: keyframes that left the optimised window (candidates for culling).
  std::set<backend::KeyframeId> outside_window_;
};

}  // namespace cairn::frontend
