#include "cairn/backend/map.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "cairn/core/check.h"
#include "cairn/core/enum_names.h"

namespace cairn::backend {
namespace {

std::string ObsName(KeyframeId k, int c, LandmarkId l) {
  std::ostringstream s;
  s << "observation (keyframe " << k << ", camera " << c << ", landmark " << l << ")";
  return s.str();
}

// Bad input names the Map; a broken invariant is a bug (core/check.h).
template <typename... Parts>
[[noreturn]] void Fail(const Parts&... parts) {
  core::Fail("Map: ", parts...);
}

bool PoseIsFinite(const std::array<double, 7>& x) {
  double q = 0.0;
  for (int i = 0; i < 7; ++i) {
    if (!std::isfinite(x[i])) return false;
    if (i < 4) q += x[i] * x[i];
  }
  return q > 1e-12;
}

}  // namespace

constexpr core::EnumNames<LandmarkParameterization, 2> kParameterizationNames(
    "landmark parameterization", {{{LandmarkParameterization::kWorldPoint, "world_point"},
                                   {LandmarkParameterization::kInverseDepth, "inverse_depth"}}});

const char* ToString(LandmarkParameterization p) { return kParameterizationNames.ToString(p); }

const Observation* Keyframe::FindObservation(int camera, LandmarkId landmark) const {
  for (const Observation& o : observations) {
    if (o.camera_index == camera && o.landmark_id == landmark) return &o;
  }
  return nullptr;
}

// ---- Lookup ----------------------------------------------------------------------------------

const Keyframe& Map::keyframe(KeyframeId id) const {
  const auto it = keyframes_.find(id);
  if (it == keyframes_.end()) Fail("unknown keyframe id " + std::to_string(id));
  return it->second;
}
Keyframe& Map::MutableKeyframe(KeyframeId id) { return const_cast<Keyframe&>(keyframe(id)); }
const Landmark& Map::landmark(LandmarkId id) const {
  const auto it = landmarks_.find(id);
  if (it == landmarks_.end()) Fail("unknown landmark id " + std::to_string(id));
  return it->second;
}
Landmark& Map::MutableLandmark(LandmarkId id) { return const_cast<Landmark&>(landmark(id)); }

std::vector<KeyframeId> Map::KeyframeIds() const {
  std::vector<KeyframeId> ids;
  ids.reserve(keyframes_.size());
  for (const auto& [id, kf] : keyframes_) ids.push_back(id);
  return ids;
}
std::vector<LandmarkId> Map::LandmarkIds() const {
  std::vector<LandmarkId> ids;
  ids.reserve(landmarks_.size());
  for (const auto& [id, l] : landmarks_) ids.push_back(id);
  return ids;
}

int Map::CountObservations(const Landmark& landmark, KeyframeId keyframe) const {
  int n = 0;
  for (const ObservationRef& r : landmark.observations) n += r.keyframe_id == keyframe;
  return n;
}

Eigen::Vector3d Map::InverseDepthPoint(const Landmark& l) const {
  const factors::SE3d world_from_cam =
      keyframe(l.host_keyframe_id).WorldFromBody() * l.body_from_host_cam;
  return world_from_cam * Eigen::Vector3d(l.bearing_in_host_cam / l.inverse_depth);
}

void Map::RefreshHostedLandmarks(KeyframeId host) {
  const auto it = hosted_.find(host);
  if (it == hosted_.end()) return;
  for (LandmarkId id : it->second) {
    Landmark& l = landmarks_.at(id);
    l.point_in_world = InverseDepthPoint(l);
  }
}

void Map::Unhost(const Landmark& l) {
  if (l.parameterization != LandmarkParameterization::kInverseDepth) return;
  const auto it = hosted_.find(l.host_keyframe_id);
  if (it == hosted_.end()) return;
  it->second.erase(l.id);
  if (it->second.empty()) hosted_.erase(it);
}

void Map::EraseLandmark(LandmarkId id) {
  Unhost(landmarks_.at(id));
  landmarks_.erase(id);
}

// ---- Validation ------------------------------------------------------------------------------

void Map::ValidateObservation(const Observation& o) const {
  const std::string name = ObsName(o.keyframe_id, o.camera_index, o.landmark_id);
  o.CheckValues(name);
  if (!HasLandmark(o.landmark_id))
    Fail(name + ": unknown landmark id " + std::to_string(o.landmark_id));
}

// ---- Covisibility bookkeeping ----------------------------------------------------------------

void Map::AddCovisibility(KeyframeId a, KeyframeId b, int delta) {
  for (const auto& [x, y] : {std::pair(a, b), std::pair(b, a)}) {
    auto& row = covisibility_[x];
    const int w = (row[y] += delta);
    if (w == 0) row.erase(y);
  }
}

void Map::InsertObservation(const Observation& o) {
  Landmark& l = landmarks_.at(o.landmark_id);
  if (CountObservations(l, o.keyframe_id) == 0) {
    std::set<KeyframeId> others;
    for (const ObservationRef& r : l.observations) others.insert(r.keyframe_id);
    for (KeyframeId k : others) AddCovisibility(o.keyframe_id, k, +1);
  }
  l.observations.push_back({o.keyframe_id, o.camera_index});
  keyframes_.at(o.keyframe_id).observations.push_back(o);
  ++num_observations_;
}

void Map::EraseObservation(KeyframeId keyframe, int camera, LandmarkId landmark) {
  Landmark& l = landmarks_.at(landmark);
  const auto it =
      std::find(l.observations.begin(), l.observations.end(), ObservationRef{keyframe, camera});
  l.observations.erase(it);
  if (CountObservations(l, keyframe) == 0) {
    std::set<KeyframeId> others;
    for (const ObservationRef& r : l.observations) others.insert(r.keyframe_id);
    for (KeyframeId k : others) AddCovisibility(keyframe, k, -1);
  }
  auto& obs = keyframes_.at(keyframe).observations;
  obs.erase(std::find_if(obs.begin(), obs.end(), [&](const Observation& o) {
    return o.camera_index == camera && o.landmark_id == landmark;
  }));
  --num_observations_;
}

// ---- Keyframes -------------------------------------------------------------------------------

KeyframeId Map::ChooseParent(KeyframeId id, KeyframeId excluded) const {
  KeyframeId best = -1;
  int best_weight = 0;
  const auto row = covisibility_.find(id);
  if (row != covisibility_.end()) {
    for (const auto& [k, w] : row->second) {
      if (k >= id || k == excluded) continue;
      if (w > best_weight || (w == best_weight && k > best)) {
        best = k;
        best_weight = w;
      }
    }
  }
  if (best >= 0) return best;
  // No covisible earlier keyframe: the largest earlier id (the tree stays connected).
  for (auto it = keyframes_.rbegin(); it != keyframes_.rend(); ++it) {
    if (it->first < id && it->first != excluded) return it->first;
  }
  return -1;
}

void Map::AddKeyframe(Keyframe keyframe) {
  const KeyframeId id = keyframe.id;
  const std::string name = "keyframe " + std::to_string(id);
  if (id < 0) Fail(name + ": id must be >= 0");
  if (HasKeyframe(id)) Fail(name + ": duplicate keyframe id");
  if (!std::isfinite(keyframe.timestamp)) Fail(name + ": timestamp is not finite");
  if (!PoseIsFinite(keyframe.world_from_body)) {
    Fail(name + ": world_from_body is not a finite pose with a non-zero quaternion");
  }
  if (!keyframe.velocity.allFinite() || !keyframe.bias.allFinite()) {
    Fail(name + ": velocity or bias is not finite");
  }
  std::set<std::pair<int, LandmarkId>> seen;
  for (const Observation& o : keyframe.observations) {
    if (o.keyframe_id != id) {
      Fail(ObsName(o.keyframe_id, o.camera_index, o.landmark_id) + " listed in " + name);
    }
    ValidateObservation(o);
    if (!seen.insert({o.camera_index, o.landmark_id}).second) {
      Fail(ObsName(id, o.camera_index, o.landmark_id) + ": duplicate");
    }
  }
  // Normalise the quaternion.
  keyframe.SetWorldFromBody(keyframe.WorldFromBody());
  std::vector<Observation> observations = std::move(keyframe.observations);
  keyframe.observations.clear();
  keyframes_.emplace(id, std::move(keyframe));
  covisibility_[id];
  for (const Observation& o : observations) InsertObservation(o);
  parent_[id] = ChooseParent(id, -1);
  // A keyframe older than the current root becomes the new root's parent.
  for (auto& [k, p] : parent_) {
    if (k != id && p < 0 && k > id) p = id;
  }
}

void Map::RemoveKeyframe(KeyframeId id) {
  const Keyframe& kf = keyframe(id);  // throws when unknown
  // Hosted inverse-depth landmarks become world points.
  if (const auto hosted = hosted_.find(id); hosted != hosted_.end()) {
    for (LandmarkId lid : hosted->second) {
      Landmark& l = landmarks_.at(lid);
      l.parameterization = LandmarkParameterization::kWorldPoint;
      l.host_keyframe_id = -1;
    }
    hosted_.erase(hosted);
  }
  const std::vector<Observation> observations = kf.observations;
  std::set<LandmarkId> touched;
  for (const Observation& o : observations) {
    EraseObservation(id, o.camera_index, o.landmark_id);
    touched.insert(o.landmark_id);
  }
  for (LandmarkId l : touched) {
    if (landmarks_.at(l).observations.empty()) EraseLandmark(l);
  }
  const std::vector<KeyframeId> children = Children(id);
  keyframes_.erase(id);
  for (const auto& [k, w] : covisibility_.at(id)) covisibility_.at(k).erase(id);
  covisibility_.erase(id);
  parent_.erase(id);
  for (KeyframeId c : children) parent_[c] = ChooseParent(c, id);
}

void Map::SetKeyframePose(KeyframeId id, const factors::SE3d& world_from_body) {
  Keyframe& kf = MutableKeyframe(id);
  std::array<double, 7> x;
  world_from_body.ToData(x.data());
  if (!PoseIsFinite(x)) Fail("keyframe " + std::to_string(id) + ": pose is not finite");
  kf.SetWorldFromBody(world_from_body);
  RefreshHostedLandmarks(id);
}

void Map::SetKeyframeVelocityAndBias(KeyframeId id, const Eigen::Vector3d& velocity,
                                     const Eigen::Matrix<double, 6, 1>& bias) {
  Keyframe& kf = MutableKeyframe(id);
  if (!velocity.allFinite() || !bias.allFinite()) {
    Fail("keyframe " + std::to_string(id) + ": velocity or bias is not finite");
  }
  kf.velocity = velocity;
  kf.bias = bias;
}

void Map::SetKeyframePreintegration(
    KeyframeId id, std::shared_ptr<const factors::ImuPreintegration> preintegration) {
  MutableKeyframe(id).preintegration = std::move(preintegration);
}

// ---- Landmarks -------------------------------------------------------------------------------

void Map::AddLandmark(Landmark landmark) {
  const std::string name = "landmark " + std::to_string(landmark.id);
  if (landmark.id < 0) Fail(name + ": id must be >= 0");
  if (HasLandmark(landmark.id)) Fail(name + ": duplicate landmark id");
  if (!landmark.observations.empty()) {
    Fail(name + ": observations must be empty (add them with AddObservation/AddKeyframe)");
  }
  if (landmark.parameterization == LandmarkParameterization::kInverseDepth) {
    if (!HasKeyframe(landmark.host_keyframe_id)) {
      Fail(name + ": unknown host keyframe id " + std::to_string(landmark.host_keyframe_id));
    }
    if (landmark.host_camera_index < 0) Fail(name + ": host_camera_index < 0");
    const double n = landmark.bearing_in_host_cam.norm();
    if (!std::isfinite(n) || n == 0.0) Fail(name + ": bearing_in_host_cam must be finite, != 0");
    if (!(landmark.inverse_depth > 0.0) || !std::isfinite(landmark.inverse_depth)) {
      Fail(name + ": inverse_depth must be finite and > 0");
    }
    landmark.bearing_in_host_cam /= n;
    landmark.point_in_world = InverseDepthPoint(landmark);
  } else if (!landmark.point_in_world.allFinite()) {
    Fail(name + ": point_in_world is not finite");
  }
  if (landmark.parameterization == LandmarkParameterization::kInverseDepth) {
    hosted_[landmark.host_keyframe_id].insert(landmark.id);
  }
  landmarks_.emplace(landmark.id, std::move(landmark));
}

void Map::RemoveLandmark(LandmarkId id) {
  const std::vector<ObservationRef> refs = landmark(id).observations;
  for (const ObservationRef& r : refs) EraseObservation(r.keyframe_id, r.camera_index, id);
  EraseLandmark(id);
}

void Map::SetLandmarkPoint(LandmarkId id, const Eigen::Vector3d& point_in_world) {
  Landmark& l = MutableLandmark(id);
  if (!point_in_world.allFinite()) {
    Fail("landmark " + std::to_string(id) + ": point_in_world is not finite");
  }
  if (l.parameterization == LandmarkParameterization::kInverseDepth) {
    const factors::SE3d world_from_cam =
        keyframe(l.host_keyframe_id).WorldFromBody() * l.body_from_host_cam;
    const Eigen::Vector3d p_c = world_from_cam.Inverse() * point_in_world;
    const double d = p_c.norm();
    if (!(p_c.dot(l.bearing_in_host_cam) > 0.0) || d == 0.0) {
      // The point left the host ray's half-space: keep it as a world point.
      Unhost(l);
      l.parameterization = LandmarkParameterization::kWorldPoint;
      l.host_keyframe_id = -1;
    } else {
      l.bearing_in_host_cam = p_c / d;
      l.inverse_depth = 1.0 / d;
    }
  }
  l.point_in_world = point_in_world;
}

void Map::SetLandmarkInverseDepth(LandmarkId id, double inverse_depth) {
  Landmark& l = MutableLandmark(id);
  if (l.parameterization != LandmarkParameterization::kInverseDepth) {
    Fail("landmark " + std::to_string(id) + ": not an inverse-depth landmark");
  }
  if (!(inverse_depth > 0.0) || !std::isfinite(inverse_depth)) {
    Fail("landmark " + std::to_string(id) + ": inverse_depth must be finite and > 0");
  }
  l.inverse_depth = inverse_depth;
  l.point_in_world = InverseDepthPoint(l);
}

// ---- Observations ----------------------------------------------------------------------------

void Map::AddObservation(const Observation& o) {
  const std::string name = ObsName(o.keyframe_id, o.camera_index, o.landmark_id);
  if (!HasKeyframe(o.keyframe_id)) {
    Fail(name + ": unknown keyframe id " + std::to_string(o.keyframe_id));
  }
  ValidateObservation(o);
  if (keyframes_.at(o.keyframe_id).FindObservation(o.camera_index, o.landmark_id) != nullptr) {
    Fail(name + ": duplicate");
  }
  InsertObservation(o);
}

void Map::RemoveObservation(KeyframeId keyframe_id, int camera, LandmarkId landmark_id) {
  const std::string name = ObsName(keyframe_id, camera, landmark_id);
  if (!HasKeyframe(keyframe_id)) Fail(name + ": unknown keyframe id");
  if (!HasLandmark(landmark_id)) Fail(name + ": unknown landmark id");
  if (keyframes_.at(keyframe_id).FindObservation(camera, landmark_id) == nullptr) {
    Fail(name + ": no such observation");
  }
  EraseObservation(keyframe_id, camera, landmark_id);
}

void Map::MergeLandmarks(LandmarkId keep, LandmarkId remove) {
  if (keep == remove) Fail("MergeLandmarks: keep == remove == " + std::to_string(keep));
  landmark(keep);
  const std::vector<ObservationRef> refs = landmark(remove).observations;
  for (const ObservationRef& r : refs) {
    Observation o = *keyframes_.at(r.keyframe_id).FindObservation(r.camera_index, remove);
    EraseObservation(r.keyframe_id, r.camera_index, remove);
    if (keyframes_.at(r.keyframe_id).FindObservation(r.camera_index, keep) == nullptr) {
      o.landmark_id = keep;
      InsertObservation(o);
    }
  }
  EraseLandmark(remove);
}

// ---- Covisibility queries --------------------------------------------------------------------

int Map::CovisibilityWeight(KeyframeId a, KeyframeId b) const {
  keyframe(a);
  keyframe(b);
  const auto& row = covisibility_.at(a);
  const auto it = row.find(b);
  return it == row.end() ? 0 : it->second;
}

std::vector<std::pair<KeyframeId, int>> Map::Covisible(KeyframeId id, int min_weight) const {
  keyframe(id);
  std::vector<std::pair<KeyframeId, int>> out;
  for (const auto& [k, w] : covisibility_.at(id)) {
    if (w >= min_weight) out.emplace_back(k, w);
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first > b.first;
  });
  return out;
}

