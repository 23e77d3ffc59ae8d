// Map: the keyframes, landmarks and observations of the back-end, with the covisibility graph and
// the spanning tree kept up to date incrementally.
//
// Entities
//  - Keyframe: id, timestamp (s), the state world_from_body stored as the Ceres parameter block
//    [qx qy qz qw tx ty tz] (SE3Manifold), velocity in the world frame (m/s), biases
//    [b_g (rad/s); b_a (m/s^2)], its observations (all cameras of the rig) and optionally the IMU
//    preintegration from the PREVIOUS keyframe (the one inserted before it).
//  - Landmark: id and either a Euclidean point_in_world (m) or an inverse depth rho (1/m) along a
//    unit bearing of a host keyframe's camera: p_host_cam = bearing / rho, point_in_world =
//    world_from_host_body * body_from_host_cam * p_host_cam. point_in_world is kept
//    up to date for both parameterisations (SetLandmarkInverseDepth / a host pose change refresh
//    it), so readers can always use it. A landmark lists its observations as (keyframe, camera).
//  - Observation: (keyframe id, camera index, landmark id), the pixel uv (origin at the centre of
//    the top-left pixel, camera.h), optionally the right image's pixel of a stereo pair (with the
//    right camera's index) or a measured depth (m), and the pixel sigma (and depth sigma).
//    At most one observation per (keyframe, camera, landmark).
//
// Covisibility: the weight of keyframes (a, b), a != b, is the number of landmarks both observe (in
// any camera). It is updated on every add/remove/merge, never recomputed from scratch (Check()
// does recompute it, to verify). BestCovisible(id, n, min_weight) lists the n heaviest
// neighbours with weight >= min_weight, heaviest first (ties: larger id first).
//
// Spanning tree: every keyframe but the one with the smallest id has a parent with a SMALLER id
// ("earlier": ids are assigned in insertion order by the tracker). A new keyframe's parent is the
// earlier keyframe it shares most landmarks with (ties: larger id), or, when it shares none, the
// largest earlier id, so the tree stays connected. Parents are chosen at insertion (ORB-SLAM) and
// changed only when the parent is removed: each child is then re-parented by the same rule, among
// the remaining keyframes. Adding an earlier keyframe later (a smaller id than existing ones) is
// allowed; it becomes the parent of nothing until a removal re-parents.
//
// Errors: invalid arguments (unknown or duplicate ids, a camera index < 0, non-finite values, a
// duplicate observation) throw std::invalid_argument whose message names the ids; the Map is left
// unchanged. Check() throws std::logic_error describing the first broken invariant.
//
// THREADING CONTRACT (real-time mode: the tracker reads while the smoother writes)
//  The Map's methods do not lock: a Map is a plain value (copyable; a copy is a snapshot). Sharing
//  one Map between threads goes through mutex(), a std::shared_mutex:
//   - readers (the tracker, viewers) hold ReadLock() (std::shared_lock) for every access, and
//     keep it only while reading, or copy what they need (Snapshot(), or a whole copy) and
//     release it; references and pointers obtained under a lock are invalid once it is released;
//   - writers (the smoother, the loop closer) hold WriteLock() (std::unique_lock) for every
//     modification. backend::Smoother takes a read lock to copy its window's state out, optimises
//     the copy without any lock, and takes the write lock only to insert keyframes and to write the
//     results back, so readers are blocked for a few microseconds per keyframe, not per solve;
//   - there is one writer at a time by construction of the lock; the lock is not recursive.
//  Map itself never spawns threads. The lock is not copied with the Map (a copy has a fresh one).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <shared_mutex>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "cairn/factors/imu_preintegration.h"
#include "cairn/factors/se3.h"
#include "cairn/factors/visual_measurement.h"

namespace cairn::backend {

using KeyframeId = std::int64_t;
using LandmarkId = std::int64_t;

// One visual measurement (factors/visual_measurement.h) of landmark landmark_id by a camera of
// keyframe keyframe_id.
struct Observation : factors::VisualMeasurement {
  KeyframeId keyframe_id = -1;
  LandmarkId landmark_id = -1;
  // The feature of the keyframe's camera_index feature set that made it (the front-end's
  // keyframe features: loop closure and relocalisation match through it); -1 when unknown.
  int feature_index = -1;
};

struct Keyframe {
  KeyframeId id = -1;
  double timestamp = 0.0;  // seconds
  // world_from_body, [qx qy qz qw tx ty tz] (SE3Manifold layout).
  std::array<double, 7> world_from_body = {0, 0, 0, 1, 0, 0, 0};
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // world frame, m/s
  // [b_g; b_a] (rad/s; m/s^2), the layout of factors::ImuCostFunction's bias blocks.
  Eigen::Matrix<double, 6, 1> bias = Eigen::Matrix<double, 6, 1>::Zero();
  std::vector<Observation> observations;
  // Preintegrated IMU from the previous keyframe to this one (null without an IMU).
  std::shared_ptr<const factors::ImuPreintegration> preintegration;

