// Shared helpers of the bow plugin tests: seeded random descriptors, a hand-built vocabulary
// with known answers, and scratch files.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "cairn/frontend/features.h"
#include "cairn/plugins/bow/vocabulary.h"

namespace cairn::plugins::bow::test {

// `rows` random binary descriptors of `width` bytes.
inline cv::Mat RandomBinary(int rows, int width, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  cv::Mat m(rows, width, CV_8U);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < width; ++c) m.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(rng());
  }
  return m;
}

// `rows` copies of `center` (one row) with `flips` random bits flipped each.
inline cv::Mat NoisyCopies(const cv::Mat& center, int rows, int flips, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  cv::Mat m(rows, center.cols, CV_8U);
  for (int r = 0; r < rows; ++r) {
    center.copyTo(m.row(r));
    for (int f = 0; f < flips; ++f) {
      const auto bit = static_cast<int>(rng() % (center.cols * 8));
      m.at<std::uint8_t>(r, bit / 8) ^= static_cast<std::uint8_t>(1u << (bit % 8));
    }
  }
  return m;
}

// A FeatureSet of binary `descriptors` (type "orb"), keypoints on a row of a 640 x 480 image.
inline frontend::FeatureSet BinaryFeatures(const cv::Mat& descriptors,
                                           const std::string& type = "orb") {
  frontend::FeatureSet set;
  set.descriptors = descriptors.clone();
  set.metric = frontend::DescriptorMetric::kHamming;
  set.descriptor_type = type;
  set.image_size = cv::Size(640, 480);
  for (int i = 0; i < descriptors.rows; ++i) {
    frontend::Keypoint k;
    k.x = static_cast<float>(i % 640);
    k.y = 10.0f;
    set.keypoints.push_back(k);
  }
  return set;
}

// k = 2, L = 2, one-byte descriptors ("tiny"):
//   node 0 root; 1 A = 0x00, 2 B = 0xFF; 3 A0 = 0x00, 4 A1 = 0x0F (children of A);
//   5 B0 = 0xF0, 6 B1 = 0xFF (children of B). Words 0..3 on nodes 3..6 with weights
//   1, 2, 0.5, 0 (word 3 is ignored), TF-IDF.
inline Vocabulary TinyVocabulary() {
  VocabularyData d;
  d.descriptor = {frontend::DescriptorMetric::kHamming, 1, "tiny"};
  d.branching = 2;
  d.levels = 2;
  d.weighting = WordWeighting::kTfIdf;
  d.parent = {0, 0, 0, 1, 1, 2, 2};
  d.word = {-1, -1, -1, 0, 1, 2, 3};
  d.word_weight = {1.0f, 2.0f, 0.5f, 0.0f};
  d.binary = {0x00, 0x00, 0xFF, 0x00, 0x0F, 0xF0, 0xFF};
  return Vocabulary(d);
}

// One-column CV_8U matrix of `bytes`.
inline cv::Mat Bytes(const std::vector<std::uint8_t>& bytes) {
  cv::Mat m(static_cast<int>(bytes.size()), 1, CV_8U);
  for (std::size_t i = 0; i < bytes.size(); ++i)
    m.at<std::uint8_t>(static_cast<int>(i), 0) = bytes[i];
  return m;
}

// A path in the test's temporary folder.
inline std::string ScratchPath(const std::string& name) {
  const testing::TestInfo* info = testing::UnitTest::GetInstance()->current_test_info();
  return testing::TempDir() + "cairn_bow_" + info->name() + "_" + name;
}

}  // namespace cairn::plugins::bow::test
