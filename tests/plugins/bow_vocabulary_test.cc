// The bow plugin's vocabulary: quantisation and descriptions against hand-computed answers,
// hierarchical k-means training on data with known clusters, determinism, TF-IDF weights.
#include "cairn/plugins/bow/vocabulary.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "bow_test_utils.h"
#include "cairn/frontend/place_recognizer.h"
#include "cairn/plugins/bow/vocabulary_training.h"

namespace cairn::plugins::bow {
namespace {

using frontend::NodeFeatures;
using frontend::PlaceDescription;
using frontend::WordWeight;
using ::testing::HasSubstr;

TEST(BowVocabularyTest, TinyVocabularyQuantisesToTheNearestChildAtEachLevel) {
  const Vocabulary v = test::TinyVocabulary();
  EXPECT_EQ(v.num_nodes(), 7u);
  EXPECT_EQ(v.num_words(), 4u);
  EXPECT_EQ(v.first_child(0), 1u);
  EXPECT_EQ(v.first_child(2), 5u);
  EXPECT_EQ(v.depth(6), 2);
  // byte -> (word, node at level 1): 0x01 is nearer A (1 bit) than B (7), then A0 (1) than A1 (3).
  const cv::Mat d = test::Bytes({0x00, 0x01, 0x0E, 0xF1, 0xFF});
  const std::vector<std::pair<frontend::WordId, frontend::VocabularyNodeId>> expected = {
      {0, 1}, {0, 1}, {1, 1}, {2, 2}, {3, 2}};
  for (int r = 0; r < d.rows; ++r) {
    frontend::VocabularyNodeId node = 99;
    EXPECT_EQ(v.Quantize(d, r, 1, &node), expected[r].first) << "row " << r;
    EXPECT_EQ(node, expected[r].second) << "row " << r;
  }
  frontend::VocabularyNodeId root = 99;
  v.Quantize(d, 0, 0, &root);
  EXPECT_EQ(root, 0u);
}

TEST(BowVocabularyTest, DescribeAndScoreMatchHandComputedValues) {
  const Vocabulary v = test::TinyVocabulary();
  // Words 0, 0, 1, 2, 3: tf-idf sums 2 * 1, 1 * 2, 1 * 0.5 (word 3 weighs 0) over 4.5.
  const PlaceDescription a = v.Describe(test::Bytes({0x00, 0x01, 0x0E, 0xF1, 0xFF}), 1);
  ASSERT_EQ(a.words.size(), 3u);
  EXPECT_EQ(a.words[0].word, 0u);
  EXPECT_FLOAT_EQ(a.words[0].weight, 2.0f / 4.5f);
  EXPECT_EQ(a.words[1].word, 1u);
  EXPECT_FLOAT_EQ(a.words[1].weight, 2.0f / 4.5f);
  EXPECT_EQ(a.words[2].word, 2u);
  EXPECT_FLOAT_EQ(a.words[2].weight, 0.5f / 4.5f);
  EXPECT_EQ(a.num_features, 5);
  EXPECT_EQ(a.features_by_node,
            (std::vector<NodeFeatures>{{1, {0, 1, 2}}, {2, {3, 4}}}));  // level 1: A and B
  EXPECT_NO_THROW(a.Check());
  // Level 2: the leaves themselves.
  EXPECT_EQ(v.Describe(test::Bytes({0x00, 0x01, 0x0E, 0xF1, 0xFF}), 2).features_by_node,
            (std::vector<NodeFeatures>{{3, {0, 1}}, {4, {2}}, {5, {3}}, {6, {4}}}));

  // Words 1, 2: 2 and 0.5 over 2.5.
  const PlaceDescription b = v.Describe(test::Bytes({0x0E, 0xF1}), 1);
  ASSERT_EQ(b.words.size(), 2u);
  EXPECT_FLOAT_EQ(b.words[0].weight, 0.8f);
  EXPECT_FLOAT_EQ(b.words[1].weight, 0.2f);
  // s = 1 - |a - b|_1 / 2 = 1 - (4/9 + (0.8 - 4/9) + (0.2 - 1/9)) / 2 = 5/9.
  EXPECT_NEAR(frontend::L1Score(a, b), 5.0 / 9.0, 1e-6);
  EXPECT_NEAR(frontend::L1Score(a, a), 1.0, 1e-6);
  EXPECT_EQ(frontend::SharedWords(a, b), 2);
  // Only word 3 (weight 0): an empty vector, score 0 with anything.
  const PlaceDescription none = v.Describe(test::Bytes({0xFF}), 1);
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(frontend::L1Score(none, a), 0.0);
  EXPECT_TRUE(v.Describe(cv::Mat(0, 1, CV_8U), 1).empty());
}

TEST(BowVocabularyTest, IdfAndBinaryWeightingsCountEachWordOnce) {
  VocabularyData d = test::TinyVocabulary().data();
  d.weighting = WordWeighting::kIdf;
  const Vocabulary idf(d);
  // Words 0 (twice), 1, 2 with idf 1, 2, 0.5 counted once: 1/3.5, 2/3.5, 0.5/3.5.
  const PlaceDescription a = idf.Describe(test::Bytes({0x00, 0x01, 0x0E, 0xF1}), 1);
  ASSERT_EQ(a.words.size(), 3u);
  EXPECT_FLOAT_EQ(a.words[0].weight, 1.0f / 3.5f);
  EXPECT_FLOAT_EQ(a.words[1].weight, 2.0f / 3.5f);
}

TEST(BowVocabularyTest, DescribeRejectsDescriptorsOfAnotherTypeOrWidth) {
  const Vocabulary v = test::TinyVocabulary();
  EXPECT_THAT([&] { v.Describe(cv::Mat::zeros(3, 2, CV_8U), 1); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("2 columns")));
  EXPECT_THAT([&] { v.Describe(cv::Mat::zeros(3, 1, CV_32F), 1); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("CV_32F")));
}

TEST(BowVocabularyTest, ConstructorRejectsBrokenTrees) {
  const VocabularyData good = test::TinyVocabulary().data();
  auto error_of = [](VocabularyData d) {
    try {
      Vocabulary v(std::move(d));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  VocabularyData d = good;
  d.parent = {0, 0, 0, 2, 2, 1, 1};  // not breadth-first (parent 1 after 2)
  EXPECT_THAT(error_of(d), HasSubstr("breadth-first"));
  d = good;
  d.word = {-1, -1, -1, 0, 1, 2, 2};  // word 2 twice
  EXPECT_THAT(error_of(d), HasSubstr("word 2 is on two leaves"));
  d = good;
  d.word[1] = 3;  // an inner node with a word
  EXPECT_THAT(error_of(d), HasSubstr("inner node 1"));
  d = good;
  d.levels = 1;
  EXPECT_THAT(error_of(d), HasSubstr("deeper than L = 1"));
  d = good;
  d.binary.pop_back();
  EXPECT_THAT(error_of(d), HasSubstr("centroid array"));
  d = good;
  d.word_weight[1] = -1.0f;
  EXPECT_THAT(error_of(d), HasSubstr("weight of word 1"));
}

// Four well-separated binary clusters of 60 descriptors each.
std::vector<cv::Mat> ClusteredImages(cv::Mat* centers) {
  *centers = test::RandomBinary(4, 32, 7);
  std::vector<cv::Mat> images;
  images.reserve(4);
  for (int c = 0; c < 4; ++c) images.push_back(test::NoisyCopies(centers->row(c), 60, 3, 100 + c));
  return images;
}

TEST(BowVocabularyTest, TrainingRecoversWellSeparatedClusters) {
  cv::Mat centers;
  const std::vector<cv::Mat> images = ClusteredImages(&centers);
  VocabularyTrainingOptions options;
  options.branching = 4;
  options.levels = 1;
  VocabularyTrainingSummary summary;
  const Vocabulary v =
      TrainVocabulary(images, {frontend::DescriptorMetric::kHamming, 32, "orb"}, options, &summary);
  ASSERT_EQ(v.num_words(), 4u);
  EXPECT_EQ(summary.descriptors, 240);
  EXPECT_EQ(summary.words, 4);
  // Every cluster quantises to one word, and the four words differ; the majority centroid of 60
  // copies with 3 flipped bits each is the center itself.
  std::vector<frontend::WordId> word_of_cluster;
  for (int c = 0; c < 4; ++c) {
    const frontend::WordId w = v.Quantize(images[c], 0, 0);
    for (int r = 1; r < images[c].rows; ++r) EXPECT_EQ(v.Quantize(images[c], r, 0), w);
    const std::uint8_t* centroid = v.binary_centroid(v.word_node(w));
    EXPECT_EQ(std::memcmp(centroid, centers.ptr(c), 32), 0) << "cluster " << c;
    word_of_cluster.push_back(w);
  }
  std::sort(word_of_cluster.begin(), word_of_cluster.end());
  EXPECT_EQ(std::unique(word_of_cluster.begin(), word_of_cluster.end()), word_of_cluster.end());
  // Each word is in one of the 4 images: idf = log(4 / 1).
  for (frontend::WordId w = 0; w < 4; ++w) EXPECT_FLOAT_EQ(v.word_weight(w), std::log(4.0f));
}

TEST(BowVocabularyTest, IdfIsLogOfImagesOverImagesWithTheWord) {
  cv::Mat centers;
  const std::vector<cv::Mat> clusters = ClusteredImages(&centers);
  // Image i holds cluster 0 and cluster i + 1 (i < 3), image 3 only cluster 0: cluster 0 is in
  // all 4 images (idf 0), the others in 1 (idf log 4).
  std::vector<cv::Mat> images;
  for (int i = 0; i < 4; ++i) {
    cv::Mat m = clusters[0].rowRange(15 * i, 15 * i + 15).clone();
    if (i < 3) cv::vconcat(m, clusters[i + 1], m);
    images.push_back(m);
  }
  VocabularyTrainingOptions options;
  options.branching = 4;
  options.levels = 1;
  const Vocabulary v =
      TrainVocabulary(images, {frontend::DescriptorMetric::kHamming, 32, "orb"}, options);
  ASSERT_EQ(v.num_words(), 4u);
  EXPECT_EQ(v.word_weight(v.Quantize(clusters[0], 0, 0)), 0.0f);
  for (int c = 1; c < 4; ++c)
    EXPECT_FLOAT_EQ(v.word_weight(v.Quantize(clusters[c], 0, 0)), std::log(4.0f));
}

TEST(BowVocabularyTest, TrainingIsDeterministicForASeedAndRespectsKAndL) {
  std::vector<cv::Mat> images;
  images.reserve(6);
  for (int i = 0; i < 6; ++i) images.push_back(test::RandomBinary(300, 32, 50 + i));
  VocabularyTrainingOptions options;
  options.branching = 5;
  options.levels = 3;
  options.seed = 11;
  const DescriptorSpec spec{frontend::DescriptorMetric::kHamming, 32, "orb"};
  const Vocabulary a = TrainVocabulary(images, spec, options);
  const Vocabulary b = TrainVocabulary(images, spec, options);
  EXPECT_EQ(a.data().parent, b.data().parent);
  EXPECT_EQ(a.data().binary, b.data().binary);
  EXPECT_EQ(a.data().word_weight, b.data().word_weight);
  // 1800 random descriptors nearly fill the tree (1 + 5 + 25 + 125 nodes; k-means may leave a
  // cluster empty).
  EXPECT_LE(a.num_nodes(), 156u);
  EXPECT_GE(a.num_words(), 100u);
  for (frontend::VocabularyNodeId n = 0; n < a.num_nodes(); ++n) {
    EXPECT_LE(a.num_children(n), 5);
    EXPECT_LE(a.depth(n), 3);
  }
  options.seed = 12;
  EXPECT_NE(TrainVocabulary(images, spec, options).data().binary, a.data().binary);
}

TEST(BowVocabularyTest, TrainsFloatDescriptorsWithMeanCentroids) {
  // Three 2-D clusters around (0, 0), (10, 0), (0, 10), symmetric offsets: means are exact.
  const float offsets[4][2] = {{0.5f, 0.0f}, {-0.5f, 0.0f}, {0.0f, 0.5f}, {0.0f, -0.5f}};
  const float centers[3][2] = {{0.0f, 0.0f}, {10.0f, 0.0f}, {0.0f, 10.0f}};
  cv::Mat m(12, 2, CV_32F);
  for (int c = 0; c < 3; ++c) {
    for (int o = 0; o < 4; ++o) {
      m.at<float>(4 * c + o, 0) = centers[c][0] + offsets[o][0];
      m.at<float>(4 * c + o, 1) = centers[c][1] + offsets[o][1];
    }
  }
  VocabularyTrainingOptions options;
  options.branching = 3;
  options.levels = 1;
  const Vocabulary v = TrainVocabulary({m}, {frontend::DescriptorMetric::kL2, 2, "point"}, options);
  ASSERT_EQ(v.num_words(), 3u);
  for (int c = 0; c < 3; ++c) {
    const float* centroid = v.real_centroid(v.word_node(v.Quantize(m, 4 * c, 0)));
    EXPECT_NEAR(centroid[0], centers[c][0], 1e-6);
    EXPECT_NEAR(centroid[1], centers[c][1], 1e-6);
  }
  EXPECT_THAT([&] { v.Describe(cv::Mat::zeros(1, 2, CV_8U), 1); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("CV_8U")));
}

TEST(BowVocabularyTest, TrainingRejectsBadInput) {
  const DescriptorSpec spec{frontend::DescriptorMetric::kHamming, 32, "orb"};
  VocabularyTrainingOptions options;
  options.branching = 1;
  EXPECT_THAT([&] { TrainVocabulary({test::RandomBinary(10, 32, 1)}, spec, options); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("branching")));
  EXPECT_THAT([&] { TrainVocabulary({test::RandomBinary(10, 16, 1)}, spec); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("image 0")));
  const cv::Mat same = cv::Mat::zeros(10, 32, CV_8U);
  EXPECT_THAT([&] { TrainVocabulary({same}, spec); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("2 distinct")));
}

}  // namespace
}  // namespace cairn::plugins::bow
