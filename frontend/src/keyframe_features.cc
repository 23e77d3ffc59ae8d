#include "cairn/frontend/keyframe_features.h"

namespace cairn::frontend {

std::vector<backend::LandmarkId> FeatureLandmarks(const backend::Map& map,
                                                  backend::KeyframeId keyframe, int num_features,
                                                  int camera) {
  std::vector<backend::LandmarkId> out(num_features, -1);
  for (const backend::Observation& o : map.keyframe(keyframe).observations) {
    if (o.camera_index == camera && o.feature_index >= 0 && o.feature_index < num_features) {
      out[o.feature_index] = o.landmark_id;
    }
  }
  return out;
}

}  // namespace cairn::frontend
