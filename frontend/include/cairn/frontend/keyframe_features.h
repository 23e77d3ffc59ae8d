// KeyframeFeatureStore: every feature of every keyframe, for the stages that match against
// keyframes outside the tracker's local window (loop closure, relocalisation, saved maps).
//
// The back-end Map keeps only a keyframe's observations; each observation's feature_index names
// the feature (in the keyframe's camera-0 FeatureSet stored here) that made it, so feature i of
// keyframe k is associated with landmark l exactly when k has an observation of l with
// feature_index == i. The sets are immutable once stored (shared, never copied by readers).
//
// Thread-safe: the mapping thread adds and erases, the loop closer and the tracker read.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <vector>

#include "cairn/backend/map.h"
#include "cairn/frontend/features.h"

namespace cairn::frontend {

class KeyframeFeatureStore {
 public:
  // Stores (or replaces) the features of keyframe `id`; a null set is ignored.
  void Add(backend::KeyframeId id, std::shared_ptr<const FeatureSet> features) {
    if (!features) return;
    std::lock_guard<std::mutex> lock(mutex_);
    sets_[id] = std::move(features);
  }
  void Erase(backend::KeyframeId id) {
    std::lock_guard<std::mutex> lock(mutex_);
    sets_.erase(id);
  }
  // Null when keyframe `id` has no stored features.
  std::shared_ptr<const FeatureSet> Find(backend::KeyframeId id) const {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = sets_.find(id);
    return it == sets_.end() ? nullptr : it->second;
  }
  int size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return static_cast<int>(sets_.size());
  }

 private:
  mutable std::mutex mutex_;
  std::map<backend::KeyframeId, std::shared_ptr<const FeatureSet>> sets_;
};

// The landmark of each feature of keyframe `keyframe` (-1 where none), from its observations in
// camera `camera` that carry a feature_index; `num_features` is the size of its feature set.
// The caller holds the Map's read lock.
std::vector<backend::LandmarkId> FeatureLandmarks(const backend::Map& map,
                                                  backend::KeyframeId keyframe, int num_features,
                                                  int camera = 0);

}  // namespace cairn::frontend