std::vector<KeyframeId> Map::BestCovisible(KeyframeId id, int n, int min_weight) const {
  if (n < 0) Fail("BestCovisible: n < 0");
  std::vector<KeyframeId> out;
  for (const auto& [k, w] : Covisible(id, min_weight)) {
    if (static_cast<int>(out.size()) >= n) break;
    out.push_back(k);
  }
  return out;
}

KeyframeId Map::Parent(KeyframeId id) const {
  keyframe(id);
  return parent_.at(id);
}

std::vector<KeyframeId> Map::Children(KeyframeId id) const {
  keyframe(id);
  std::vector<KeyframeId> out;
  for (const auto& [k, p] : parent_) {
    if (p == id) out.push_back(k);
  }
  return out;
}

// ---- Snapshot and checks ---------------------------------------------------------------------

Map Map::Snapshot(const std::vector<KeyframeId>& keyframe_ids) const {
  std::vector<KeyframeId> ids = keyframe_ids;
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  std::set<LandmarkId> landmark_ids;
  for (KeyframeId k : ids) {
    for (const Observation& o : keyframe(k).observations) landmark_ids.insert(o.landmark_id);
  }
  const std::set<KeyframeId> id_set(ids.begin(), ids.end());
  Map out;
  for (KeyframeId k : ids) {
    Keyframe kf = keyframes_.at(k);
    kf.observations.clear();
    out.AddKeyframe(std::move(kf));
  }
  for (LandmarkId lid : landmark_ids) {
    Landmark l = landmarks_.at(lid);
    l.observations.clear();
    if (l.parameterization == LandmarkParameterization::kInverseDepth &&
        id_set.count(l.host_keyframe_id) == 0) {
      l.parameterization = LandmarkParameterization::kWorldPoint;
      l.host_keyframe_id = -1;
    }
    if (l.parameterization == LandmarkParameterization::kInverseDepth) {
      out.hosted_[l.host_keyframe_id].insert(lid);
    }
    out.landmarks_.emplace(lid, std::move(l));
  }
  for (KeyframeId k : ids) {
    for (const Observation& o : keyframes_.at(k).observations) out.InsertObservation(o);
  }
  // Parents from the full covisibility of the sub-map.
  for (KeyframeId k : ids) out.parent_[k] = out.ChooseParent(k, -1);
  return out;
}

