#include "cairn/plugins/orb/orb_matcher.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "cairn/core/descriptor_distance.h"

namespace cairn::plugins::orb {
namespace {

constexpr double kTwoPi = 6.283185307179586;

// Best and second-best distances of one a-feature.
struct Candidate {
  int best_index = -1;
  int best = std::numeric_limits<int>::max();
  int second = std::numeric_limits<int>::max();
  void Offer(int index, int distance) {
    if (distance < best) {
      second = best;
      best = distance;
      best_index = index;
    } else if (distance < second) {
      second = distance;
    }
  }
  bool Passes(float ratio, float max_distance) const {
    if (best_index < 0 || best > max_distance) return false;
    if (ratio >= 1.0f || second == std::numeric_limits<int>::max()) return true;
    return static_cast<float>(best) < ratio * static_cast<float>(second);
  }
};

}  // namespace

const frontend::OptionSchema<OrbMatcherOptions>& OrbMatcherOptions::Schema() {
  using O = OrbMatcherOptions;
  static const frontend::OptionSchema<O> schema = [] {
    frontend::OptionSchema<O> s("OrbMatcherOptions");
    s.Add("ratio", &O::ratio, "Lowe ratio for brute force (1 = off)",
          frontend::InRangeOpenClosed(0.0f, 1.0f));
    s.Add("max_distance", &O::max_distance, "largest Hamming distance (bits), brute force",
          frontend::AtLeast(0.0f));
    s.Add("mutual", &O::mutual, "brute force: keep mutual best matches only");
    s.Add("guided_ratio", &O::guided_ratio, "Lowe ratio for projection search",
          frontend::InRangeOpenClosed(0.0f, 1.0f));
    s.Add("guided_max_distance", &O::guided_max_distance,
          "largest Hamming distance (bits), projection search", frontend::AtLeast(0.0f));
    s.Add("check_orientation", &O::check_orientation, "rotation-histogram consistency");
    s.Add("histogram_bins", &O::histogram_bins, "bins of the rotation histogram",
          frontend::AtLeast(1));
    s.Add("histogram_keep", &O::histogram_keep, "fullest bins kept", frontend::AtLeast(1));
    s.Add("grid_cell_size", &O::grid_cell_size, "pixels of b's grid index for projection search",
          frontend::OptionRule<float>{[](float v) { return std::isfinite(v) && v > 0.0f; },
                                      "must be finite and > 0"});
    s.AddCheck([](const O& o) { return o.histogram_keep <= o.histogram_bins; },
               "histogram_keep must be in [1, histogram_bins]");
    return s;
  }();
  return schema;
}

void OrbMatcherOptions::Check() const { Schema().Check(*this); }

OrbMatcherOptions OrbMatcherOptions::FromPluginOptions(const frontend::PluginOptions& options) {
  return Schema().Parse(options);
}

OrbMatcher::OrbMatcher(const OrbMatcherOptions& options) : options_(options) { options_.Check(); }

std::vector<int> RotationConsistentMatches(const std::vector<frontend::FeatureMatch>& matches,
                                           const frontend::FeatureSet& a,
                                           const frontend::FeatureSet& b, int bins, int keep) {
  std::vector<std::vector<int>> histogram(bins);
  for (int i = 0; i < static_cast<int>(matches.size()); ++i) {
    double rot = a.keypoints[matches[i].index_a].angle - b.keypoints[matches[i].index_b].angle;
    rot = std::fmod(rot, kTwoPi);
    if (rot < 0.0) rot += kTwoPi;
    const int bin = static_cast<int>(std::lround(rot * bins / kTwoPi)) % bins;
    histogram[bin].push_back(i);
  }
  std::vector<int> order(bins);
  for (int i = 0; i < bins; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&histogram](int x, int y) {
    return histogram[x].size() > histogram[y].size();
  });
  std::vector<int> kept;
  const size_t fullest = histogram[order[0]].size();
  for (int k = 0; k < keep && k < bins; ++k) {
    const std::vector<int>& bin = histogram[order[k]];
    if (bin.empty()) break;
    if (k > 0 && static_cast<double>(bin.size()) < 0.1 * static_cast<double>(fullest)) break;
    kept.insert(kept.end(), bin.begin(), bin.end());
  }
  std::sort(kept.begin(), kept.end());
  return kept;
}