  factors::SE3d WorldFromBody() const { return factors::SE3d::FromData(world_from_body.data()); }
  void SetWorldFromBody(const factors::SE3d& T) { T.ToData(world_from_body.data()); }
  // The observation of `landmark` in `camera`, or null.
  const Observation* FindObservation(int camera, LandmarkId landmark) const;
};

enum class LandmarkParameterization { kWorldPoint, kInverseDepth };
const char* ToString(LandmarkParameterization p);

struct ObservationRef {
  KeyframeId keyframe_id = -1;
  int camera_index = 0;
  bool operator==(const ObservationRef& o) const {
    return keyframe_id == o.keyframe_id && camera_index == o.camera_index;
  }
};

struct Landmark {
  LandmarkId id = -1;
  LandmarkParameterization parameterization = LandmarkParameterization::kWorldPoint;
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();  // m (kept valid for both kinds)
  // kInverseDepth only: p_host_cam = bearing_in_host_cam / inverse_depth.
  KeyframeId host_keyframe_id = -1;
  int host_camera_index = 0;
  factors::SE3d body_from_host_cam;  // the host camera's extrinsics (copied from the rig)
  Eigen::Vector3d bearing_in_host_cam = Eigen::Vector3d::UnitZ();  // unit
  double inverse_depth = 1.0;                                      // 1/m
  // Filled by the Map; must be empty when the landmark is added.
  std::vector<ObservationRef> observations;
};

// Landmark upkeep of one keyframe update (the front-end LocalMapper's), for
// Map::ApplyLandmarkUpdate.
struct LandmarkUpdate {
  std::vector<LandmarkId> removed;  // culled landmarks (those not in the Map are skipped)
  std::vector<Landmark> added;      // new landmarks, without observations
};

class Map {
 public:
  // ---- Threading (see the header comment) ----
  std::shared_mutex& mutex() const { return mutex_.mutex; }
  std::shared_lock<std::shared_mutex> ReadLock() const {
    return std::shared_lock<std::shared_mutex>(mutex_.mutex);
  }
  std::unique_lock<std::shared_mutex> WriteLock() const {
    return std::unique_lock<std::shared_mutex>(mutex_.mutex);
  }

  // ---- Keyframes ----
  // Adds a keyframe and its observations (every observed landmark must exist; keyframe.id unused;
  // observations' keyframe_id must equal keyframe.id). Sets its spanning-tree parent. The camera
  // indices are not checked against a rig here (the smoother does).
  void AddKeyframe(Keyframe keyframe);
  // Removes a keyframe and its observations; landmarks left with no observation are removed,
  // inverse-depth landmarks hosted by it become world points; its children are re-parented.
  void RemoveKeyframe(KeyframeId id);
  bool HasKeyframe(KeyframeId id) const { return keyframes_.count(id) > 0; }
  // Throws std::invalid_argument naming the id when unknown.
  const Keyframe& keyframe(KeyframeId id) const;
  // Sets the state (refreshes point_in_world of the inverse-depth landmarks it hosts).
  void SetKeyframePose(KeyframeId id, const factors::SE3d& world_from_body);
  void SetKeyframeVelocityAndBias(KeyframeId id, const Eigen::Vector3d& velocity,
                                  const Eigen::Matrix<double, 6, 1>& bias);
  // Replaces the preintegration from the previous keyframe (e.g. re-integrated at a new bias).
  void SetKeyframePreintegration(KeyframeId id,
                                 std::shared_ptr<const factors::ImuPreintegration> preintegration);
  std::vector<KeyframeId> KeyframeIds() const;  // increasing
  int num_keyframes() const { return static_cast<int>(keyframes_.size()); }

