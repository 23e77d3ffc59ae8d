// Readers of DBoW2/DBoW3 YAML and ORB-SLAM text vocabularies, and the ORB-SLAM text writer.
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string_view>
#include <unordered_map>
#include <utility>

#include <opencv2/core/persistence.hpp>

#include "cairn/core/check.h"
#include "cairn/core/parse_error.h"
#include "cairn/core/strings.h"
#include "cairn/plugins/bow/vocabulary_io.h"
#include "vocabulary_internal.h"

namespace cairn::plugins::bow {

using frontend::DescriptorMetric;

namespace internal {

std::string ReadFileBytes(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    throw core::ParseError(path, 0,
                           core::StrCat("cannot open the vocabulary (", std::strerror(errno), ")"));
  }
  std::string bytes;
  char buffer[1 << 16];
  std::size_t n = 0;
  if (std::fseek(f, 0, SEEK_END) == 0) {
    const long size = std::ftell(f);
    if (size > 0) bytes.reserve(static_cast<std::size_t>(size));
    std::rewind(f);
  }
  while ((n = std::fread(buffer, 1, sizeof(buffer), f)) > 0) bytes.append(buffer, n);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) throw core::ParseError(path, 0, "read error");
  return bytes;
}

VocabularyData ToBreadthFirst(const ImportedTree& tree) {
  const std::size_t n = tree.id.size();
  const int width = tree.descriptor.width;
  std::unordered_map<std::uint32_t, std::uint32_t> index_of;  // id -> listing index + 1
  index_of.reserve(n + 1);
  index_of[0] = 0;
  for (std::size_t i = 0; i < n; ++i) {
    core::Require(tree.id[i] != 0, "node id 0 is the root and cannot be listed");
    core::Require(index_of.emplace(tree.id[i], std::uint32_t(i + 1)).second, "node id ", tree.id[i],
                  " is listed twice");
  }
  // Children of every node (listing index + 1; 0 = root), in listing order (CSR).
  std::vector<std::uint32_t> parent_of(n);
  std::vector<std::uint32_t> offset(n + 2, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const auto p = index_of.find(tree.parent[i]);
    core::Require(p != index_of.end(), "node ", tree.id[i], " has an unknown parent ",
                  tree.parent[i]);
    parent_of[i] = p->second;
    ++offset[p->second + 1];
  }
  for (std::size_t i = 1; i < offset.size(); ++i) offset[i] += offset[i - 1];
  std::vector<std::uint32_t> children(n);
  std::vector<std::uint32_t> fill(offset.begin(), offset.end() - 1);
  for (std::size_t i = 0; i < n; ++i) children[fill[parent_of[i]]++] = std::uint32_t(i + 1);

  VocabularyData d;
  d.descriptor = tree.descriptor;
  d.branching = tree.branching;
  d.levels = tree.levels;
  d.weighting = tree.weighting;
  std::vector<std::uint32_t> order{0};  // breadth-first, listing index + 1
  std::vector<std::uint32_t> new_index(n + 1, 0);
  order.reserve(n + 1);
  d.parent.push_back(0);
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::uint32_t node = order[k];
    for (std::uint32_t c = offset[node]; c < offset[node + 1]; ++c) {
      new_index[children[c]] = static_cast<std::uint32_t>(order.size());
      d.parent.push_back(static_cast<std::uint32_t>(k));
      order.push_back(children[c]);
    }
  }
  core::Require(order.size() == n + 1, n + 1 - order.size(),
                " nodes are not connected to the root (a cycle in the parent ids)");
  d.word.assign(n + 1, -1);
  std::int32_t num_words = 0;
  for (std::size_t i = 0; i < n; ++i) num_words = std::max(num_words, tree.word[i] + 1);
  d.word_weight.assign(num_words, 0.0f);
  const bool binary = tree.descriptor.metric == DescriptorMetric::kHamming;
  (binary ? d.binary.assign((n + 1) * width, 0) : d.real.assign((n + 1) * width, 0.0f));
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t to = new_index[i + 1];
    d.word[to] = tree.word[i];
    if (tree.word[i] >= 0) d.word_weight[tree.word[i]] = tree.weight[i];
    if (binary) {
      std::memcpy(&d.binary[std::size_t(to) * width], &tree.binary[i * width], width);
    } else {
      std::memcpy(&d.real[std::size_t(to) * width], &tree.real[i * width], width * sizeof(float));
    }
  }
  return d;
}

}  // namespace internal

