// Mutual-nearest-neighbour matcher for ALIKE descriptors (plugin "alike" matcher; docs/alike.md).
//
// Both sets must be "alike" float descriptors (kL2, unit rows, equal width). Similarity is the
// cosine s_ij = <a_i, b_j> (for unit rows the L2 distance is sqrt(2 - 2 s_ij), reported as
// FeatureMatch::distance; score = max(s_ij, 0)). a_i's candidate is its most similar b_j (among
// those in its search region when MatchOptions is guided); it is kept when
//   - s_ij >= min_similarity,
//   - the L2 distance <= max_distance (MatchOptions::max_distance, when set),
//   - the ratio test passes: d(best) < ratio * d(second best) in L2 distance (ratio < 1),
//   - mutual: a_i is also b_j's most similar a-feature (among the a-features whose search region
//     contains b_j, when guided).
#pragma once

#include <string>
#include <vector>

#include "cairn/frontend/matcher.h"
#include "cairn/frontend/registry.h"

namespace cairn::plugins::alike {

struct AlikeMatcherOptions {
  float min_similarity = 0.8f;  // cosine, in [-1, 1] (plugin option min_similarity)
  float ratio = 1.0f;           // Lowe ratio on L2 distances, in (0, 1]; 1 disables it
  bool mutual = true;           // mutual check

  // The matcher's plugin options (keys = field names; plugin_options.h).
  static const frontend::OptionSchema<AlikeMatcherOptions>& Schema();
  void Check() const;  // throws std::invalid_argument naming the field
  static AlikeMatcherOptions FromPluginOptions(const frontend::PluginOptions& options);  // Schema()
};

class AlikeMatcher final : public frontend::Matcher {
 public:
  explicit AlikeMatcher(const AlikeMatcherOptions& options = {});

  std::vector<frontend::FeatureMatch> Match(
      const frontend::FeatureSet& a, const frontend::FeatureSet& b,
      const frontend::MatchOptions& options = frontend::MatchOptions()) override;
  std::string name() const override { return "alike"; }

  const AlikeMatcherOptions& options() const { return options_; }

 private:
  AlikeMatcherOptions options_;
};

}  // namespace cairn::plugins::alike