  // ---- Landmarks ----
  // Adds a landmark without observations (landmark.observations must be empty). An inverse-depth
  // landmark needs an existing host keyframe, a finite non-zero bearing (normalised here) and a
  // finite inverse depth > 0; point_in_world is computed from them.
  void AddLandmark(Landmark landmark);
  // Removes a landmark and all its observations.
  void RemoveLandmark(LandmarkId id);
  bool HasLandmark(LandmarkId id) const { return landmarks_.count(id) > 0; }
  const Landmark& landmark(LandmarkId id) const;
  void SetLandmarkPoint(LandmarkId id, const Eigen::Vector3d& point_in_world);  // any kind
  // kInverseDepth only (refreshes point_in_world).
  void SetLandmarkInverseDepth(LandmarkId id, double inverse_depth);
  std::vector<LandmarkId> LandmarkIds() const;  // increasing
  int num_landmarks() const { return static_cast<int>(landmarks_.size()); }

  // ---- Observations ----
  void AddObservation(const Observation& observation);
  void RemoveObservation(KeyframeId keyframe, int camera, LandmarkId landmark);
  int num_observations() const { return num_observations_; }

  // Duplicate fusion: moves every observation of `remove` to `keep` and removes `remove`. Where a
  // (keyframe, camera) observes both, the observation of `keep` is kept and that of `remove`
  // dropped. Throws when either is unknown or keep == remove.
  void MergeLandmarks(LandmarkId keep, LandmarkId remove);

  // ---- Keyframe updates (the front-end LocalMapper's upkeep; the caller holds WriteLock()) ----
  // Removes update.removed (skipping unknown ids), then adds update.added.
  void ApplyLandmarkUpdate(LandmarkUpdate update);
  // Keeps the observations of `keyframe` (not yet in the Map) whose landmark is in the Map, the
  // first one per landmark (any camera); read-only on the Map.
  void KeepKnownUniqueObservations(Keyframe* keyframe) const;
  // Adds each observation whose keyframe and landmark exist and that the keyframe does not have
  // yet (same camera and landmark); returns how many were added.
  int AddMissingObservations(const std::vector<Observation>& observations);

  // ---- Covisibility ----
  int CovisibilityWeight(KeyframeId a, KeyframeId b) const;  // 0 when not covisible
  // (id, weight) of every neighbour with weight >= min_weight, heaviest first.
  std::vector<std::pair<KeyframeId, int>> Covisible(KeyframeId id, int min_weight = 1) const;
  std::vector<KeyframeId> BestCovisible(KeyframeId id, int n, int min_weight = 1) const;

  // ---- Spanning tree ----
  KeyframeId Parent(KeyframeId id) const;  // -1 for the root
  std::vector<KeyframeId> Children(KeyframeId id) const;

  // A copy holding `keyframe_ids` and the landmarks they observe, with the observations between
  // them (for a tracker's local map). Covisibility and tree are those of the sub-map.
  Map Snapshot(const std::vector<KeyframeId>& keyframe_ids) const;

  // Verifies every invariant (cross references, counts, covisibility recomputed from scratch,
  // tree parents earlier and existing); throws std::logic_error naming the first broken one.
  void Check() const;

 private:
  struct MutexHolder {
    MutexHolder() = default;
    MutexHolder(const MutexHolder&) {}
    MutexHolder& operator=(const MutexHolder&) { return *this; }
    mutable std::shared_mutex mutex;
  };

  Keyframe& MutableKeyframe(KeyframeId id);
  Landmark& MutableLandmark(LandmarkId id);
  void ValidateObservation(const Observation& o) const;
  // Number of observations of `landmark` by `keyframe` (any camera).
  int CountObservations(const Landmark& landmark, KeyframeId keyframe) const;
  void AddCovisibility(KeyframeId a, KeyframeId b, int delta);
  void InsertObservation(const Observation& o);  // no validation
  void EraseObservation(KeyframeId keyframe, int camera, LandmarkId landmark);
  KeyframeId ChooseParent(KeyframeId id, KeyframeId excluded) const;
  void RefreshHostedLandmarks(KeyframeId host);
  void Unhost(const Landmark& landmark);  // drops an inverse-depth landmark from hosted_
  void EraseLandmark(LandmarkId id);      // from landmarks_ and hosted_ (observations gone)
  Eigen::Vector3d InverseDepthPoint(const Landmark& l) const;

  std::map<KeyframeId, Keyframe> keyframes_;
  std::map<LandmarkId, Landmark> landmarks_;
  std::map<KeyframeId, std::map<KeyframeId, int>> covisibility_;
  std::map<KeyframeId, KeyframeId> parent_;  // root maps to -1
  // Host keyframe -> its inverse-depth landmarks (so that a pose change refreshes only those).
  std::map<KeyframeId, std::set<LandmarkId>> hosted_;
  int num_observations_ = 0;
  MutexHolder mutex_;
};

}  // namespace cairn::backend
