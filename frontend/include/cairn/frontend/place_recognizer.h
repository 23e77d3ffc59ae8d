// PlaceRecognizer: the plugin interface of place recognition (loop detection, relocalisation).
//
// A recognizer turns the features of one image into a PlaceDescription and keeps a database of
// the keyframes' descriptions that it can query for the keyframes most similar to a new image.
//
// The bag-of-words model (DBoW2; Galvez-Lopez and Tardos, "Bags of Binary Words for Fast Place
// Recognition in Image Sequences", T-RO 2012) that the "bow" plugin implements:
//  - a vocabulary tree quantises each descriptor to a word w (a leaf) and to its ancestor node at
//    a chosen level (the direct index, for guided matching between two images);
//  - the description of an image is the sparse vector v with v_w = sum of idf_w over its features
//    of word w (TF-IDF: idf_w = log(N / n_w) over N training images, n_w of which contain w),
//    normalised to |v|_1 = 1;
//  - the similarity of two descriptions is the L1 score s(a, b) = 1 - 0.5 |a - b|_1, in [0, 1]
//    (1: the same word distribution; 0: no word in common). For L1-normalised non-negative
//    vectors s(a, b) = sum_w min(a_w, b_w) over the words both contain.
// Scores are comparable only between descriptions of one recognizer (one vocabulary); they are
// unitless.
//
// Thread safety: Describe and Score are const and safe from any number of threads. The database
// (Add, Erase, Query, Find, size) is safe from several threads at once (a reader-writer lock:
// Query and Find share it, Add and Erase take it alone), so that the loop closer and the tracking
// thread's relocalisation query one recognizer.
//
// Created by name through the registry (registry.h); implementations live in plugins/<name>/.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cairn/backend/map.h"
#include "cairn/frontend/features.h"

namespace cairn::frontend {

using WordId = std::uint32_t;
using VocabularyNodeId = std::uint32_t;

// One non-zero entry of a bag-of-words vector.
struct WordWeight {
  WordId word = 0;
  float weight = 0.0f;  // > 0
  bool operator==(const WordWeight& o) const { return word == o.word && weight == o.weight; }
};

// The features of one image under one vocabulary node (direct index).
struct NodeFeatures {
  VocabularyNodeId node = 0;
  std::vector<int> features;  // indices into the FeatureSet, ascending
  bool operator==(const NodeFeatures& o) const { return node == o.node && features == o.features; }
};

// What a recognizer knows of one image.
struct PlaceDescription {
  // Sparse bag-of-words vector: sorted by word, no duplicates, weights > 0 summing to 1 (or
  // empty when no feature reached a word of non-zero weight).
  std::vector<WordWeight> words;
  // Direct index: for each vocabulary node at the recognizer's direct-index level that a feature
  // passed through, the indices of those features; sorted by node. Two images' features under
  // the same node are the candidates of guided matching (ORB-SLAM's SearchByBoW).
  std::vector<NodeFeatures> features_by_node;
  // Number of features described (FeatureSet::size()).
  int num_features = 0;

  bool empty() const { return words.empty(); }
  // Throws std::invalid_argument unless `words` is sorted, unique, positive and L1-normalised
  // (to 1e-4) and `features_by_node` is sorted by node with indices in [0, num_features).
  void Check() const;
};

// sum_w min(a_w, b_w) = 1 - 0.5 |a - b|_1 for L1-normalised vectors, in [0, 1]; 0 when either is
// empty. Linear in a.words.size() + b.words.size().
double L1Score(const PlaceDescription& a, const PlaceDescription& b);

// The number of words a and b have in common.
int SharedWords(const PlaceDescription& a, const PlaceDescription& b);

// One answer of a database query.
struct PlaceCandidate {
  backend::KeyframeId keyframe_id = -1;
  double score = 0.0;    // Score(query, keyframe) in [0, 1]
  int shared_words = 0;  // words the query and the keyframe have in common (>= 1)
};

struct PlaceQueryOptions {
  int max_results = 10;      // most candidates returned, best first; >= 1
  double min_score = 0.0;    // drop candidates scoring below, in [0, 1]
  int min_shared_words = 1;  // drop candidates with fewer words in common, >= 1
  // Drop candidates sharing fewer than this fraction of the best candidate's shared words
  // (ORB-SLAM: 0.8), in [0, 1]; 0 keeps all.
  double min_shared_words_fraction = 0.0;
  // Keyframes for which it returns true are never candidates (e.g. the query's covisible
  // keyframes). Called under the database's read lock: it must not call the recognizer.
  std::function<bool(backend::KeyframeId)> exclude;

  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

class PlaceRecognizer {
 public:
  static constexpr const char* kPluginKind = "place recognizer";  // registry.h
  virtual ~PlaceRecognizer() = default;

  // The description of `features`. Throws std::invalid_argument (naming the recognizer and its
  // vocabulary) when the set's metric, descriptor width or descriptor type is not the one the
  // recognizer was built for, or the set is inconsistent (FeatureSet::Check). An empty set gives
  // an empty description.
  virtual PlaceDescription Describe(const FeatureSet& features) const = 0;

  // Throws std::invalid_argument (naming the recognizer's vocabulary) unless Describe accepts
  // features of descriptor `type` (FeatureSet::descriptor_type; empty: any), `metric` and
  // `width` (descriptor columns): for a check at start-up, before the first keyframe.
  virtual void CheckDescriptor(const std::string& type, DescriptorMetric metric,
                               int width) const = 0;

  // Similarity of two descriptions of this recognizer, in [0, 1], larger = more similar.
  virtual double Score(const PlaceDescription& a, const PlaceDescription& b) const = 0;

  // Database. Add stores `description` (Check()ed) for keyframe `id`; throws
  // std::invalid_argument when `id` is already stored or a word is not in the vocabulary.
  virtual void Add(backend::KeyframeId id, PlaceDescription description) = 0;
  // Removes keyframe `id`; false when it was not stored.
  virtual bool Erase(backend::KeyframeId id) = 0;
  // The stored keyframes sharing at least one word with `query`, best score first (ties: smaller
  // id first), filtered by `options`. Scores equal Score(query, stored description) exactly.
  virtual std::vector<PlaceCandidate> Query(
      const PlaceDescription& query,
      const PlaceQueryOptions& options = PlaceQueryOptions()) const = 0;
  // The stored description of `id`, or nullptr when it is not stored.
  virtual std::shared_ptr<const PlaceDescription> Find(backend::KeyframeId id) const = 0;
  // Number of stored keyframes.
  virtual std::size_t size() const = 0;

  // The registry name of the plugin ("bow").
  virtual std::string name() const = 0;
};

}  // namespace cairn::frontend
