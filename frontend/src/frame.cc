#include "cairn/frontend/frame.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace cairn::frontend {

const char* ToString(SensorMode mode) {
  switch (mode) {
    case SensorMode::kMono:
      return "mono";
    case SensorMode::kStereo:
      return "stereo";
    case SensorMode::kRgbd:
      return "rgbd";
  }
  return "unknown";
}

SensorMode SensorModeFromString(const std::string& name) {
  if (name == "mono") return SensorMode::kMono;
  if (name == "stereo") return SensorMode::kStereo;
  if (name == "rgbd") return SensorMode::kRgbd;
  throw std::invalid_argument("unknown sensor mode '" + name + "' (known: mono, stereo, rgbd)");
}

const char* ToString(TrackingState state) {
  switch (state) {
    case TrackingState::kNotInitialized:
      return "not_initialized";
    case TrackingState::kOk:
      return "ok";
    case TrackingState::kLost:
      return "lost";
  }
  return "unknown";
}

int Frame::NumTracked() const {
  int n = 0;
  for (std::size_t i = 0; i < landmarks.size(); ++i) {
    if (landmarks[i] >= 0 && !outliers[i]) ++n;
  }
  return n;
}

void Frame::ResetAssociations() {
  const int n = num_features();
  right_u.assign(n, -1.0f);
  depth.assign(n, -1.0f);
  landmarks.assign(n, -1);
  outliers.assign(n, false);
}

void Frame::ClearLandmarks() {
  landmarks.assign(num_features(), -1);
  outliers.assign(num_features(), false);
}

FeatureSet FeatureSubset(const FeatureSet& set, const std::vector<int>& indices) {
  FeatureSet out;
  out.metric = set.metric;
  out.descriptor_type = set.descriptor_type;
  out.has_orientation = set.has_orientation;
  out.image_size = set.image_size;
  out.level_scales = set.level_scales;
  out.keypoints.reserve(indices.size());
  out.descriptors.create(static_cast<int>(indices.size()), set.descriptors.cols,
                         set.descriptors.type());
  for (int k = 0; k < static_cast<int>(indices.size()); ++k) {
    out.keypoints.push_back(set.keypoints[indices[k]]);
    set.descriptors.row(indices[k]).copyTo(out.descriptors.row(k));
  }
  return out;
}

float LevelScale(const FeatureSet& set, int octave) {
  if (set.level_scales.empty()) return 1.0f;
  octave = std::clamp(octave, 0, static_cast<int>(set.level_scales.size()) - 1);
  return set.level_scales[octave];
}

}  // namespace cairn::frontend
