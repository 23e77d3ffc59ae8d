#include "cairn/plugins/alike/alike_matcher.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "cairn/plugins/alike/alike_extractor.h"

namespace cairn::plugins::alike {

const frontend::OptionSchema<AlikeMatcherOptions>& AlikeMatcherOptions::Schema() {
  using O = AlikeMatcherOptions;
  static const frontend::OptionSchema<O> schema = [] {
    frontend::OptionSchema<O> s("AlikeMatcherOptions");
    s.Add("min_similarity", &O::min_similarity, "smallest cosine similarity of a match",
          frontend::InRange(-1.0f, 1.0f));
    s.Add("ratio", &O::ratio, "Lowe ratio on L2 distances (1 = off)",
          frontend::InRangeOpenClosed(0.0f, 1.0f));
    s.Add("mutual", &O::mutual, "mutual check");
    return s;
  }();
  return schema;
}

void AlikeMatcherOptions::Check() const { Schema().Check(*this); }

AlikeMatcherOptions AlikeMatcherOptions::FromPluginOptions(const frontend::PluginOptions& options) {
  return Schema().Parse(options);
}

AlikeMatcher::AlikeMatcher(const AlikeMatcherOptions& options) : options_(options) {
  options_.Check();
}

std::vector<frontend::FeatureMatch> AlikeMatcher::Match(const frontend::FeatureSet& a,
                                                        const frontend::FeatureSet& b,
                                                        const frontend::MatchOptions& options) {
  frontend::CheckMatchable(a, b, "alike matcher");
  if (a.descriptor_type != "alike" || a.metric != frontend::DescriptorMetric::kL2 ||
      a.descriptors.type() != CV_32F) {
    throw std::invalid_argument("alike matcher: needs \"alike\" float (l2) descriptors, got \"" +
                                a.descriptor_type + "\" (" + frontend::ToString(a.metric) + ")");
  }
  options.Check(a.size());
  std::vector<frontend::FeatureMatch> matches;
  if (a.empty() || b.empty()) return matches;
  const float ratio = options.ratio.value_or(options_.ratio);
  const bool mutual = options.mutual.value_or(options_.mutual);
  const float max_distance = options.max_distance.value_or(std::numeric_limits<float>::infinity());
  if (!(ratio > 0.0f && ratio <= 1.0f)) {
    throw std::invalid_argument("alike matcher: MatchOptions::ratio must be in (0, 1]");
  }

  cv::Mat sim;  // a.size() x b.size() cosine similarities
  cv::gemm(a.descriptors, b.descriptors, 1.0, cv::noArray(), 0.0, sim, cv::GEMM_2_T);
  const int na = a.size(), nb = b.size();
  const float kNone = -std::numeric_limits<float>::infinity();
  if (options.guided()) {
    for (int i = 0; i < na; ++i) {
      float* row = sim.ptr<float>(i);
      const cv::Point2f p = options.predicted_in_b[i];
      if (std::isnan(p.x) || std::isnan(p.y)) {
        std::fill(row, row + nb, kNone);
        continue;
      }
      const float r2 = options.RadiusFor(i) * options.RadiusFor(i);
      for (int j = 0; j < nb; ++j) {
        const float dx = b.keypoints[j].x - p.x, dy = b.keypoints[j].y - p.y;
        bool ok = dx * dx + dy * dy <= r2;
        if (ok && !options.predicted_octaves.empty() && options.predicted_octaves[i] >= 0) {
          ok = std::abs(b.keypoints[j].octave - options.predicted_octaves[i]) <=
               options.octave_window;
        }
        if (!ok) row[j] = kNone;
      }
    }
  }
  std::vector<int> best_a_of_b(nb, -1);
  std::vector<float> best_sim_of_b(nb, kNone);
  for (int i = 0; i < na; ++i) {
    const float* row = sim.ptr<float>(i);
    for (int j = 0; j < nb; ++j) {
      if (row[j] > best_sim_of_b[j]) {
        best_sim_of_b[j] = row[j];
        best_a_of_b[j] = i;
      }
    }
  }
  for (int i = 0; i < na; ++i) {
    const float* row = sim.ptr<float>(i);
    int best = -1;
    float s1 = kNone, s2 = kNone;
    for (int j = 0; j < nb; ++j) {
      if (row[j] > s1) {
        s2 = s1;
        s1 = row[j];
        best = j;
      } else if (row[j] > s2) {
        s2 = row[j];
      }
    }
    if (best < 0 || s1 == kNone || s1 < options_.min_similarity) continue;
    if (mutual && best_a_of_b[best] != i) continue;
    const float d1 = std::sqrt(std::max(0.0f, 2.0f - 2.0f * s1));
    if (d1 > max_distance) continue;
    if (ratio < 1.0f && s2 != kNone) {
      const float d2 = std::sqrt(std::max(0.0f, 2.0f - 2.0f * s2));
      if (!(d1 < ratio * d2)) continue;
    }
    frontend::FeatureMatch m;
    m.index_a = i;
    m.index_b = best;
    m.distance = d1;
    m.score = std::clamp(s1, 0.0f, 1.0f);
    matches.push_back(m);
  }
  if (!mutual) {
    // Each b-feature at most once: keep its most similar a-feature.
    std::vector<frontend::FeatureMatch> unique;
    for (const frontend::FeatureMatch& m : matches) {
      if (best_a_of_b[m.index_b] == m.index_a) {
        unique.push_back(m);
        continue;
      }
      bool better_exists = false;
      for (const frontend::FeatureMatch& o : matches) {
        if (o.index_b == m.index_b &&
            (o.score > m.score || (o.score == m.score && o.index_a < m.index_a))) {
          better_exists = true;
          break;
        }
      }
      if (!better_exists) unique.push_back(m);
    }
    matches = std::move(unique);
  }
  return matches;
}

}  // namespace cairn::plugins::alike