namespace {

// The numbers of a whitespace-separated string.
std::vector<double> Numbers(const std::string& text) {
  std::vector<double> values;
  const char* p = text.data();
  const char* end = p + text.size();
  while (p < end) {
    while (p < end && (*p == ' ' || *p == '\t')) ++p;
    if (p == end) break;
    double v = 0.0;
    const auto r = std::from_chars(p, end, v);
    if (r.ec != std::errc()) throw std::invalid_argument("not a number in '" + text + "'");
    values.push_back(v);
    p = r.ptr;
  }
  return values;
}

// Appends the descriptor of a DBoW2 / DBoW3 "descriptor" string to `tree`; the first call
// decides between the two and the width.
void AppendYamlDescriptor(const std::string& text, bool first, internal::ImportedTree* tree) {
  const std::vector<double> v = Numbers(text);
  if (first) {
    const bool dbow3 = v.size() >= 3 && v[1] == double(v.size() - 2) && (v[0] == 0 || v[0] == 5);
    tree->descriptor.metric =
        dbow3 && v[0] == 5 ? DescriptorMetric::kL2 : DescriptorMetric::kHamming;
    tree->descriptor.width = static_cast<int>(dbow3 ? v.size() - 2 : v.size());
    core::Require(!v.empty(), "empty descriptor");
  }
  const std::size_t width = tree->descriptor.width;
  const std::size_t skip = v.size() == width + 2 ? 2 : 0;
  core::Require(v.size() == width + skip, "descriptor of ", v.size() - skip, " values, expected ",
                width);
  for (std::size_t k = skip; k < v.size(); ++k) {
    if (tree->descriptor.metric == DescriptorMetric::kL2) {
      tree->real.push_back(static_cast<float>(v[k]));
    } else {
      core::Require(v[k] >= 0 && v[k] <= 255 && v[k] == double(int(v[k])), "descriptor byte ", v[k],
                    " is not in 0..255");
      tree->binary.push_back(static_cast<std::uint8_t>(v[k]));
    }
  }
}

int RequiredInt(const cv::FileNode& parent, const char* key) {
  const cv::FileNode node = parent[key];
  core::Require(node.isInt(), "'", key, "' is missing or not an integer");
  return static_cast<int>(node);
}

WordWeighting WeightingFromCode(int code) {
  core::Require(code >= 0 && code <= 3, "weighting type ", code, " is unknown (0..3)");
  return static_cast<WordWeighting>(code);
}

void RequireL1Scoring(int code) {
  core::Require(code == 0, "scoring type ", code,
                " is not supported (only 0 = L1, DBoW2's default)");
}

internal::ImportedTree ParseDbowYaml(const cv::FileNode& vocabulary) {
  internal::ImportedTree tree;
  tree.branching = RequiredInt(vocabulary, "k");
  tree.levels = RequiredInt(vocabulary, "L");
  RequireL1Scoring(RequiredInt(vocabulary, "scoringType"));
  tree.weighting = WeightingFromCode(RequiredInt(vocabulary, "weightingType"));
  const cv::FileNode nodes = vocabulary["nodes"];
  const cv::FileNode words = vocabulary["words"];
  core::Require(nodes.isSeq() && words.isSeq(), "'nodes' and 'words' must be sequences");
  std::unordered_map<std::uint32_t, std::size_t> listing;  // node id -> index
  int index = 0;
  for (const cv::FileNode node : nodes) {
    try {
      const int id = RequiredInt(node, "nodeId");
      const int parent = RequiredInt(node, "parentId");
      core::Require(id > 0 && parent >= 0, "negative or zero id");
      const cv::FileNode weight = node["weight"];
      core::Require(weight.isReal() || weight.isInt(), "'weight' is missing");
      const cv::FileNode descriptor = node["descriptor"];
      core::Require(descriptor.isString(), "'descriptor' is missing");
      AppendYamlDescriptor(static_cast<std::string>(descriptor), index == 0, &tree);
      listing[static_cast<std::uint32_t>(id)] = tree.id.size();
      tree.id.push_back(static_cast<std::uint32_t>(id));
      tree.parent.push_back(static_cast<std::uint32_t>(parent));
      tree.word.push_back(-1);
      tree.weight.push_back(static_cast<float>(static_cast<double>(weight)));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(core::StrCat("nodes[", index, "]: ", e.what()));
    }
    ++index;
  }
  index = 0;
  for (const cv::FileNode word : words) {
    const int word_id = RequiredInt(word, "wordId");
    const int node_id = RequiredInt(word, "nodeId");
    const auto it = listing.find(static_cast<std::uint32_t>(node_id));
    core::Require(word_id >= 0 && it != listing.end(), "words[", index, "]: word ", word_id,
                  " on unknown node ", node_id);
    tree.word[it->second] = word_id;
    ++index;
  }
  return tree;
}

// Parses one ORB-SLAM node line "parent is_leaf d_0 .. d_{w-1} weight" into `tree` (the first
// line fixes the width). Returns false on a malformed line.
bool ParseOrbSlamNode(std::string_view line, std::uint32_t id, std::int32_t* next_word,
                      internal::ImportedTree* tree) {
  std::vector<std::string_view> tokens;
  std::size_t p = 0;
  while (p < line.size()) {
    while (p < line.size() && (line[p] == ' ' || line[p] == '\t' || line[p] == '\r')) ++p;
    const std::size_t start = p;
    while (p < line.size() && line[p] != ' ' && line[p] != '\t' && line[p] != '\r') ++p;
    if (p > start) tokens.push_back(line.substr(start, p - start));
  }
  if (tree->id.empty()) tree->descriptor.width = static_cast<int>(tokens.size()) - 3;
  if (tree->descriptor.width < 1 || tokens.size() != std::size_t(tree->descriptor.width) + 3) {
    return false;
  }
  auto to_int = [](std::string_view t, long* v) {
    const auto r = std::from_chars(t.data(), t.data() + t.size(), *v);
    return r.ec == std::errc() && r.ptr == t.data() + t.size();
  };
  long parent = 0, leaf = 0, byte = 0;
  if (!to_int(tokens[0], &parent) || !to_int(tokens[1], &leaf) || parent < 0 || leaf < 0 ||
      leaf > 1) {
    return false;
  }
  for (std::size_t k = 2; k + 1 < tokens.size(); ++k) {
    if (!to_int(tokens[k], &byte) || byte < 0 || byte > 255) return false;
    tree->binary.push_back(static_cast<std::uint8_t>(byte));
  }
  double weight = 0.0;
  const std::string_view w = tokens.back();
  const auto r = std::from_chars(w.data(), w.data() + w.size(), weight);
  if (r.ec != std::errc() || r.ptr != w.data() + w.size()) return false;
  tree->id.push_back(id);
  tree->parent.push_back(static_cast<std::uint32_t>(parent));
  tree->word.push_back(leaf == 1 ? (*next_word)++ : -1);
  tree->weight.push_back(static_cast<float>(weight));
  return true;
}

}  // namespace

