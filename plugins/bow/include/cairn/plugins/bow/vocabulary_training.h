// Training of a vocabulary tree by hierarchical k-means (DBoW2's HKmeans; Nister and Stewenius,
// CVPR 2006), with k-means++ seeding (Arthur and Vassilvitskii, SODA 2007).
//
// The descriptors of all training images are clustered into k groups, each group again into k,
// down to L levels below the root, breadth-first. A group of at most k distinct descriptors
// gets one child per distinct descriptor; a group of one distinct descriptor, or one at depth L,
// is a leaf (a word). Each k-means runs Lloyd iterations from the k-means++ seeds (next seed
// drawn with probability proportional to the squared distance to the nearest seed) until no
// assignment changes or `max_iterations`. Distances: Hamming bits for binary descriptors
// (centroid = per-bit majority, a bit set when more than half the members have it, as DBoW2),
// Euclidean for float ones (centroid = mean). Empty clusters are dropped.
// Words are numbered in breadth-first order; weights per WordWeighting (vocabulary.h): for kTfIdf
// and kIdf, idf_w = log(N / n_w) counted by quantising every training image with the final tree.
// Deterministic for a seed (own uniform draws from std::mt19937_64, identical on every platform).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/plugins/bow/vocabulary.h"

namespace cairn::plugins::bow {

struct VocabularyTrainingOptions {
  int branching = 10;       // k, >= 2
  int levels = 6;           // L, in [1, 64]
  int max_iterations = 10;  // Lloyd iterations per k-means, >= 1
  std::uint64_t seed = 0;   // of the k-means++ draws
  WordWeighting weighting = WordWeighting::kTfIdf;

  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

struct VocabularyTrainingSummary {
  int images = 0;             // training images (non-empty or not)
  long long descriptors = 0;  // descriptors clustered
  long long nodes = 0;        // nodes of the tree, the root included
  long long words = 0;
  double seconds = 0.0;  // wall-clock training time

  // "300 images, 150000 descriptors -> 111111 nodes, 100000 words in 12.3 s".
  std::string BriefReport() const;
};

// Trains a vocabulary for descriptors of `spec` from `images` (one matrix per training image,
// rows of spec.cv_type() and spec.width columns; empty matrices allowed). Throws
// std::invalid_argument for bad options, a matrix of another type or width (naming its index),
// or fewer than 2 distinct descriptors in all.
Vocabulary TrainVocabulary(const std::vector<cv::Mat>& images, const DescriptorSpec& spec,
                           const VocabularyTrainingOptions& options = VocabularyTrainingOptions(),
                           VocabularyTrainingSummary* summary = nullptr);

// Word weights of `vocabulary` from `images` per vocabulary.weighting() (above); for training
// and for re-weighting a vocabulary on other images.
std::vector<float> ComputeWordWeights(const Vocabulary& vocabulary,
                                      const std::vector<cv::Mat>& images);

}  // namespace cairn::plugins::bow