std::vector<frontend::FeatureMatch> OrbMatcher::Match(const frontend::FeatureSet& a,
                                                      const frontend::FeatureSet& b,
                                                      const frontend::MatchOptions& options) {
  frontend::CheckMatchable(a, b, "orb matcher");
  if (a.metric != frontend::DescriptorMetric::kHamming) {
    throw std::invalid_argument("orb matcher: needs binary (hamming) descriptors, got " +
                                std::string(frontend::ToString(a.metric)));
  }
  options.Check(a.size());
  std::vector<frontend::FeatureMatch> matches;
  if (a.empty() || b.empty()) return matches;
  const int num_a = a.size();
  const int num_b = b.size();
  const int bytes = a.descriptors.cols;
  const float bits = 8.0f * bytes;
  const bool guided = options.guided();
  const float ratio = options.ratio.value_or(guided ? options_.guided_ratio : options_.ratio);
  const float max_distance =
      options.max_distance.value_or(guided ? options_.guided_max_distance : options_.max_distance);
  const bool mutual = options.mutual.value_or(options_.mutual);
  const bool check_orientation = options.check_orientation.value_or(options_.check_orientation) &&
                                 a.has_orientation && b.has_orientation;

  std::vector<Candidate> best_of_a(num_a);
  if (!guided) {
    std::vector<int> best_a_of_b(num_b, -1);
    std::vector<int> best_distance_of_b(num_b, std::numeric_limits<int>::max());
    std::vector<int> row(num_b);
    for (int i = 0; i < num_a; ++i) {
      core::HammingDistances(a.descriptors.ptr<uint8_t>(i), b.descriptors.ptr<uint8_t>(0),
                             b.descriptors.step[0], num_b, bytes, row.data());
      Candidate& c = best_of_a[i];
      for (int j = 0; j < num_b; ++j) {
        const int d = row[j];
        c.Offer(j, d);
        if (d < best_distance_of_b[j]) {
          best_distance_of_b[j] = d;
          best_a_of_b[j] = i;
        }
      }
    }
    for (int i = 0; i < num_a; ++i) {
      const Candidate& c = best_of_a[i];
      if (!c.Passes(ratio, max_distance)) continue;
      if (mutual && best_a_of_b[c.best_index] != i) continue;
      matches.push_back({i, c.best_index, static_cast<float>(c.best), 1.0f - c.best / bits});
    }
  } else {
    // Grid index of b.
    const float cell = options_.grid_cell_size;
    const int cols = std::max(1, static_cast<int>(std::ceil((b.image_size.width + 1) / cell)));
    const int rows = std::max(1, static_cast<int>(std::ceil((b.image_size.height + 1) / cell)));
    std::vector<std::vector<int>> grid(static_cast<size_t>(cols) * rows);
    const auto cell_x = [&](float x) {
      return std::clamp(static_cast<int>(std::floor((x + 0.5f) / cell)), 0, cols - 1);
    };
    const auto cell_y = [&](float y) {
      return std::clamp(static_cast<int>(std::floor((y + 0.5f) / cell)), 0, rows - 1);
    };
    for (int j = 0; j < num_b; ++j) {
      grid[cell_y(b.keypoints[j].y) * cols + cell_x(b.keypoints[j].x)].push_back(j);
    }
    const bool octave_window = !options.predicted_octaves.empty();
    for (int i = 0; i < num_a; ++i) {
      const cv::Point2f& p = options.predicted_in_b[i];
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
      const float r = options.RadiusFor(i);
      if (p.x + r < -0.5f || p.y + r < -0.5f || p.x - r > b.image_size.width ||
          p.y - r > b.image_size.height) {
        continue;
      }
      const int predicted_octave = octave_window ? options.predicted_octaves[i] : -1;
      const uint8_t* da = a.descriptors.ptr<uint8_t>(i);
      Candidate& c = best_of_a[i];
      for (int gy = cell_y(p.y - r); gy <= cell_y(p.y + r); ++gy) {
        for (int gx = cell_x(p.x - r); gx <= cell_x(p.x + r); ++gx) {
          for (int j : grid[gy * cols + gx]) {
            const frontend::Keypoint& kb = b.keypoints[j];
            const float dx = kb.x - p.x;
            const float dy = kb.y - p.y;
            if (dx * dx + dy * dy > r * r) continue;
            if (predicted_octave >= 0 &&
                std::abs(kb.octave - predicted_octave) > options.octave_window) {
              continue;
            }
            c.Offer(j, core::HammingDistance(da, b.descriptors.ptr<uint8_t>(j), bytes));
          }
        }
      }
    }
    // One a per b: the smallest distance wins (ties: the smaller index_a).
    std::vector<int> owner(num_b, -1);
    for (int i = 0; i < num_a; ++i) {
      const Candidate& c = best_of_a[i];
      if (!c.Passes(ratio, max_distance)) continue;
      int& o = owner[c.best_index];
      if (o < 0 || best_of_a[o].best > c.best) o = i;
    }
    for (int i = 0; i < num_a; ++i) {
      const Candidate& c = best_of_a[i];
      if (c.best_index >= 0 && owner[c.best_index] == i) {
        matches.push_back({i, c.best_index, static_cast<float>(c.best), 1.0f - c.best / bits});
      }
    }
  }

  if (check_orientation && !matches.empty()) {
    const std::vector<int> kept =
        RotationConsistentMatches(matches, a, b, options_.histogram_bins, options_.histogram_keep);
    std::vector<frontend::FeatureMatch> filtered;
    filtered.reserve(kept.size());
    for (int k : kept) filtered.push_back(matches[k]);
    matches = std::move(filtered);
  }
  return matches;
}

}  // namespace cairn::plugins::orb
