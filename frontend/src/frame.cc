#include "cairn/frontend/frame.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "cairn/core/enum_names.h"

namespace cairn::frontend {

namespace {

constexpr core::EnumNames<SensorMode, 3> kSensorModeNames(
    "sensor mode",
    {{{SensorMode::kMono, "mono"}, {SensorMode::kStereo, "stereo"}, {SensorMode::kRgbd, "rgbd"}}});
constexpr core::EnumNames<TrackingState, 4> kTrackingStateNames(
    "tracking state", {{{TrackingState::kNotInitialized, "not_initialized"},
                        {TrackingState::kOk, "ok"},
                        {TrackingState::kLost, "lost"},
                        {TrackingState::kInertialOnly, "inertial_only"}}});

}  // namespace

const char* ToString(SensorMode mode) { return kSensorModeNames.ToString(mode); }
SensorMode SensorModeFromString(const std::string& name) {
  return kSensorModeNames.FromString(name);
}
const char* ToString(TrackingState state) { return kTrackingStateNames.ToString(state); }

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

factors::VisualMeasurement FeatureMeasurement(const Frame& frame, int i, SensorMode mode,
                                              double pixel_sigma, double depth_sigma_factor) {
  const Keypoint& kp = frame.features[0].keypoints[i];
  factors::VisualMeasurement m;
  m.camera_index = 0;
  m.uv = Eigen::Vector2d(kp.x, kp.y);
  m.sigma = pixel_sigma * kp.scale;
  if (mode == SensorMode::kStereo && frame.right_u[i] >= 0) {
    m.SetStereo(Eigen::Vector2d(frame.right_u[i], kp.y), 1);
  } else if (mode == SensorMode::kRgbd && frame.depth[i] > 0) {
    m.depth = frame.depth[i];
    m.depth_sigma = depth_sigma_factor * frame.depth[i] * frame.depth[i];
  }
  return m;
}

}  // namespace cairn::frontend
