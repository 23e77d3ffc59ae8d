#include "cairn/plugins/bow/vocabulary.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "cairn/core/check.h"
#include "cairn/core/descriptor_distance.h"
#include "cairn/core/enum_names.h"
#include "cairn/core/strings.h"

namespace cairn::plugins::bow {

using frontend::DescriptorMetric;
using frontend::VocabularyNodeId;
using frontend::WordId;

namespace {

constexpr core::EnumNames<WordWeighting, 4> kWeightingNames("word weighting",
                                                            {{{WordWeighting::kTfIdf, "tf_idf"},
                                                              {WordWeighting::kTf, "tf"},
                                                              {WordWeighting::kIdf, "idf"},
                                                              {WordWeighting::kBinary, "binary"}}});

constexpr int kMaxLevels = 64;
constexpr std::uint32_t kNoNode = std::numeric_limits<std::uint32_t>::max();

float SquaredL2(const float* a, const float* b, int n) {
  float s = 0.0f;
  for (int i = 0; i < n; ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return s;
}

std::string CvTypeName(const cv::Mat& m) {
  if (m.channels() != 1) return core::StrCat(m.channels(), "-channel");
  if (m.depth() == CV_8U) return "CV_8U";
  if (m.depth() == CV_32F) return "CV_32F";
  return core::StrCat("OpenCV depth ", m.depth());
}

// Groups sorted (key, feature) pairs by key, calling emit(key, first, last) for each run.
template <typename Key, typename Emit>
void ForEachRun(const std::vector<std::pair<Key, int>>& sorted, Emit emit) {
  std::size_t begin = 0;
  while (begin < sorted.size()) {
    std::size_t end = begin + 1;
    while (end < sorted.size() && sorted[end].first == sorted[begin].first) ++end;
    emit(sorted[begin].first, begin, end);
    begin = end;
  }
}

}  // namespace

const char* ToString(WordWeighting weighting) { return kWeightingNames.ToString(weighting); }
WordWeighting WordWeightingFromString(const std::string& name) {
  return kWeightingNames.FromString(name);
}

int DescriptorSpec::bytes() const {
  return metric == DescriptorMetric::kHamming ? width : width * static_cast<int>(sizeof(float));
}
int DescriptorSpec::cv_type() const {
  return metric == DescriptorMetric::kHamming ? CV_8U : CV_32F;
}
std::string DescriptorSpec::ToString() const {
  return core::StrCat(type.empty() ? "any type" : type, ", ", frontend::ToString(metric), ", ",
                      width, metric == DescriptorMetric::kHamming ? " bytes" : " floats");
}
bool DescriptorSpec::operator==(const DescriptorSpec& o) const {
  return metric == o.metric && width == o.width && type == o.type;
}

Vocabulary::Vocabulary(VocabularyData data) : data_(std::move(data)) {
  const core::Checker check("vocabulary");
  const DescriptorSpec& spec = data_.descriptor;
  check(spec.width >= 1, "descriptor width must be >= 1, got ", spec.width);
  check(data_.branching >= 2, "branching factor k must be >= 2, got ", data_.branching);
  check(data_.levels >= 1 && data_.levels <= kMaxLevels, "levels L must be in [1, ", kMaxLevels,
        "], got ", data_.levels);
  const std::size_t n = data_.parent.size();
  check(n >= 2, "needs the root and at least one word, got ", n, " nodes");
  check(n < kNoNode, "too many nodes (", n, ")");
  check(data_.word.size() == n, "has ", n, " parents but ", data_.word.size(), " word entries");
  const std::size_t elements = n * static_cast<std::size_t>(spec.width);
  const bool binary = spec.metric == DescriptorMetric::kHamming;
  check((binary ? data_.binary.size() : data_.real.size()) == elements &&
            (binary ? data_.real.empty() : data_.binary.empty()),
        "centroid array must hold ", n, " x ", spec.width, " ", binary ? "bytes" : "floats");
  check(data_.parent[0] == 0, "node 0 must be the root (its parent 0), got ", data_.parent[0]);

  first_child_.assign(n, 0);
  num_children_.assign(n, 0);
  depth_.assign(n, 0);
  for (std::size_t i = 1; i < n; ++i) {
    const std::uint32_t p = data_.parent[i];
    check(p < i, "node ", i, " has parent ", p, " (parents must come first)");
    check(p >= data_.parent[i - 1] || i == 1, "node ", i, " breaks breadth-first order (parent ", p,
          " after ", data_.parent[i - 1], ")");
    if (num_children_[p]++ == 0) first_child_[p] = static_cast<std::uint32_t>(i);
    check(num_children_[p] <= static_cast<std::uint32_t>(data_.branching), "node ", p,
          " has more than k = ", data_.branching, " children");
    depth_[i] = static_cast<std::uint8_t>(depth_[p] + 1);
    check(depth_[i] <= data_.levels, "node ", i, " is deeper than L = ", data_.levels);
  }
  const std::size_t num_words = data_.word_weight.size();
  word_node_.assign(num_words, kNoNode);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t w = data_.word[i];
    if (num_children_[i] > 0) {
      check(w == -1, "inner node ", i, " has word ", w, " (words are leaves)");
      continue;
    }
    check(w >= 0 && static_cast<std::size_t>(w) < num_words, "leaf ", i, " has word ", w,
          ", outside [0, ", num_words, ")");
    check(word_node_[w] == kNoNode, "word ", w, " is on two leaves (", word_node_[w], ", ", i, ")");
    word_node_[w] = static_cast<std::uint32_t>(i);
  }
  for (std::size_t w = 0; w < num_words; ++w) {
    check(word_node_[w] != kNoNode, "word ", w, " is on no leaf");
    const float weight = data_.word_weight[w];
    check(std::isfinite(weight) && weight >= 0.0f, "weight of word ", w,
          " must be finite and >= 0, got ", weight);
  }
}

VocabularyNodeId Vocabulary::parent(VocabularyNodeId node) const { return data_.parent.at(node); }
VocabularyNodeId Vocabulary::first_child(VocabularyNodeId node) const {
  return first_child_.at(node);
}
int Vocabulary::num_children(VocabularyNodeId node) const {
  return static_cast<int>(num_children_.at(node));
}
int Vocabulary::depth(VocabularyNodeId node) const { return depth_.at(node); }
VocabularyNodeId Vocabulary::word_node(WordId word) const { return word_node_.at(word); }
float Vocabulary::word_weight(WordId word) const { return data_.word_weight.at(word); }
const std::uint8_t* Vocabulary::binary_centroid(VocabularyNodeId node) const {
  return data_.binary.data() + static_cast<std::size_t>(node) * data_.descriptor.width;
}
const float* Vocabulary::real_centroid(VocabularyNodeId node) const {
  return data_.real.data() + static_cast<std::size_t>(node) * data_.descriptor.width;
}

WordId Vocabulary::Quantize(const cv::Mat& descriptors, int row, int level,
                            VocabularyNodeId* node_at_level) const {
  const int width = data_.descriptor.width;
  const bool binary = data_.descriptor.metric == DescriptorMetric::kHamming;
  std::uint32_t node = 0;
  std::uint32_t at_level = 0;
  while (num_children_[node] > 0) {
    const std::uint32_t first = first_child_[node];
    const std::uint32_t count = num_children_[node];
    std::uint32_t best = first;
    if (binary) {
      const std::uint8_t* d = descriptors.ptr<std::uint8_t>(row);
      int best_distance = std::numeric_limits<int>::max();
      for (std::uint32_t c = first; c < first + count; ++c) {
        const int distance = core::HammingDistance(d, binary_centroid(c), width);
        if (distance < best_distance) {
          best_distance = distance;
          best = c;
        }
      }
    } else {
      const float* d = descriptors.ptr<float>(row);
      float best_distance = std::numeric_limits<float>::infinity();
      for (std::uint32_t c = first; c < first + count; ++c) {
        const float distance = SquaredL2(d, real_centroid(c), width);
        if (distance < best_distance) {
          best_distance = distance;
          best = c;
        }
      }
    }
    node = best;
    if (depth_[node] == level) at_level = node;
  }
  if (depth_[node] < level) at_level = node;
  if (node_at_level != nullptr) *node_at_level = at_level;
  return static_cast<WordId>(data_.word[node]);
}

frontend::PlaceDescription Vocabulary::Describe(const cv::Mat& descriptors,
                                                int direct_index_level) const {
  const DescriptorSpec& spec = data_.descriptor;
  frontend::PlaceDescription out;
  if (descriptors.rows == 0) return out;
  core::Require(descriptors.type() == spec.cv_type() && descriptors.cols == spec.width,
                "vocabulary (", spec.ToString(), "): descriptors are ", CvTypeName(descriptors),
                " with ", descriptors.cols, " columns");
  core::Require(direct_index_level >= 0, "direct index level must be >= 0, got ",
                direct_index_level);
  const int n = descriptors.rows;
  std::vector<std::pair<WordId, int>> words(n);
  std::vector<std::pair<VocabularyNodeId, int>> nodes(n);
  for (int r = 0; r < n; ++r) {
    VocabularyNodeId node = 0;
    words[r] = {Quantize(descriptors, r, direct_index_level, &node), r};
    nodes[r] = {node, r};
  }
  std::sort(words.begin(), words.end());
  std::sort(nodes.begin(), nodes.end());

  const bool accumulate =
      data_.weighting == WordWeighting::kTfIdf || data_.weighting == WordWeighting::kTf;
  std::vector<double> values;
  double total = 0.0;
  ForEachRun(words, [&](WordId w, std::size_t first, std::size_t last) {
    const double weight = data_.word_weight[w];
    if (weight <= 0.0) return;
    const double value = accumulate ? weight * static_cast<double>(last - first) : weight;
    out.words.push_back({w, 0.0f});
    values.push_back(value);
    total += value;
  });
  for (std::size_t i = 0; i < values.size(); ++i) {
    out.words[i].weight = static_cast<float>(values[i] / total);
  }
  ForEachRun(nodes, [&](VocabularyNodeId node, std::size_t first, std::size_t last) {
    frontend::NodeFeatures group{node, {}};
    group.features.reserve(last - first);
    for (std::size_t i = first; i < last; ++i) group.features.push_back(nodes[i].second);
    out.features_by_node.push_back(std::move(group));
  });
  out.num_features = n;
  return out;
}

void Vocabulary::SetWordWeights(std::vector<float> weights) {
  core::Require(weights.size() == num_words(), "vocabulary: ", weights.size(), " word weights for ",
                num_words(), " words");
  for (std::size_t w = 0; w < weights.size(); ++w) {
    core::Require(std::isfinite(weights[w]) && weights[w] >= 0.0f, "vocabulary: weight of word ", w,
                  " must be finite and >= 0, got ", weights[w]);
  }
  data_.word_weight = std::move(weights);
}

std::string Vocabulary::BriefReport() const {
  return core::StrCat("k=", branching(), " L=", levels(), ", ", num_nodes(), " nodes, ",
                      num_words(), " words, ", descriptor().ToString(), ", ",
                      ToString(weighting()));
}

}  // namespace cairn::plugins::bow
