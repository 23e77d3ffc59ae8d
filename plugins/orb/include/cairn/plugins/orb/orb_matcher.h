// Binary-descriptor matcher (plugin "orb"), after ORB-SLAM's ORBmatcher.
//
// Unguided (MatchOptions without predictions): brute force over all pairs, Hamming distance;
// a's best b is kept when distance <= max_distance and best < ratio * second best (Lowe), and,
// with `mutual`, only when a is also b's best a.
// Guided (projection search, MatchOptions::predicted_in_b): b is indexed in a grid of
// grid_cell_size pixels; a_i is compared only with b-features within its search radius of the
// predicted position (and inside the octave window, when given); thresholds guided_max_distance
// and guided_ratio. When several a-features pick the same b, the one with the smallest distance
// keeps it.
// Rotation consistency (check_orientation, oriented features only): the angle differences
// angle_a - angle_b of all matches go into histogram_bins bins over 360 degrees; matches outside
// the histogram_keep fullest bins are dropped (a kept bin other than the fullest must hold at
// least 10 % of the fullest, as in ORB-SLAM).
// Every descriptor width (bytes per CV_8U row) is accepted; both sets must have the same.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cairn/frontend/matcher.h"
#include "cairn/frontend/registry.h"

namespace cairn::plugins::orb {

struct OrbMatcherOptions {
  float ratio = 0.75f;                 // Lowe ratio for brute force, in (0, 1] (1 = off)
  float max_distance = 64.0f;          // Hamming bits, brute force, >= 0
  bool mutual = true;                  // brute force: keep mutual best matches only
  float guided_ratio = 0.9f;           // Lowe ratio for projection search, in (0, 1]
  float guided_max_distance = 100.0f;  // Hamming bits, projection search, >= 0
  bool check_orientation = true;       // rotation-histogram consistency
  int histogram_bins = 30;             // >= 1
  int histogram_keep = 3;              // fullest bins kept, in [1, histogram_bins]
  float grid_cell_size = 16.0f;        // pixels of b's grid index for projection search, > 0

  // The plugin options (keys = field names), their docs and checks (plugin_options.h).
  static const frontend::OptionSchema<OrbMatcherOptions>& Schema();
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
  // Schema().Parse(options): unknown keys and bad values are errors.
  static OrbMatcherOptions FromPluginOptions(const frontend::PluginOptions& options);
};

class OrbMatcher final : public frontend::Matcher {
 public:
  explicit OrbMatcher(const OrbMatcherOptions& options = OrbMatcherOptions());

  std::vector<frontend::FeatureMatch> Match(
      const frontend::FeatureSet& a, const frontend::FeatureSet& b,
      const frontend::MatchOptions& options = frontend::MatchOptions()) override;
  std::string name() const override { return "orb"; }

  const OrbMatcherOptions& options() const { return options_; }

 private:
  OrbMatcherOptions options_;
};

// The indices of `matches` that pass the rotation-histogram check (ascending). Angles from
// a.keypoints / b.keypoints (radians).
std::vector<int> RotationConsistentMatches(const std::vector<frontend::FeatureMatch>& matches,
                                           const frontend::FeatureSet& a,
                                           const frontend::FeatureSet& b, int bins, int keep);

}  // namespace cairn::plugins::orb