Vocabulary ReadDbowYaml(const std::string& path, const std::string& descriptor_type) {
  cv::FileStorage storage;
  try {
    if (!storage.open(path, cv::FileStorage::READ)) {
      throw core::ParseError(path, 0, "cannot open the vocabulary (missing or unreadable)");
    }
  } catch (const cv::Exception& e) {
    throw core::ParseError(path, 0,
                           core::StrCat("not a DBoW2/DBoW3 YAML vocabulary (OpenCV: ", e.msg, ")"));
  }
  try {
    const cv::FileNode vocabulary = storage["vocabulary"];
    core::Require(vocabulary.isMap(), "no 'vocabulary' mapping (not a DBoW2/DBoW3 file)");
    internal::ImportedTree tree = ParseDbowYaml(vocabulary);
    tree.descriptor.type = descriptor_type;
    return Vocabulary(internal::ToBreadthFirst(tree));
  } catch (const std::invalid_argument& e) {
    throw core::ParseError(path, 0, e.what());
  } catch (const cv::Exception& e) {
    throw core::ParseError(path, 0, core::StrCat("malformed DBoW YAML (OpenCV: ", e.msg, ")"));
  }
}

Vocabulary ReadOrbSlamText(const std::string& path, const std::string& descriptor_type) {
  const std::string text = internal::ReadFileBytes(path);
  internal::ImportedTree tree;
  tree.descriptor.type = descriptor_type;
  std::size_t line_start = 0;
  std::size_t line_number = 0;
  std::int32_t next_word = 0;
  while (line_start < text.size()) {
    std::size_t line_end = text.find('\n', line_start);
    if (line_end == std::string::npos) line_end = text.size();
    const std::string_view line(text.data() + line_start, line_end - line_start);
    line_start = line_end + 1;
    ++line_number;
    if (line_number == 1) {
      int k = 0, levels = 0, scoring = 0, weighting = 0;
      if (std::sscanf(std::string(line).c_str(), "%d %d %d %d", &k, &levels, &scoring,
                      &weighting) != 4) {
        throw core::ParseError(path, 1, "expected 'k L scoring weighting' (ORBvoc.txt header)");
      }
      try {
        RequireL1Scoring(scoring);
        tree.weighting = WeightingFromCode(weighting);
      } catch (const std::invalid_argument& e) {
        throw core::ParseError(path, 1, e.what());
      }
      tree.branching = k;
      tree.levels = levels;
      continue;
    }
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    if (!ParseOrbSlamNode(line, static_cast<std::uint32_t>(tree.id.size() + 1), &next_word,
                          &tree)) {
      throw core::ParseError(path, line_number,
                             core::StrCat("expected 'parent_id is_leaf ", tree.descriptor.width,
                                          " descriptor bytes weight'"));
    }
  }
  if (line_number == 0) throw core::ParseError(path, 0, "empty file (no ORBvoc.txt header)");
  try {
    return Vocabulary(internal::ToBreadthFirst(tree));
  } catch (const std::invalid_argument& e) {
    throw core::ParseError(path, 0, e.what());
  }
}

