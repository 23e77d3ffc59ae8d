#include "cairn/frontend/matcher.h"

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace cairn::frontend {

void MatchOptions::Check(int num_a) const {
  const auto size_error = [num_a](const char* field, size_t size) {
    return std::invalid_argument(std::string("MatchOptions.") + field + ": size " +
                                 std::to_string(size) + " != number of features " +
                                 std::to_string(num_a));
  };
  if (!predicted_in_b.empty() && static_cast<int>(predicted_in_b.size()) != num_a) {
    throw size_error("predicted_in_b", predicted_in_b.size());
  }
  if (!search_radii.empty()) {
    if (static_cast<int>(search_radii.size()) != num_a) {
      throw size_error("search_radii", search_radii.size());
    }
    for (float r : search_radii) {
      if (!(r >= 0.0f) || !std::isfinite(r)) {
        throw std::invalid_argument("MatchOptions.search_radii: radius must be finite and >= 0");
      }
    }
  }
  if (!(search_radius > 0.0f) || !std::isfinite(search_radius)) {
    throw std::invalid_argument("MatchOptions.search_radius must be finite and > 0");
  }
  if (!predicted_octaves.empty() && static_cast<int>(predicted_octaves.size()) != num_a) {
    throw size_error("predicted_octaves", predicted_octaves.size());
  }
  if (octave_window < 0) throw std::invalid_argument("MatchOptions.octave_window must be >= 0");
  if (ratio && !(*ratio > 0.0f && *ratio <= 1.0f)) {
    throw std::invalid_argument("MatchOptions.ratio must be in (0, 1]");
  }
  if (max_distance && !(*max_distance >= 0.0f)) {
    throw std::invalid_argument("MatchOptions.max_distance must be >= 0");
  }
  if (min_score && !(*min_score >= 0.0f && *min_score <= 1.0f)) {
    throw std::invalid_argument("MatchOptions.min_score must be in [0, 1]");
  }
}

std::vector<FeatureMatch> RestrictToSearchRegion(const std::vector<FeatureMatch>& matches,
                                                 const FeatureSet& a, const FeatureSet& b,
                                                 const MatchOptions& options) {
  if (!options.guided()) return matches;
  options.Check(a.size());
  std::vector<FeatureMatch> kept;
  kept.reserve(matches.size());
  for (const FeatureMatch& m : matches) {
    if (m.index_a < 0 || m.index_a >= a.size() || m.index_b < 0 || m.index_b >= b.size()) {
      continue;
    }
    const cv::Point2f& p = options.predicted_in_b[m.index_a];
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
    const Keypoint& kb = b.keypoints[m.index_b];
    const float dx = kb.x - p.x;
    const float dy = kb.y - p.y;
    const float r = options.RadiusFor(m.index_a);
    if (dx * dx + dy * dy > r * r) continue;
    if (!options.predicted_octaves.empty()) {
      const int predicted = options.predicted_octaves[m.index_a];
      if (predicted >= 0 && std::abs(kb.octave - predicted) > options.octave_window) continue;
    }
    kept.push_back(m);
  }
  return kept;
}

void CheckMatchable(const FeatureSet& a, const FeatureSet& b, const std::string& who) {
  a.Check();
  b.Check();
  if (a.descriptor_type != b.descriptor_type) {
    throw std::invalid_argument(who + ": cannot match descriptor types '" + a.descriptor_type +
                                "' and '" + b.descriptor_type + "'");
  }
  if (a.metric != b.metric) {
    throw std::invalid_argument(who + ": descriptor metrics differ");
  }
  if (!a.empty() && !b.empty() &&
      (a.descriptors.cols != b.descriptors.cols || a.descriptors.type() != b.descriptors.type())) {
    throw std::invalid_argument(who + ": descriptor widths or element types differ");
  }
}

}  // namespace cairn::frontend
