// The bow place recognizer: inverted-index queries equal brute-force scoring, query options,
// Add/Erase/Find, concurrent Add/Erase/Query, creation through the registry and its errors.
#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <random>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "bow_test_utils.h"
#include "cairn/core/parse_error.h"
#include "cairn/frontend/registry.h"
#include "cairn/plugins/bow/bow_place_recognizer.h"
#include "cairn/plugins/bow/vocabulary_io.h"
#include "cairn/plugins/bow/vocabulary_training.h"

namespace cairn::plugins::bow {
namespace {

using frontend::PlaceCandidate;
using frontend::PlaceDescription;
using frontend::PlaceQueryOptions;
using ::testing::HasSubstr;

// 30 "places", each a set of 200 random descriptors; a keyframe views one place with noise.
class BowDatabaseTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    for (int p = 0; p < 30; ++p) places_.push_back(test::RandomBinary(200, 32, 1000 + p));
    VocabularyTrainingOptions options;
    options.branching = 6;
    options.levels = 3;
    vocabulary_ = std::make_shared<const Vocabulary>(
        TrainVocabulary(places_, {frontend::DescriptorMetric::kHamming, 32, "orb"}, options));
  }
  static void TearDownTestSuite() {
    places_.clear();
    vocabulary_.reset();
  }

  // Place `place` seen with `flips` bit flips per descriptor and the first `keep` descriptors.
  static frontend::FeatureSet View(int place, int flips, int keep, std::uint64_t seed) {
    cv::Mat d(keep, 32, CV_8U);
    for (int r = 0; r < keep; ++r) {
      test::NoisyCopies(places_[place].row(r), 1, flips, seed * 1000 + r).copyTo(d.row(r));
    }
    return test::BinaryFeatures(d);
  }

  static std::vector<cv::Mat> places_;
  static std::shared_ptr<const Vocabulary> vocabulary_;
};
std::vector<cv::Mat> BowDatabaseTest::places_;
std::shared_ptr<const Vocabulary> BowDatabaseTest::vocabulary_;

TEST_F(BowDatabaseTest, QueryEqualsBruteForceScoring) {
  BowPlaceRecognizer recognizer(vocabulary_, 1);
  std::vector<PlaceDescription> stored;
  for (int k = 0; k < 120; ++k) {
    stored.push_back(recognizer.Describe(View(k % 30, 6, 60 + k % 100, k)));
    recognizer.Add(k, stored.back());
  }
  ASSERT_EQ(recognizer.size(), 120u);
  for (int q = 0; q < 30; ++q) {
    const PlaceDescription query = recognizer.Describe(View(q, 10, 150, 5000 + q));
    PlaceQueryOptions options;
    options.max_results = 1000;
    const std::vector<PlaceCandidate> got = recognizer.Query(query, options);
    std::vector<PlaceCandidate> expected;
    for (int k = 0; k < 120; ++k) {
      const int shared = frontend::SharedWords(query, stored[k]);
      if (shared > 0) expected.push_back({k, recognizer.Score(query, stored[k]), shared});
    }
    std::sort(expected.begin(), expected.end(),
              [](const PlaceCandidate& a, const PlaceCandidate& b) {
                return a.score != b.score ? a.score > b.score : a.keyframe_id < b.keyframe_id;
              });
    ASSERT_EQ(got.size(), expected.size()) << "query " << q;
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].keyframe_id, expected[i].keyframe_id) << "query " << q << " rank " << i;
      EXPECT_EQ(got[i].score, expected[i].score) << "query " << q << " rank " << i;
      EXPECT_EQ(got[i].shared_words, expected[i].shared_words);
    }
    // The best candidates view the same place (keyframes q, q + 30, q + 60, q + 90).
    ASSERT_FALSE(got.empty());
    EXPECT_EQ(got[0].keyframe_id % 30, q) << "query " << q;
  }
}