std::string FormatOrbSlamText(const Vocabulary& vocabulary) {
  core::Require(vocabulary.descriptor().metric == DescriptorMetric::kHamming,
                "FormatOrbSlamText: the ORB-SLAM text format holds binary descriptors only");
  std::string out = core::StrCat(vocabulary.branching(), " ", vocabulary.levels(), " 0 ",
                                 static_cast<int>(vocabulary.weighting()), "\n");
  out.reserve(vocabulary.num_nodes() * (vocabulary.descriptor().width * 4 + 24));
  const int width = vocabulary.descriptor().width;
  char number[32];
  for (frontend::VocabularyNodeId node = 1; node < vocabulary.num_nodes(); ++node) {
    const bool leaf = vocabulary.is_word(node);
    out += std::to_string(vocabulary.parent(node));
    out += leaf ? " 1" : " 0";
    const std::uint8_t* d = vocabulary.binary_centroid(node);
    for (int k = 0; k < width; ++k) {
      out += ' ';
      out += std::to_string(d[k]);
    }
    const float weight = leaf ? vocabulary.word_weight(vocabulary.data().word[node]) : 0.0f;
    std::snprintf(number, sizeof(number), " %.9g\n", weight);
    out += number;
  }
  return out;
}

}  // namespace cairn::plugins::bow
