#include "cairn/plugins/bow/vocabulary_training.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <limits>
#include <random>
#include <utility>

#include "cairn/core/check.h"
#include "cairn/core/descriptor_distance.h"
#include "cairn/core/stopwatch.h"
#include "cairn/core/strings.h"

namespace cairn::plugins::bow {

using frontend::DescriptorMetric;

namespace {

// Every training descriptor in one flat array, with distances and centroids of its metric.
class TrainingSet {
 public:
  TrainingSet(const std::vector<cv::Mat>& images, const DescriptorSpec& spec)
      : spec_(spec), bytes_(spec.bytes()), binary_(spec.metric == DescriptorMetric::kHamming) {
    std::size_t rows = 0;
    for (std::size_t i = 0; i < images.size(); ++i) {
      const cv::Mat& m = images[i];
      if (m.rows == 0) continue;
      core::Require(m.type() == spec.cv_type() && m.cols == spec.width, "TrainVocabulary: image ",
                    i, " has descriptors of another type or width than ", spec.ToString());
      rows += m.rows;
    }
    data_.resize(rows * bytes_);
    std::size_t offset = 0;
    for (const cv::Mat& m : images) {
      for (int r = 0; r < m.rows; ++r, offset += bytes_)
        std::memcpy(&data_[offset], m.ptr(r), bytes_);
    }
    count_ = rows;
  }

  std::size_t count() const { return count_; }
  int bytes() const { return bytes_; }
  const std::uint8_t* at(std::uint32_t i) const { return &data_[std::size_t{i} * bytes_]; }

  // Squared distance (Hamming bits squared, or squared Euclidean) of two descriptors.
  double SquaredDistance(const std::uint8_t* a, const std::uint8_t* b) const {
    if (binary_) {
      const double d = core::HammingDistance(a, b, spec_.width);
      return d * d;
    }
    float s = 0.0f;
    const float* x = reinterpret_cast<const float*>(a);
    const float* y = reinterpret_cast<const float*>(b);
    for (int k = 0; k < spec_.width; ++k) s += (x[k] - y[k]) * (x[k] - y[k]);
    return s;
  }

  // Centroid of `members` into `out` (bytes() bytes): per-bit majority or mean.
  void Centroid(const std::vector<std::uint32_t>& members, std::uint8_t* out) const {
    const std::size_t m = members.size();
    if (binary_) {
      std::vector<std::uint32_t> ones(std::size_t(bytes_) * 8, 0);
      for (std::uint32_t i : members) {
        const std::uint8_t* d = at(i);
        for (int byte = 0; byte < bytes_; ++byte) {
          for (int bit = 0; bit < 8; ++bit) ones[byte * 8 + bit] += (d[byte] >> bit) & 1u;
        }
      }
      for (int byte = 0; byte < bytes_; ++byte) {
        std::uint8_t value = 0;
        for (int bit = 0; bit < 8; ++bit) {
          if (2 * std::size_t{ones[byte * 8 + bit]} > m) value |= std::uint8_t(1u << bit);
        }
        out[byte] = value;
      }
      return;
    }
    std::vector<double> sum(spec_.width, 0.0);
    for (std::uint32_t i : members) {
      const float* d = reinterpret_cast<const float*>(at(i));
      for (int k = 0; k < spec_.width; ++k) sum[k] += d[k];
    }
    float* c = reinterpret_cast<float*>(out);
    for (int k = 0; k < spec_.width; ++k) c[k] = static_cast<float>(sum[k] / double(m));
  }

 private:
  DescriptorSpec spec_;
  int bytes_;
  bool binary_;
  std::size_t count_ = 0;
  // Float descriptors are copied in as bytes; std::vector's storage is aligned for float.
  std::vector<std::uint8_t> data_;
};

// Uniform draws from std::mt19937_64 without the standard distributions (whose results differ
// between standard libraries).
class Draws {
 public:
  explicit Draws(std::uint64_t seed) : engine_(seed) {}
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }  // [0, 1)
  std::size_t Index(std::size_t n) {
    return std::min(n - 1, static_cast<std::size_t>(Uniform() * static_cast<double>(n)));
  }

 private:
  std::mt19937_64 engine_;
};

struct Cluster {
  std::vector<std::uint8_t> centroid;  // TrainingSet::bytes()
  std::vector<std::uint32_t> members;
};

// One k-means split of a group of training descriptors.
class Splitter {
 public:
  Splitter(const TrainingSet& set, const VocabularyTrainingOptions& options)
      : set_(set),
        k_(options.branching),
        max_iterations_(options.max_iterations),
        draws_(options.seed) {}

