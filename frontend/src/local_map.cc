#include "cairn/frontend/local_map.h"

#include <utility>

namespace cairn::frontend {

LocalLandmark* LocalMap::FindLandmark(backend::LandmarkId id) {
  auto it = landmarks_.find(id);
  return it == landmarks_.end() ? nullptr : it->second.get();
}

const LocalLandmark* LocalMap::FindLandmark(backend::LandmarkId id) const {
  auto it = landmarks_.find(id);
  return it == landmarks_.end() ? nullptr : it->second.get();
}

void LocalMap::AddLandmark(backend::LandmarkId id, std::unique_ptr<LocalLandmark> landmark) {
  landmarks_[id] = std::move(landmark);
}

std::vector<backend::LandmarkId> LocalMap::LandmarkIds() const {
  std::vector<backend::LandmarkId> ids;
  ids.reserve(landmarks_.size());
  for (const auto& [id, l] : landmarks_) {
    if (!l->seen_moving) ids.push_back(id);
  }
  return ids;
}

LocalMap::LandmarkTable::iterator LocalMap::Forget(LandmarkTable::iterator it, bool archive) {
  if (archive) archived_[it->first] = std::move(it->second);
  return landmarks_.erase(it);
}

void LocalMap::Revive(backend::LandmarkId id, const Eigen::Vector3d* point,
                      backend::KeyframeId last_keyframe) {
  auto it = archived_.find(id);
  if (it == archived_.end()) return;
  if (point != nullptr) {
    it->second->point = *point;
    it->second->revived = true;
    it->second->last_keyframe = last_keyframe;
    landmarks_[id] = std::move(it->second);
  }
  archived_.erase(it);
}

void LocalMap::AddKeyframe(std::unique_ptr<LocalKeyframe> keyframe, int max_keyframes) {
  const backend::KeyframeId id = keyframe->id;
  keyframes_[id] = std::move(keyframe);
  keyframe_order_.push_back(id);
  while (static_cast<int>(keyframe_order_.size()) > max_keyframes) {
    keyframes_.erase(keyframe_order_.front());
    keyframe_order_.erase(keyframe_order_.begin());
  }
}

LocalKeyframe* LocalMap::FindKeyframe(backend::KeyframeId id) {
  auto it = keyframes_.find(id);
  return it == keyframes_.end() ? nullptr : it->second.get();
}

const LocalKeyframe* LocalMap::FindKeyframe(backend::KeyframeId id) const {
  auto it = keyframes_.find(id);
  return it == keyframes_.end() ? nullptr : it->second.get();
}

backend::KeyframeId LocalMap::newest_keyframe() const {
  return keyframe_order_.empty() ? -1 : keyframe_order_.back();
}

backend::KeyframeId LocalMap::oldest_keyframe() const {
  return keyframe_order_.empty() ? 0 : keyframe_order_.front();
}

std::vector<backend::LandmarkId> LocalMap::SyncFromMap(const backend::Map& map) {
  std::vector<backend::LandmarkId> removed;
  auto lock = map.ReadLock();
  for (auto& [id, kf] : keyframes_) {
    if (map.HasKeyframe(id)) kf->world_from_body = map.keyframe(id).WorldFromBody();
  }
  for (auto& [id, l] : landmarks_) {
    if (map.HasLandmark(id)) {
      l->point = map.landmark(id).point_in_world;
    } else if (map.HasKeyframe(l->created_by)) {
      removed.push_back(id);
    }
  }
  for (backend::LandmarkId id : removed) landmarks_.erase(id);
  return removed;
}

void LocalMap::ForgetAll(bool archive) {
  for (auto it = landmarks_.begin(); it != landmarks_.end();) it = Forget(it, archive);
  keyframes_.clear();
  keyframe_order_.clear();
}

void LocalMap::Clear() {
  landmarks_.clear();
  archived_.clear();
  keyframes_.clear();
  keyframe_order_.clear();
}

}  // namespace cairn::frontend
