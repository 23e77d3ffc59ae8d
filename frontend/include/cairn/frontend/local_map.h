// LocalMap: the tracker's working copy of the map near the camera, shared by the rooms of the
// tracking thread (Tracker, MapBootstrapper, LocalMapper::InsertKeyframe) and refreshed from the
// back-end Map (SyncFromMap) after each window optimisation.
//
//  - landmarks: points in the world frame (m) with what projection matching needs (a descriptor,
//    the octave and orientation at creation, the distance from the creating camera) and ORB-SLAM's
//    counters: `visible` (frames where the point was predicted in view), `found` (frames where it
//    was matched and kept by pose optimisation), keyframe observations;
//  - keyframes: the last `local_keyframes` keyframes, oldest first, with their frames
//    (features and associations, no images);
//  - archive: landmarks that left the local window but are still in the back-end Map, for map
//    reuse (RevivableLandmarks / Revive).
// Ids of new keyframes and landmarks are handed out here, increasing from 0.
//
// Not thread-safe: one thread (the tracking thread) owns it.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/backend/map.h"
#include "cairn/frontend/frame.h"

namespace cairn::frontend {

struct LocalLandmark {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // world frame (m)
  cv::Mat descriptor;                               // one row
  int octave = 0;
  float angle = 0.0f;
  double creation_distance = 1.0;  // from the creating camera (m)
  backend::KeyframeId created_by = -1;
  int created_at_keyframe_count = 0;  // LocalMap::keyframe_count() when created
  int visible = 1;
  int found = 1;
  int keyframe_observations = 1;
  backend::KeyframeId last_keyframe = -1;
  bool revived = false;  // brought back from the archive: forgotten again, never culled
  // The dynamic filter saw its feature move (Tracker, docs/dynamic.md): culled at the next
  // keyframe whatever its age, and never tracked again.
  bool seen_moving = false;
};

struct LocalKeyframe {
  backend::KeyframeId id = -1;
  factors::SE3d world_from_body;
  Frame frame;  // features and associations (images dropped)
  int tracked = 0;
};

class LocalMap {
 public:
  using LandmarkTable = std::map<backend::LandmarkId, std::unique_ptr<LocalLandmark>>;

  // ---- landmarks ----
  LandmarkTable& landmarks() { return landmarks_; }
  const LandmarkTable& landmarks() const { return landmarks_; }
  // Null when `id` is not in the local map.
  LocalLandmark* FindLandmark(backend::LandmarkId id);
  const LocalLandmark* FindLandmark(backend::LandmarkId id) const;
  void AddLandmark(backend::LandmarkId id, std::unique_ptr<LocalLandmark> landmark);
  int num_landmarks() const { return static_cast<int>(landmarks_.size()); }
  // Ids of the local landmarks, increasing, except those seen moving (LocalLandmark::seen_moving).
  std::vector<backend::LandmarkId> LandmarkIds() const;

  // ---- archive (map reuse) ----
  // Moves `id` from the local map to the archive (archive = true) or drops it.
  LandmarkTable::iterator Forget(LandmarkTable::iterator it, bool archive);
  bool archive_empty() const { return archived_.empty(); }
  // Brings archived landmark `id` back with the back-end's `point`; `last_keyframe` becomes its
  // last keyframe. Without a point (gone from the Map) it is dropped from the archive.
  void Revive(backend::LandmarkId id, const Eigen::Vector3d* point,
              backend::KeyframeId last_keyframe);
  bool IsArchived(backend::LandmarkId id) const { return archived_.count(id) > 0; }

  // ---- keyframes ----
  // Adds a keyframe as the newest; the oldest leave while more than `max_keyframes` remain.
  void AddKeyframe(std::unique_ptr<LocalKeyframe> keyframe, int max_keyframes);
  LocalKeyframe* FindKeyframe(backend::KeyframeId id);
  const LocalKeyframe* FindKeyframe(backend::KeyframeId id) const;
  const std::vector<backend::KeyframeId>& keyframe_order() const { return keyframe_order_; }
  // The newest keyframe, or -1 before the first.
  backend::KeyframeId newest_keyframe() const;
  backend::KeyframeId oldest_keyframe() const;
  int keyframe_count() const { return static_cast<int>(keyframe_order_.size()); }

  // ---- ids ----
  backend::KeyframeId NewKeyframeId() { return next_keyframe_id_++; }
  backend::LandmarkId NewLandmarkId() { return next_landmark_id_++; }

  // Copies the optimised keyframe poses and landmark points from `map` (read lock) and drops the
  // local landmarks the back-end removed (those whose creating keyframe is still in the Map);
  // returns the dropped ids.
  std::vector<backend::LandmarkId> SyncFromMap(const backend::Map& map);
  // Forgets every landmark and keyframe (ids keep increasing).
  void Clear();
  // Relocalisation: every landmark leaves for the archive (archive = true) or is dropped, and
  // every keyframe is dropped (ids keep increasing); the archive stays.
  void ForgetAll(bool archive);

 private:
  LandmarkTable landmarks_;
  LandmarkTable archived_;
  std::map<backend::KeyframeId, std::unique_ptr<LocalKeyframe>> keyframes_;
  std::vector<backend::KeyframeId> keyframe_order_;
  backend::KeyframeId next_keyframe_id_ = 0;
  backend::LandmarkId next_landmark_id_ = 0;
};

}  // namespace cairn::frontend