TEST_F(BowDatabaseTest, QueryOptionsFilterAndCap) {
  BowPlaceRecognizer recognizer(vocabulary_, 2);
  for (int k = 0; k < 60; ++k) recognizer.Add(k, recognizer.Describe(View(k % 30, 6, 120, k)));
  const PlaceDescription query = recognizer.Describe(View(3, 8, 150, 77));
  PlaceQueryOptions all;
  all.max_results = 1000;
  const std::vector<PlaceCandidate> every = recognizer.Query(query, all);
  ASSERT_GE(every.size(), 3u);

  PlaceQueryOptions options;
  options.max_results = 2;
  EXPECT_EQ(recognizer.Query(query, options).size(), 2u);
  options.max_results = 1000;
  options.min_score = every[1].score;
  EXPECT_EQ(recognizer.Query(query, options).size(), 2u);  // the best two
  options.min_score = 0.0;
  options.exclude = [](backend::KeyframeId id) { return id == 3 || id == 33; };
  for (const PlaceCandidate& c : recognizer.Query(query, options)) {
    EXPECT_NE(c.keyframe_id % 30, 3);
  }
  options.exclude = nullptr;
  options.min_shared_words_fraction = 0.8;
  int most = 0;
  for (const PlaceCandidate& c : every) most = std::max(most, c.shared_words);
  for (const PlaceCandidate& c : recognizer.Query(query, options)) {
    EXPECT_GE(c.shared_words, 0.8 * most);
  }
  options.min_shared_words_fraction = 1.5;
  EXPECT_THAT([&] { recognizer.Query(query, options); },
              testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("PlaceQueryOptions.min_shared_words_fraction")));
}

TEST_F(BowDatabaseTest, AddEraseAndFind) {
  BowPlaceRecognizer recognizer(vocabulary_, 1);
  const PlaceDescription a = recognizer.Describe(View(0, 4, 100, 1));
  recognizer.Add(7, a);
  EXPECT_THAT([&] { recognizer.Add(7, a); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("keyframe 7 is stored")));
  ASSERT_NE(recognizer.Find(7), nullptr);
  EXPECT_EQ(recognizer.Find(7)->words, a.words);
  EXPECT_EQ(recognizer.Find(8), nullptr);
  EXPECT_EQ(recognizer.Query(a).at(0).keyframe_id, 7);
  EXPECT_NEAR(recognizer.Query(a).at(0).score, 1.0, 1e-6);
  EXPECT_TRUE(recognizer.Erase(7));
  EXPECT_FALSE(recognizer.Erase(7));
  EXPECT_TRUE(recognizer.Query(a).empty());
  recognizer.Add(7, a);  // the freed slot is reused
  EXPECT_EQ(recognizer.size(), 1u);
  PlaceDescription bad = a;
  bad.words.back().word = static_cast<frontend::WordId>(vocabulary_->num_words());
  EXPECT_THAT([&] { recognizer.Add(9, bad); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("has word")));
  bad = a;
  std::swap(bad.words[0], bad.words[1]);
  EXPECT_THAT([&] { recognizer.Add(9, bad); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("sorted")));
}

TEST_F(BowDatabaseTest, DescribeRejectsFeaturesTheVocabularyWasNotTrainedFor) {
  BowPlaceRecognizer recognizer(vocabulary_, 1, "orb.cvoc");
  frontend::FeatureSet other = View(0, 0, 10, 1);
  other.descriptor_type = "superpoint_binary";
  EXPECT_THAT([&] { recognizer.Describe(other); },
              testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("features of superpoint_binary (hamming, 32 bytes) do not fit the "
                            "vocabulary orb.cvoc (orb, hamming, 32 bytes)")));
  const frontend::FeatureSet narrow = test::BinaryFeatures(test::RandomBinary(5, 16, 2));
  EXPECT_THAT([&] { recognizer.Describe(narrow); },
              testing::ThrowsMessage<std::invalid_argument>(HasSubstr("16 bytes")));
  EXPECT_TRUE(recognizer.Describe(frontend::FeatureSet()).empty());
  EXPECT_NO_THROW(recognizer.CheckDescriptor("orb", frontend::DescriptorMetric::kHamming, 32));
  EXPECT_THAT(
      [&] { recognizer.CheckDescriptor("superpoint", frontend::DescriptorMetric::kL2, 256); },
      testing::ThrowsMessage<std::invalid_argument>(
          HasSubstr("features of superpoint (l2, 256 floats) do not fit")));
}