  // The non-empty clusters of `members` (fewer than 2: the group is a leaf).
  std::vector<Cluster> Split(const std::vector<std::uint32_t>& members) {
    if (members.size() <= static_cast<std::size_t>(k_)) return Distinct(members);
    const int bytes = set_.bytes();
    std::vector<std::uint8_t> centroids = SeedsKMeansPlusPlus(members);
    const int k = static_cast<int>(centroids.size() / bytes);
    std::vector<int> assignment(members.size(), -1);
    std::vector<std::vector<std::uint32_t>> groups;
    for (int iteration = 0;; ++iteration) {
      const bool changed = Assign(members, centroids, k, &assignment);
      groups.assign(k, {});
      for (std::size_t i = 0; i < members.size(); ++i) groups[assignment[i]].push_back(members[i]);
      if (!changed || iteration == max_iterations_) break;
      for (int c = 0; c < k; ++c) {
        if (!groups[c].empty()) set_.Centroid(groups[c], &centroids[std::size_t(c) * bytes]);
      }
    }
    std::vector<Cluster> clusters;
    for (int c = 0; c < k; ++c) {
      if (groups[c].empty()) continue;
      Cluster cluster;
      cluster.centroid.resize(bytes);
      set_.Centroid(groups[c], cluster.centroid.data());
      cluster.members = std::move(groups[c]);
      clusters.push_back(std::move(cluster));
    }
    return clusters;
  }

 private:
  // One cluster per distinct descriptor (in order of first appearance).
  std::vector<Cluster> Distinct(const std::vector<std::uint32_t>& members) const {
    std::vector<Cluster> clusters;
    const int bytes = set_.bytes();
    for (std::uint32_t i : members) {
      auto same = std::find_if(clusters.begin(), clusters.end(), [&](const Cluster& c) {
        return std::memcmp(c.centroid.data(), set_.at(i), bytes) == 0;
      });
      if (same == clusters.end()) {
        clusters.push_back({std::vector<std::uint8_t>(set_.at(i), set_.at(i) + bytes), {i}});
      } else {
        same->members.push_back(i);
      }
    }
    return clusters;
  }

  // Up to k seeds (fewer when the group has fewer distinct descriptors), concatenated.
  std::vector<std::uint8_t> SeedsKMeansPlusPlus(const std::vector<std::uint32_t>& members) {
    const int bytes = set_.bytes();
    std::vector<std::uint8_t> seeds;
    auto add = [&](std::uint32_t i) { seeds.insert(seeds.end(), set_.at(i), set_.at(i) + bytes); };
    add(members[draws_.Index(members.size())]);
    std::vector<double> nearest(members.size(), std::numeric_limits<double>::infinity());
    for (int s = 1; s < k_; ++s) {
      const std::uint8_t* last = &seeds[seeds.size() - bytes];
      double total = 0.0;
      for (std::size_t i = 0; i < members.size(); ++i) {
        nearest[i] = std::min(nearest[i], set_.SquaredDistance(set_.at(members[i]), last));
        total += nearest[i];
      }
      if (total <= 0.0) break;  // every member equals a seed
      double target = draws_.Uniform() * total;
      std::size_t chosen = 0;
      for (; chosen + 1 < members.size(); ++chosen) {
        if (nearest[chosen] > 0.0 && target < nearest[chosen]) break;
        target -= nearest[chosen];
      }
      while (nearest[chosen] <= 0.0) --chosen;  // rounding at the end of the walk
      add(members[chosen]);
    }
    return seeds;
  }

  // Nearest centroid of each member (ties: the first); true when an assignment changed.
  bool Assign(const std::vector<std::uint32_t>& members, const std::vector<std::uint8_t>& centroids,
              int k, std::vector<int>* assignment) const {
    bool changed = false;
    for (std::size_t i = 0; i < members.size(); ++i) {
      int best = 0;
      double best_distance = std::numeric_limits<double>::infinity();
      for (int c = 0; c < k; ++c) {
        const double d =
            set_.SquaredDistance(set_.at(members[i]), &centroids[std::size_t(c) * set_.bytes()]);
        if (d < best_distance) {
          best_distance = d;
          best = c;
        }
      }
      if ((*assignment)[i] != best) changed = true;
      (*assignment)[i] = best;
    }
    return changed;
  }

