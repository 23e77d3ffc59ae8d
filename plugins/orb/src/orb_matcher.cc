#include "cairn/plugins/orb/orb_matcher.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace cairn::plugins::orb {
namespace {

constexpr double kTwoPi = 6.283185307179586;

void Require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument("OrbMatcherOptions." + message);
}

int HammingPortable(const uint8_t* a, const uint8_t* b, int num_bytes) {
  int d = 0;
  int i = 0;
  for (; i + 8 <= num_bytes; i += 8) {
    uint64_t x, y;
    std::memcpy(&x, a + i, 8);
    std::memcpy(&y, b + i, 8);
    uint64_t v = x ^ y;
    v = v - ((v >> 1) & 0x5555555555555555ULL);
    v = (v & 0x3333333333333333ULL) + ((v >> 2) & 0x3333333333333333ULL);
    v = (v + (v >> 4)) & 0x0F0F0F0F0F0F0F0FULL;
    d += static_cast<int>((v * 0x0101010101010101ULL) >> 56);
  }
  for (; i < num_bytes; ++i) d += __builtin_popcount(static_cast<unsigned>(a[i] ^ b[i]));
  return d;
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
__attribute__((target("popcnt"))) int HammingPopcnt(const uint8_t* a, const uint8_t* b,
                                                    int num_bytes) {
  int d = 0;
  int i = 0;
  for (; i + 8 <= num_bytes; i += 8) {
    uint64_t x, y;
    std::memcpy(&x, a + i, 8);
    std::memcpy(&y, b + i, 8);
    d += __builtin_popcountll(x ^ y);
  }
  for (; i < num_bytes; ++i) d += __builtin_popcount(static_cast<unsigned>(a[i] ^ b[i]));
  return d;
}
// Distances from `a` to the `num_b` rows of b (row stride `step` bytes) into `out`.
__attribute__((target("popcnt"))) void HammingRowPopcnt(const uint8_t* a, const uint8_t* b,
                                                        size_t step, int num_b, int num_bytes,
                                                        int* out) {
  if (num_bytes == 32) {
    uint64_t x[4];
    std::memcpy(x, a, 32);
    for (int j = 0; j < num_b; ++j, b += step) {
      uint64_t y[4];
      std::memcpy(y, b, 32);
      out[j] =
          static_cast<int>(__builtin_popcountll(x[0] ^ y[0]) + __builtin_popcountll(x[1] ^ y[1]) +
                           __builtin_popcountll(x[2] ^ y[2]) + __builtin_popcountll(x[3] ^ y[3]));
    }
    return;
  }
  for (int j = 0; j < num_b; ++j, b += step) out[j] = HammingPopcnt(a, b, num_bytes);
}
void HammingRowPortable(const uint8_t* a, const uint8_t* b, size_t step, int num_b, int num_bytes,
                        int* out) {
  for (int j = 0; j < num_b; ++j, b += step) out[j] = HammingPortable(a, b, num_bytes);
}
using HammingFn = int (*)(const uint8_t*, const uint8_t*, int);
using HammingRowFn = void (*)(const uint8_t*, const uint8_t*, size_t, int, int, int*);
const bool kHasPopcnt = __builtin_cpu_supports("popcnt");
const HammingFn kHamming = kHasPopcnt ? HammingPopcnt : HammingPortable;
const HammingRowFn kHammingRow = kHasPopcnt ? HammingRowPopcnt : HammingRowPortable;
#else
constexpr auto kHamming = HammingPortable;
void HammingRow(const uint8_t* a, const uint8_t* b, size_t step, int num_b, int num_bytes,
                int* out) {
  for (int j = 0; j < num_b; ++j, b += step) out[j] = HammingPortable(a, b, num_bytes);
}
constexpr auto kHammingRow = HammingRow;
#endif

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

int HammingDistance(const uint8_t* a, const uint8_t* b, int num_bytes) {
  return kHamming(a, b, num_bytes);
}

void OrbMatcherOptions::Check() const {
  Require(ratio > 0.0f && ratio <= 1.0f, "ratio must be in (0, 1]");
  Require(max_distance >= 0.0f, "max_distance must be >= 0");
  Require(guided_ratio > 0.0f && guided_ratio <= 1.0f, "guided_ratio must be in (0, 1]");
  Require(guided_max_distance >= 0.0f, "guided_max_distance must be >= 0");
  Require(histogram_bins >= 1, "histogram_bins must be >= 1");
  Require(histogram_keep >= 1 && histogram_keep <= histogram_bins,
          "histogram_keep must be in [1, histogram_bins]");
  Require(std::isfinite(grid_cell_size) && grid_cell_size > 0.0f, "grid_cell_size must be > 0");
}

OrbMatcherOptions OrbMatcherOptions::FromPluginOptions(const frontend::PluginOptions& options) {
  options.CheckKnownKeys(
      {"ratio", "max_distance", "mutual", "guided_ratio", "guided_max_distance",
       "check_orientation", "histogram_bins", "histogram_keep", "grid_cell_size"},
      "orb matcher");
  OrbMatcherOptions o;
  o.ratio = static_cast<float>(options.GetDouble("ratio", o.ratio));
  o.max_distance = static_cast<float>(options.GetDouble("max_distance", o.max_distance));
  o.mutual = options.GetBool("mutual", o.mutual);
  o.guided_ratio = static_cast<float>(options.GetDouble("guided_ratio", o.guided_ratio));
  o.guided_max_distance =
      static_cast<float>(options.GetDouble("guided_max_distance", o.guided_max_distance));
  o.check_orientation = options.GetBool("check_orientation", o.check_orientation);
  o.histogram_bins = options.GetInt("histogram_bins", o.histogram_bins);
  o.histogram_keep = options.GetInt("histogram_keep", o.histogram_keep);
  o.grid_cell_size = static_cast<float>(options.GetDouble("grid_cell_size", o.grid_cell_size));
  o.Check();
  return o;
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
      kHammingRow(a.descriptors.ptr<uint8_t>(i), b.descriptors.ptr<uint8_t>(0),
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
            c.Offer(j, kHamming(da, b.descriptors.ptr<uint8_t>(j), bytes));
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
