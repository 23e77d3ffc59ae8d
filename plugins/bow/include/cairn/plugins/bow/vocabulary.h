// Vocabulary: a hierarchical k-means tree of descriptors whose leaves are the visual words
// (DBoW2; Nister and Stewenius, "Scalable Recognition with a Vocabulary Tree", CVPR 2006).
//
// Tree: node 0 is the root (depth 0, no descriptor); every other node has a centroid descriptor
// and a parent; a node has at most `branching` children, the tree at most `levels` levels below
// the root. The leaves, and only they, are the words, numbered 0 .. num_words - 1.
// Quantising a descriptor descends from the root, at each node to the child whose centroid is
// nearest (Hamming bits for binary descriptors, Euclidean distance for float ones; ties: the
// first child), down to a leaf: its word. The node passed at depth `level` is the direct-index
// node of that level (the leaf itself when the branch ends above that level).
//
// Word weights (`WordWeighting`, DBoW2's weighting types): kTfIdf and kIdf weigh word w by
// idf_w = log(N / n_w) over the N training images, n_w of which contain w (0 when n_w = 0 or
// n_w = N: such words are ignored); kTf and kBinary weigh every word 1. A description sums
// the weights of its features' words (kTfIdf, kTf) or counts each word once (kIdf, kBinary)
// and is L1-normalised (place_recognizer.h).
//
// Storage: flat arrays in breadth-first order (children of a node are consecutive and nodes are
// sorted by parent), no per-node allocation; immutable after construction, so const methods are
// safe from any number of threads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/frontend/features.h"
#include "cairn/frontend/place_recognizer.h"

namespace cairn::plugins::bow {

// DBoW2's weighting types, with its numbers (0..3) in DBoW2 and ORB-SLAM files.
enum class WordWeighting { kTfIdf = 0, kTf = 1, kIdf = 2, kBinary = 3 };
const char* ToString(WordWeighting weighting);  // "tf_idf", "tf", "idf", "binary"
WordWeighting WordWeightingFromString(const std::string& name);

// The descriptors a vocabulary quantises.
struct DescriptorSpec {
  frontend::DescriptorMetric metric = frontend::DescriptorMetric::kHamming;
  int width = 32;            // elements per descriptor: bytes (kHamming) or floats (kL2); >= 1
  std::string type = "orb";  // FeatureSet::descriptor_type; empty: any

  int bytes() const;             // bytes per descriptor
  int cv_type() const;           // CV_8U or CV_32F
  std::string ToString() const;  // "orb, hamming, 32 bytes"
  bool operator==(const DescriptorSpec& o) const;
};

// The arrays of a vocabulary (what readers and the trainer fill), breadth-first as above.
struct VocabularyData {
  DescriptorSpec descriptor;
  int branching = 10;  // k
  int levels = 6;      // L
  WordWeighting weighting = WordWeighting::kTfIdf;
  std::vector<std::uint32_t> parent;  // per node; parent[0] == 0 (root), parent[i] < i
  std::vector<std::int32_t> word;     // per node: its word id, -1 for inner nodes
  std::vector<float> word_weight;     // per word, finite and >= 0
  // Centroids, node-major: num_nodes * descriptor.width elements of binary (kHamming) or real
  // (kL2); the root's entries are ignored (zeros).
  std::vector<std::uint8_t> binary;
  std::vector<float> real;
};

class Vocabulary {
 public:
  // Checks `data` (layout above: parents sorted, children <= branching, depth <= levels, leaves
  // are exactly the words 0..W-1, descriptor array sizes) and builds the child index. Throws
  // std::invalid_argument "vocabulary: ..." naming the first violation.
  explicit Vocabulary(VocabularyData data);

  const DescriptorSpec& descriptor() const { return data_.descriptor; }
  int branching() const { return data_.branching; }
  int levels() const { return data_.levels; }
  WordWeighting weighting() const { return data_.weighting; }
  std::size_t num_nodes() const { return data_.parent.size(); }
  std::size_t num_words() const { return word_node_.size(); }
  const VocabularyData& data() const { return data_; }

  // Tree queries (node ids are indices in [0, num_nodes)).
  frontend::VocabularyNodeId parent(frontend::VocabularyNodeId node) const;
  frontend::VocabularyNodeId first_child(frontend::VocabularyNodeId node) const;
  int num_children(frontend::VocabularyNodeId node) const;
  int depth(frontend::VocabularyNodeId node) const;
  bool is_word(frontend::VocabularyNodeId node) const { return data_.word[node] >= 0; }
  frontend::VocabularyNodeId word_node(frontend::WordId word) const;
  float word_weight(frontend::WordId word) const;
  // Centroid of `node` (binary: `width` bytes; real: `width` floats).
  const std::uint8_t* binary_centroid(frontend::VocabularyNodeId node) const;
  const float* real_centroid(frontend::VocabularyNodeId node) const;

  // The word of descriptor row `row` of `descriptors` (descriptor().cv_type(), width columns;
  // not checked here), and its node at depth `level` (>= 0) in *node_at_level when non-null.
  frontend::WordId Quantize(const cv::Mat& descriptors, int row, int level,
                            frontend::VocabularyNodeId* node_at_level = nullptr) const;

  // The bag-of-words vector and direct index (at depth `direct_index_level`) of `descriptors`
  // (rows of descriptor().cv_type() and width, checked: std::invalid_argument on a mismatch).
  frontend::PlaceDescription Describe(const cv::Mat& descriptors, int direct_index_level) const;

  // Replaces the word weights (size num_words(), finite, >= 0); for training.
  void SetWordWeights(std::vector<float> weights);

  // "k=10 L=6, 1111111 nodes, 1000000 words, orb, hamming, 32 bytes, tf_idf".
  std::string BriefReport() const;

 private:
  VocabularyData data_;
  std::vector<std::uint32_t> first_child_;
  std::vector<std::uint32_t> num_children_;
  std::vector<std::uint8_t> depth_;
  std::vector<std::uint32_t> word_node_;
};

}  // namespace cairn::plugins::bow
