#include "cairn/frontend/place_recognizer.h"

#include <algorithm>
#include <cmath>

#include "cairn/core/check.h"

namespace cairn::frontend {

void PlaceDescription::Check() const {
  constexpr double kNormTolerance = 1e-4;
  double sum = 0.0;
  for (std::size_t i = 0; i < words.size(); ++i) {
    core::Require(words[i].weight > 0.0f && std::isfinite(words[i].weight),
                  "PlaceDescription.words: weight of word ", words[i].word,
                  " must be finite and > 0, got ", words[i].weight);
    core::Require(i == 0 || words[i - 1].word < words[i].word,
                  "PlaceDescription.words must be sorted by word without duplicates (word ",
                  words[i].word, " at ", i, ")");
    sum += words[i].weight;
  }
  core::Require(words.empty() || std::abs(sum - 1.0) <= kNormTolerance,
                "PlaceDescription.words must sum to 1 (L1-normalised), got ", sum);
  for (std::size_t i = 0; i < features_by_node.size(); ++i) {
    const NodeFeatures& group = features_by_node[i];
    core::Require(i == 0 || features_by_node[i - 1].node < group.node,
                  "PlaceDescription.features_by_node must be sorted by node without duplicates");
    for (int f : group.features) {
      core::Require(f >= 0 && f < num_features, "PlaceDescription.features_by_node: feature ", f,
                    " of node ", group.node, " outside [0, ", num_features, ")");
    }
  }
}

namespace {

// Calls visit(weight_a, weight_b) for every word both sorted vectors contain, in word order.
template <typename Visit>
void ForEachSharedWord(const PlaceDescription& a, const PlaceDescription& b, Visit visit) {
  auto i = a.words.begin();
  auto j = b.words.begin();
  while (i != a.words.end() && j != b.words.end()) {
    if (i->word < j->word) {
      ++i;
    } else if (j->word < i->word) {
      ++j;
    } else {
      visit(i->weight, j->weight);
      ++i;
      ++j;
    }
  }
}

}  // namespace

double L1Score(const PlaceDescription& a, const PlaceDescription& b) {
  double score = 0.0;
  ForEachSharedWord(a, b, [&](float wa, float wb) { score += std::min(wa, wb); });
  return std::clamp(score, 0.0, 1.0);
}

int SharedWords(const PlaceDescription& a, const PlaceDescription& b) {
  int shared = 0;
  ForEachSharedWord(a, b, [&](float, float) { ++shared; });
  return shared;
}

void PlaceQueryOptions::Check() const {
  const core::Checker check("PlaceQueryOptions");
  check(max_results >= 1, "max_results must be >= 1, got ", max_results);
  check(min_score >= 0.0 && min_score <= 1.0, "min_score must be in [0, 1], got ", min_score);
  check(min_shared_words >= 1, "min_shared_words must be >= 1, got ", min_shared_words);
  check(min_shared_words_fraction >= 0.0 && min_shared_words_fraction <= 1.0,
        "min_shared_words_fraction must be in [0, 1], got ", min_shared_words_fraction);
}

}  // namespace cairn::frontend