TEST_F(BowDatabaseTest, ConcurrentAddEraseAndQueryAreSafe) {
  BowPlaceRecognizer recognizer(vocabulary_, 1);
  std::vector<PlaceDescription> descriptions;
  descriptions.reserve(60);
  for (int k = 0; k < 60; ++k) descriptions.push_back(recognizer.Describe(View(k % 30, 6, 80, k)));
  for (int k = 0; k < 30; ++k) recognizer.Add(k, descriptions[k]);
  std::atomic<bool> done{false};
  std::atomic<int> queries{0};
  std::atomic<int> bad_results{0};
  auto reader = [&](int seed) {
    std::mt19937 rng(seed);
    while (!done.load()) {
      const PlaceDescription& q = descriptions[rng() % 60];
      for (const PlaceCandidate& c : recognizer.Query(q)) {
        const auto stored = recognizer.Find(c.keyframe_id);  // may be erased meanwhile
        if (stored && recognizer.Score(q, *stored) != c.score) ++bad_results;
      }
      ++queries;
    }
  };
  std::thread loop_closer(reader, 1);
  std::thread relocaliser(reader, 2);
  // The mapping thread: add keyframes 30..59, erase 0..29.
  for (int k = 30; k < 60; ++k) {
    recognizer.Add(k, descriptions[k]);
    EXPECT_TRUE(recognizer.Erase(k - 30));
  }
  while (queries.load() < 50) std::this_thread::yield();
  done = true;
  loop_closer.join();
  relocaliser.join();
  EXPECT_EQ(bad_results.load(), 0);
  EXPECT_EQ(recognizer.size(), 30u);
  for (int k = 0; k < 30; ++k) EXPECT_EQ(recognizer.Find(k), nullptr);
  // The final database answers as one built from scratch.
  BowPlaceRecognizer fresh(vocabulary_, 1);
  for (int k = 30; k < 60; ++k) fresh.Add(k, descriptions[k]);
  for (int q = 0; q < 60; q += 7) {
    const auto a = recognizer.Query(descriptions[q]);
    const auto b = fresh.Query(descriptions[q]);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].keyframe_id, b[i].keyframe_id);
      EXPECT_EQ(a[i].score, b[i].score);
    }
  }
}

TEST_F(BowDatabaseTest, CreatedByNameThroughTheRegistry) {
  const std::string path = test::ScratchPath("registry.cvoc");
  {
    const std::string bytes = SerializeVocabulary(*vocabulary_);
    std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
  }
  const frontend::PluginRegistry& registry = frontend::BuiltinPlugins();
  EXPECT_THAT(registry.Names<frontend::PlaceRecognizer>(), testing::Contains("bow"));
  auto recognizer = frontend::CreatePlugin<frontend::PlaceRecognizer>(
      "bow", {{"vocabulary", path}, {"direct_index_level", "2"}});
  EXPECT_EQ(recognizer->name(), "bow");
  const PlaceDescription d = recognizer->Describe(View(1, 3, 50, 3));
  recognizer->Add(1, d);
  EXPECT_EQ(recognizer->Query(d).at(0).keyframe_id, 1);

  EXPECT_THAT(
      [&] {
        frontend::CreatePlugin<frontend::PlaceRecognizer>("bow", {{"vocabulary", ""}});
      },
      testing::ThrowsMessage<std::invalid_argument>(
          HasSubstr("BowOptions.vocabulary is required")));
  // The default, "default", is $CAIRN_VOCABULARY when it is set (else the built vocabulary).
  ASSERT_EQ(setenv("CAIRN_VOCABULARY", path.c_str(), 1), 0);
  EXPECT_EQ(
      frontend::CreatePlugin<frontend::PlaceRecognizer>("bow")->Describe(View(1, 3, 50, 3)).words,
      d.words);
  ASSERT_EQ(unsetenv("CAIRN_VOCABULARY"), 0);
  EXPECT_THAT(
      [&] {
        frontend::CreatePlugin<frontend::PlaceRecognizer>("bow", {{"vocabulary", path + ".x"}});
      },
      testing::ThrowsMessage<core::ParseError>(HasSubstr(path + ".x: cannot open")));
  EXPECT_THAT(
      [&] {
        frontend::CreatePlugin<frontend::PlaceRecognizer>(
            "bow", {{"vocabulary", path}, {"direct_index_level", "4"}});
      },
      testing::ThrowsMessage<core::ParseError>(HasSubstr(path + ": BowOptions.direct_index_level "
                                                                "must be in [0, 3]")));
  EXPECT_THAT(
      [&] {
        frontend::CreatePlugin<frontend::PlaceRecognizer>(
            "bow", {{"vocabulary", path}, {"format", "xml"}});
      },
      testing::ThrowsMessage<std::invalid_argument>(HasSubstr("unknown vocabulary format 'xml'")));
  EXPECT_THAT([&] { frontend::CreatePlugin<frontend::PlaceRecognizer>("netvlad"); },
              testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("unknown place recognizer 'netvlad' (known: bow)")));
}

}  // namespace
}  // namespace cairn::plugins::bow
