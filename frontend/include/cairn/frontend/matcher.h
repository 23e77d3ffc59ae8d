// Matcher: the plugin interface that matches the features of two images.
//
// A matcher sees both complete FeatureSets (keypoints, descriptors, image sizes), so learned
// matchers (LightGlue) that use keypoint geometry fit as well as descriptor matchers.
//
// Projection-guided search (tracking): MatchOptions::predicted_in_b gives, for every feature i
// of a, where it is expected in b (e.g. a landmark projected with the motion prior), and a
// search radius r_i. Then only b-features with |kp_b - predicted_i| <= r_i are candidates for
// a_i, and a-features without a prediction are not matched. Descriptor matchers search a grid
// index of b; a matcher that cannot restrict its search matches everything and filters its
// result with RestrictToSearchRegion.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/frontend/features.h"

namespace cairn::frontend {

// One correspondence a.keypoints[index_a] <-> b.keypoints[index_b]. (Named FeatureMatch, not
// Match, because Matcher::Match would hide it inside Matcher.)
struct FeatureMatch {
  int index_a = -1;
  int index_b = -1;
  // Descriptor distance in the sets' metric (Hamming bits or L2); NaN when the matcher does not
  // compute one. Smaller is better.
  float distance = 0.0f;
  // Confidence in [0, 1], larger is better (LightGlue's match score; descriptor matchers map
  // the distance to it, e.g. 1 - distance / max_distance).
  float score = 1.0f;
};

// Per-call options. Unset optionals fall back to the matcher's own configured defaults.
struct MatchOptions {
  // Projection-guided search: empty = unguided. Otherwise size() == a.size(); entry i is the
  // predicted position of a_i in b (full-resolution pixels of b); a NaN x or y means "no
  // prediction, do not match a_i".
  std::vector<cv::Point2f> predicted_in_b;
  // Search radius per a-feature in pixels (size() == a.size()), or empty to use search_radius
  // for every feature.
  std::vector<float> search_radii;
  float search_radius = 15.0f;  // pixels, used when search_radii is empty; > 0
  // Optional octave window: when predicted_octaves is non-empty (size() == a.size()), b_j is a
  // candidate for a_i only if |b_j.octave - predicted_octaves[i]| <= octave_window; a negative
  // predicted octave disables the window for that feature.
  std::vector<int> predicted_octaves;
  int octave_window = 1;  // >= 0

  std::optional<float> ratio;             // Lowe ratio best/second best, in (0, 1]; 1 disables it
  std::optional<float> max_distance;      // reject matches with a larger descriptor distance, >= 0
  std::optional<bool> mutual;             // keep only mutual best matches (a->b and b->a agree)
  std::optional<bool> check_orientation;  // rotation-histogram consistency (oriented features)
  std::optional<float> min_score;         // learned matchers: reject lower scores, in [0, 1]

  bool guided() const { return !predicted_in_b.empty(); }
  // Radius for a-feature i (search_radii[i] or search_radius).
  float RadiusFor(int i) const { return search_radii.empty() ? search_radius : search_radii[i]; }

  // Throws std::invalid_argument naming the bad field; num_a is a.size() (sizes of the per-feature
  // vectors).
  void Check(int num_a) const;
};

class Matcher {
 public:
  static constexpr const char* kPluginKind = "matcher";  // registry.h
  virtual ~Matcher() = default;

  // Matches a against b. Each a-feature and each b-feature appears in at most one match; matches
  // are sorted by index_a. Throws std::invalid_argument when the sets cannot be matched by this
  // matcher (descriptor type/metric/width differ or are not supported) or options.Check fails.
  // Overrides repeat the same default (MatchOptions()).
  virtual std::vector<FeatureMatch> Match(const FeatureSet& a, const FeatureSet& b,
                                          const MatchOptions& options = MatchOptions()) = 0;

  // The registry name of the plugin ("orb", "superpoint_lightglue", ...).
  virtual std::string name() const = 0;
};

// Keeps the matches whose b-keypoint lies within the search region of their a-feature (see
// MatchOptions: radius and octave window); returns `matches` unchanged when options is unguided.
std::vector<FeatureMatch> RestrictToSearchRegion(const std::vector<FeatureMatch>& matches,
                                                 const FeatureSet& a, const FeatureSet& b,
                                                 const MatchOptions& options);

// Throws std::invalid_argument (naming `who`) unless a and b have the same descriptor type,
// metric, width and element type, and each set is consistent (FeatureSet::Check).
void CheckMatchable(const FeatureSet& a, const FeatureSet& b, const std::string& who);

}  // namespace cairn::frontend