void Map::Check() const {
  int count = 0;
  std::map<KeyframeId, std::map<KeyframeId, int>> covis;
  for (const auto& [id, kf] : keyframes_) {
    if (kf.id != id)
      core::RequireInvariant(false, "Map: ", "keyframe stored under id " + std::to_string(id));
    covis[id];
    std::set<std::pair<int, LandmarkId>> seen;
    for (const Observation& o : kf.observations) {
      const std::string name = ObsName(o.keyframe_id, o.camera_index, o.landmark_id);
      if (o.keyframe_id != id)
        core::RequireInvariant(false, "Map: ", name + " listed in keyframe " + std::to_string(id));
      if (!seen.insert({o.camera_index, o.landmark_id}).second)
        core::RequireInvariant(false, "Map: ", name + " duplicated");
      const auto l = landmarks_.find(o.landmark_id);
      if (l == landmarks_.end())
        core::RequireInvariant(false, "Map: ", name + ": landmark missing");
      const auto& refs = l->second.observations;
      if (std::count(refs.begin(), refs.end(), ObservationRef{id, o.camera_index}) != 1) {
        core::RequireInvariant(false, "Map: ", name + ": not listed exactly once by its landmark");
      }
      ++count;
    }
  }
  std::size_t hosted = 0;
  for (const auto& [host, ids] : hosted_) hosted += ids.size();
  if (hosted != static_cast<std::size_t>(
                    std::count_if(landmarks_.begin(), landmarks_.end(), [](const auto& entry) {
                      return entry.second.parameterization ==
                             LandmarkParameterization::kInverseDepth;
                    }))) {
    core::RequireInvariant(false, "Map: ", "host index lists removed landmarks");
  }
  int ref_count = 0;
  for (const auto& [lid, l] : landmarks_) {
    if (l.id != lid)
      core::RequireInvariant(false, "Map: ", "landmark stored under id " + std::to_string(lid));
    if (l.parameterization == LandmarkParameterization::kInverseDepth &&
        !HasKeyframe(l.host_keyframe_id)) {
      core::RequireInvariant(
          false, "Map: ", "landmark " + std::to_string(lid) + ": host keyframe missing");
    }
    const bool indexed =
        hosted_.count(l.host_keyframe_id) > 0 && hosted_.at(l.host_keyframe_id).count(lid) > 0;
    if (indexed != (l.parameterization == LandmarkParameterization::kInverseDepth)) {
      core::RequireInvariant(
          false, "Map: ", "landmark " + std::to_string(lid) + ": host index out of date");
    }
    std::set<KeyframeId> observers;
    for (const ObservationRef& r : l.observations) {
      const auto kf = keyframes_.find(r.keyframe_id);
      if (kf == keyframes_.end() || kf->second.FindObservation(r.camera_index, lid) == nullptr) {
        core::RequireInvariant(
            false,
            "Map: ", ObsName(r.keyframe_id, r.camera_index, lid) + ": missing in its keyframe");
      }
      observers.insert(r.keyframe_id);
      ++ref_count;
    }
    for (KeyframeId a : observers) {
      for (KeyframeId b : observers) {
        if (a != b) ++covis[a][b];
      }
    }
  }
  if (count != num_observations_ || ref_count != num_observations_) {
    core::RequireInvariant(false, "Map: ",
                           "observation count " + std::to_string(num_observations_) +
                               " but keyframes hold " + std::to_string(count) + " and landmarks " +
                               std::to_string(ref_count));
  }
  if (covis != covisibility_)
    core::RequireInvariant(false, "Map: ", "covisibility differs from a recomputation");
  if (parent_.size() != keyframes_.size())
    core::RequireInvariant(false, "Map: ", "spanning tree size");
  for (const auto& [k, p] : parent_) {
    if (!HasKeyframe(k))
      core::RequireInvariant(false, "Map: ", "tree holds removed keyframe " + std::to_string(k));
    const bool is_first = k == keyframes_.begin()->first;
    if (is_first != (p < 0)) {
      core::RequireInvariant(
          false,
          "Map: ", "keyframe " + std::to_string(k) + ": only the first keyframe may be the root");
    }
    if (p >= 0 && (!HasKeyframe(p) || p >= k)) {
      core::RequireInvariant(false, "Map: ",
                             "keyframe " + std::to_string(k) + ": parent " + std::to_string(p) +
                                 " missing or not earlier");
    }
  }
}

// ---- Keyframe updates ----------------------------------------------------------------------

void Map::ApplyLandmarkUpdate(LandmarkUpdate update) {
  for (LandmarkId id : update.removed) {
    if (HasLandmark(id)) RemoveLandmark(id);
  }
  for (Landmark& l : update.added) AddLandmark(std::move(l));
}

void Map::KeepKnownUniqueObservations(Keyframe* keyframe) const {
  std::set<LandmarkId> seen;
  std::vector<Observation> kept;
  kept.reserve(keyframe->observations.size());
  for (Observation& o : keyframe->observations) {
    if (HasLandmark(o.landmark_id) && seen.insert(o.landmark_id).second) {
      kept.push_back(std::move(o));
    }
  }
  keyframe->observations = std::move(kept);
}

int Map::AddMissingObservations(const std::vector<Observation>& observations) {
  int added = 0;
  for (const Observation& o : observations) {
    if (!HasKeyframe(o.keyframe_id) || !HasLandmark(o.landmark_id)) continue;
    if (keyframe(o.keyframe_id).FindObservation(o.camera_index, o.landmark_id)) continue;
    AddObservation(o);
    ++added;
  }
  return added;
}

}  // namespace cairn::backend