  const TrainingSet& set_;
  int k_;
  int max_iterations_;
  Draws draws_;
};

// The tree of `set` breadth-first, words numbered in node order, word weights 1.
VocabularyData BuildTree(const TrainingSet& set, const DescriptorSpec& spec,
                         const VocabularyTrainingOptions& options) {
  VocabularyData data;
  data.descriptor = spec;
  data.branching = options.branching;
  data.levels = options.levels;
  data.weighting = options.weighting;
  std::vector<std::uint8_t> centroids(set.bytes(), 0);  // the root's
  std::vector<int> depth{0};
  data.parent.push_back(0);
  struct Pending {
    std::uint32_t node;
    std::vector<std::uint32_t> members;
  };
  std::deque<Pending> queue;
  queue.push_back({0, std::vector<std::uint32_t>(set.count())});
  for (std::uint32_t i = 0; i < set.count(); ++i) queue.front().members[i] = i;
  Splitter splitter(set, options);
  while (!queue.empty()) {
    Pending pending = std::move(queue.front());
    queue.pop_front();
    if (depth[pending.node] >= options.levels || pending.members.size() <= 1) continue;
    std::vector<Cluster> clusters = splitter.Split(pending.members);
    if (clusters.size() <= 1) continue;
    for (Cluster& c : clusters) {
      const auto node = static_cast<std::uint32_t>(data.parent.size());
      data.parent.push_back(pending.node);
      depth.push_back(depth[pending.node] + 1);
      centroids.insert(centroids.end(), c.centroid.begin(), c.centroid.end());
      queue.push_back({node, std::move(c.members)});
    }
  }
  std::vector<bool> inner(data.parent.size(), false);
  for (std::size_t i = 1; i < data.parent.size(); ++i) inner[data.parent[i]] = true;
  data.word.assign(data.parent.size(), -1);
  std::int32_t words = 0;
  for (std::size_t i = 0; i < data.parent.size(); ++i) {
    if (!inner[i]) data.word[i] = words++;
  }
  data.word_weight.assign(words, 1.0f);
  if (spec.metric == DescriptorMetric::kHamming) {
    data.binary = std::move(centroids);
  } else {
    data.real.resize(centroids.size() / sizeof(float));
    std::memcpy(data.real.data(), centroids.data(), centroids.size());
  }
  return data;
}

}  // namespace

void VocabularyTrainingOptions::Check() const {
  const core::Checker check("VocabularyTrainingOptions");
  check(branching >= 2, "branching must be >= 2, got ", branching);
  check(levels >= 1 && levels <= 64, "levels must be in [1, 64], got ", levels);
  check(max_iterations >= 1, "max_iterations must be >= 1, got ", max_iterations);
}

std::string VocabularyTrainingSummary::BriefReport() const {
  return core::StrCat(images, " images, ", descriptors, " descriptors -> ", nodes, " nodes, ",
                      words, " words in ", core::FormatDouble(seconds, 3), " s");
}

Vocabulary TrainVocabulary(const std::vector<cv::Mat>& images, const DescriptorSpec& spec,
                           const VocabularyTrainingOptions& options,
                           VocabularyTrainingSummary* summary) {
  const auto start = core::SteadyClock::now();
  options.Check();
  core::Require(spec.width >= 1, "TrainVocabulary: descriptor width must be >= 1, got ",
                spec.width);
  const TrainingSet set(images, spec);
  core::Require(set.count() <= std::numeric_limits<std::uint32_t>::max(),
                "TrainVocabulary: too many descriptors (", set.count(), ")");
  VocabularyData data = BuildTree(set, spec, options);
  core::Require(data.parent.size() >= 3, "TrainVocabulary: needs at least 2 distinct descriptors (",
                set.count(), " given)");
  Vocabulary vocabulary(std::move(data));
  vocabulary.SetWordWeights(ComputeWordWeights(vocabulary, images));
  if (summary != nullptr) {
    summary->images = static_cast<int>(images.size());
    summary->descriptors = static_cast<long long>(set.count());
    summary->nodes = static_cast<long long>(vocabulary.num_nodes());
    summary->words = static_cast<long long>(vocabulary.num_words());
    summary->seconds = core::SecondsSince(start);
  }
  return vocabulary;
}

std::vector<float> ComputeWordWeights(const Vocabulary& vocabulary,
                                      const std::vector<cv::Mat>& images) {
  const WordWeighting weighting = vocabulary.weighting();
  if (weighting == WordWeighting::kTf || weighting == WordWeighting::kBinary) {
    return std::vector<float>(vocabulary.num_words(), 1.0f);
  }
  const DescriptorSpec& spec = vocabulary.descriptor();
  std::vector<std::uint32_t> images_with_word(vocabulary.num_words(), 0);
  std::vector<frontend::WordId> words;
  for (std::size_t i = 0; i < images.size(); ++i) {
    const cv::Mat& m = images[i];
    if (m.rows == 0) continue;
    core::Require(m.type() == spec.cv_type() && m.cols == spec.width, "ComputeWordWeights: image ",
                  i, " has descriptors of another type or width than ", spec.ToString());
    words.clear();
    for (int r = 0; r < m.rows; ++r) words.push_back(vocabulary.Quantize(m, r, 0));
    std::sort(words.begin(), words.end());
    words.erase(std::unique(words.begin(), words.end()), words.end());
    for (frontend::WordId w : words) ++images_with_word[w];
  }
  const double n = static_cast<double>(images.size());
  std::vector<float> weights(vocabulary.num_words(), 0.0f);
  for (std::size_t w = 0; w < weights.size(); ++w) {
    if (images_with_word[w] > 0) weights[w] = static_cast<float>(std::log(n / images_with_word[w]));
  }
  return weights;
}

}  // namespace cairn::plugins::bow
