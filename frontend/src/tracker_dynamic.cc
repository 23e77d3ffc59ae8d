// Tracker: the landmarks of features the dynamic filter saw move (docs/dynamic.md).
#include <cmath>

#include "cairn/frontend/tracker.h"

namespace cairn::frontend {

namespace {
// An LK track's previous pixel and a last-frame feature this close are the same point [px].
constexpr float kSamePointPixels = 2.0f;
}  // namespace

int Tracker::CullMovingLandmarks(const DynamicFrameReport& report) {
  if (last_frame_.features.empty() || report.reasons.empty()) return 0;
  const std::vector<Keypoint>& last = last_frame_.features[0].keypoints;
  int culled = 0;
  for (std::size_t i = 0; i < report.reasons.size(); ++i) {
    if (!IsRejected(report.reasons[i])) continue;
    const cv::Point2f& p = report.previous[i];
    for (std::size_t j = 0; j < last.size() && j < last_frame_.landmarks.size(); ++j) {
      const backend::LandmarkId lid = last_frame_.landmarks[j];
      if (lid < 0) continue;
      if (std::abs(last[j].x - p.x) > kSamePointPixels ||
          std::abs(last[j].y - p.y) > kSamePointPixels) {
        continue;
      }
      if (LocalLandmark* l = local_map_.FindLandmark(lid); l != nullptr && !l->seen_moving) {
        l->seen_moving = true;
        ++culled;
      }
      last_frame_.landmarks[j] = -1;  // not projected into this frame
    }
  }
  return culled;
}

}  // namespace cairn::frontend
